#include "run_drn.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

extern char** environ;

namespace drn::test {
namespace {

// A temporary file opened for writing; its name is kept so the parent can read and remove it.
struct CaptureFile {
  std::string path;
  int fd = -1;
  CaptureFile() {
    std::string name = (std::filesystem::temp_directory_path() / "drn-test-run-XXXXXX").string();
    fd = ::mkstemp(name.data());
    if (fd >= 0) path = name;
  }
  CaptureFile(const CaptureFile&) = delete;
  CaptureFile& operator=(const CaptureFile&) = delete;
  ~CaptureFile() {
    if (fd >= 0) ::close(fd);
    if (!path.empty()) ::unlink(path.c_str());
  }
  std::string read() const {
    std::ifstream f(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  }
};

// The child's environment: the test's, with RunOptions::env set or replaced (built before fork, so
// the child only calls async-signal-safe functions).
std::vector<std::string> child_environment(const RunOptions& options) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string key = entry.substr(0, entry.find('='));
    bool replaced = false;
    for (const auto& [k, v] : options.env) replaced = replaced || k == key;
    if (!replaced) env.push_back(entry);
  }
  for (const auto& [k, v] : options.env) env.push_back(k + "=" + v);
  return env;
}

std::vector<char*> pointers(std::vector<std::string>& words) {
  std::vector<char*> p;
  for (auto& w : words) p.push_back(w.data());
  p.push_back(nullptr);
  return p;
}

int status_to_exit_code(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

std::string drn_executable() { return std::string(DRN_BINARY_DIR) + "/apps/drn"; }

std::string Args::str() const {
  std::string line;
  for (const auto& w : words) {
    if (!line.empty()) line += ' ';
    const bool plain = !w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                         "0123456789-_./=:,+%@") == std::string::npos;
    if (plain) {
      line += w;
      continue;
    }
    line += '\'';
    for (const char c : w) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
    line += '\'';
  }
  return line;
}

DrnRun run_drn(const Args& args, const RunOptions& options) {
  DrnRun result;
  CaptureFile out, err;
  if (out.fd < 0 || (!options.merge_stderr && err.fd < 0)) {
    result.out = std::string("run_drn: cannot create a temporary file: ") + std::strerror(errno);
    return result;
  }
  std::vector<std::string> argv_words{drn_executable()};
  argv_words.insert(argv_words.end(), args.words.begin(), args.words.end());
  std::vector<std::string> env_words = child_environment(options);
  const std::vector<char*> argv = pointers(argv_words), envp = pointers(env_words);
  const std::string cwd = options.working_dir.string();

  const pid_t pid = ::fork();
  if (pid < 0) {
    result.out = std::string("run_drn: fork failed: ") + std::strerror(errno);
    return result;
  }
  if (pid == 0) {  // the child: async-signal-safe calls only, then drn
    if (::dup2(out.fd, STDOUT_FILENO) < 0 || ::dup2(options.merge_stderr ? out.fd : err.fd, STDERR_FILENO) < 0)
      ::_exit(127);
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(127);
    if (options.max_file_bytes > 0) {
      const rlimit limit{static_cast<rlim_t>(options.max_file_bytes), static_cast<rlim_t>(options.max_file_bytes)};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) ::_exit(127);
    }
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);  // what a shell reports for a command it cannot run
  }

  int status = 0;
  // Whether drn was reaped: a waitpid failure other than EINTR must not read as exit code 0.
  bool reaped = false;
  int wait_errno = 0;
  if (options.timeout_s <= 0) {
    pid_t done;
    while ((done = ::waitpid(pid, &status, 0)) < 0 && errno == EINTR) {
    }
    reaped = done == pid;
    if (!reaped) wait_errno = errno;
  } else {
    // Polled: a test process has no spare signal or thread to wait with, and 10 ms is nothing next
    // to a drn run.
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::duration<double>(options.timeout_s);
    auto kill_at = clock::time_point::max();
    while (true) {
      const pid_t done = ::waitpid(pid, &status, WNOHANG);
      if (done == pid) {
        reaped = true;
        break;
      }
      if (done < 0 && errno != EINTR) {
        wait_errno = errno;
        break;
      }
      const auto now = clock::now();
      if (!result.timed_out && now >= deadline) {
        result.timed_out = true;
        ::kill(pid, SIGTERM);
        kill_at = now + std::chrono::seconds(5);
      } else if (result.timed_out && now >= kill_at) {
        ::kill(pid, SIGKILL);
        kill_at = clock::time_point::max();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  result.exit_code = !reaped ? -1 : result.timed_out ? 124 : status_to_exit_code(status);
  result.out = out.read();
  if (!reaped) result.out += std::string("\nrun_drn: waitpid failed: ") + std::strerror(wait_errno) + "\n";
  if (!options.merge_stderr) result.err = err.read();
  return result;
}

}  // namespace drn::test
