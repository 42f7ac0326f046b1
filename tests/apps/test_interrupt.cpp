// Ctrl-C (SIGINT) and SIGTERM during the long commands (apps/interrupt.hpp): each command is started
// as a background job (its own process group, as a shell starts one) with files in place from an
// earlier run, and signalled once its unfinished output exists (a ".partial" capture, the staging
// directory DIR/.drn-staging-PID, process's temporary CSV). It must exit by itself with 128 + the
// signal (130 for SIGINT, 143 for SIGTERM; not be killed by the signal), say so in one line on stderr,
// leave none of its unfinished outputs and every earlier file byte for byte as it was.
//
// Before apps/interrupt.hpp each case failed: the signal's default action ended drn at once
// (WIFSIGNALED, no message) and left the .partial capture or the staging directory behind.
//
// The jobs are started here with fork/execv rather than with tests/support's run_drn(), which runs a
// command to its end and has no way to signal it half way (a minimal local helper, Job, below); the
// executable's path, the test directories and file reading are tests/support's.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "run_drn.hpp"
#include "test_files.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

using drn::test::read_file;

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

/// Every file under `dir` (relative path -> contents); directories as "name/" -> "".
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> m;
  if (!fs::exists(dir)) return m;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_directory())
      m[rel + "/"] = "";
    else
      m[rel] = read_file(e.path());
  }
  return m;
}

std::string names(const std::map<std::string, std::string>& m) {
  std::string s;
  for (const auto& [k, v] : m) s.append("  ").append(k).append(" (").append(std::to_string(v.size())).append(" bytes)\n");
  return s.empty() ? "  (nothing)\n" : s;
}

/// drn started in the background from the repository root, in its own process group, with stdout
/// and stderr in `log` and a limit on the size of any file it writes (a job that was not stopped
/// dies of SIGXFSZ instead of filling the disk).
class Job {
 public:
  Job(const std::vector<std::string>& args, const fs::path& log, std::uintmax_t max_file_bytes = 400'000'000)
      : log_(log) {
    // DRN_TEST_EXECUTABLE: another build's drn (to show that these tests fail on a build without
    // apps/interrupt.hpp); by default this build tree's.
    const char* other = std::getenv("DRN_TEST_EXECUTABLE");
    const std::string exe = other != nullptr && *other != '\0' ? other : drn::test::drn_executable();
    std::vector<std::string> words{exe};
    words.insert(words.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      // As a terminal's job gets them, whatever this test inherited (drn keeps an ignored SIGINT ignored).
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      const rlimit limit{max_file_bytes, max_file_bytes};
      ::setrlimit(RLIMIT_FSIZE, &limit);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      if (::chdir(DRN_SOURCE_DIR) != 0) ::_exit(126);
      std::vector<char*> argv;
      for (auto& w : words) argv.push_back(w.data());
      argv.push_back(nullptr);
      ::execv(exe.c_str(), argv.data());
      ::_exit(127);
    }
    if (pid_ > 0) ::setpgid(pid_, pid_);  // also here: whichever side runs first
  }
  ~Job() {
    if (pid_ > 0 && status_ < 0) {
      ::kill(-pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool running() {
    if (status_ >= 0) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) status_ = st;
    return status_ < 0;
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  void signal_group(int sig) const { ::kill(-pid_, sig); }  // what a terminal's Ctrl-C does
  /// Waits up to `timeout_s` for the end; false on time-out (the job is then killed).
  bool wait(double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    while (running()) {
      if (Clock::now() > end) {
        ::kill(-pid_, SIGKILL);
        int st = 0;
        ::waitpid(pid_, &st, 0);
        status_ = st;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }
  int status() const { return status_; }
  std::string log() const { return read_file(log_); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int status_ = -1;
};

/// Polls `ready` every 2 ms until it holds (true) or the job ends or 120 s pass (false).
bool wait_until(Job& job, const std::function<bool()>& ready) {
  const auto end = Clock::now() + std::chrono::seconds(120);
  while (Clock::now() < end) {
    if (ready()) return true;
    if (!job.running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

bool nonempty_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && fs::file_size(p, ec) > 0 && !ec;
}

bool staging_dir_in(const fs::path& dir) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind(".drn-staging-", 0) == 0) return true;
  return false;
}

class Interrupt : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = drn::test::fresh_test_dir("test_interrupt");
    fs::create_directories(dir_ / "out");
  }
  fs::path out() const { return dir_ / "out"; }
  fs::path log() const { return dir_ / "drn.log"; }

  /// Starts `args`, waits for `started`, sends `sig` (to the process, or to its group as a terminal
  /// does) and checks the exit and that out() holds exactly `expected_after` (the earlier files).
  void interrupt(const std::vector<std::string>& args, const std::function<bool()>& started, int sig, bool group,
                 const std::map<std::string, std::string>& expected_after) {
    Job job(args, log());
    ASSERT_TRUE(wait_until(job, started)) << "the job ended or never started its output; log:\n" << job.log();
    ASSERT_TRUE(job.running()) << job.log();
    const auto t0 = Clock::now();
    if (group)
      job.signal_group(sig);
    else
      job.signal(sig);
    ASSERT_TRUE(job.wait(60)) << "no exit within 60 s of the signal; log:\n" << job.log();
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const std::string text = job.log();
    ASSERT_TRUE(WIFEXITED(job.status())) << "ended by signal " << WTERMSIG(job.status())
                                         << " instead of exiting; log:\n" << text;
    EXPECT_EQ(WEXITSTATUS(job.status()), 128 + sig) << text;
    EXPECT_NE(text.find(sig == SIGINT ? "drn: interrupted by SIGINT" : "drn: interrupted by SIGTERM"), std::string::npos)
        << text;
    EXPECT_LT(seconds, 10.0) << "the exit took " << seconds << " s after the signal";
    const auto after = snapshot(out());
    EXPECT_EQ(after, expected_after) << "out/ after the signal:\n" << names(after) << "expected:\n" << names(expected_after);
  }

  fs::path dir_;
};

// A DCA1000 .bin capture of `frames` frames of configs/awr1843_drone.cfg (256 samples x 128 loops x
// 3 TX x 4 RX, 2-lane complex int16: 1 572 864 bytes a frame), all zero and sparse (no disk used).
fs::path sparse_capture(const fs::path& path, std::uintmax_t frames) {
  std::ofstream(path, std::ios::binary).close();
  fs::resize_file(path, frames * 256ull * 128 * 3 * 4 * 4);
  return path;
}

TEST_F(Interrupt, ConvertRemovesThePartialCaptureAndKeepsTheEarlierOutput) {
  const fs::path in = sparse_capture(dir_ / "in.bin", 1000);  // 2 GB of .npy to write: minutes, stopped in ms
  write_file(out() / "x.npy", "earlier x.npy\n");
  const auto before = snapshot(out());
  interrupt({"convert", in.string(), (out() / "x.npy").string(), "--radar", "configs/awr1843_drone.cfg"},
            [&] { return nonempty_file(out() / "x.npy.partial"); }, SIGINT, false, before);
}

TEST_F(Interrupt, SynthRemovesItsThreePartialFilesAndKeepsTheEarlierOnes) {
  write_file(out() / "cap.npy", "earlier capture\n");
  write_file(out() / "cap.cfg", "earlier cfg\n");
  write_file(out() / "cap.truth.json", "earlier truth\n");
  const auto before = snapshot(out());
  interrupt({"synth", "--radar", "configs/awr1843_drone.cfg", "--scene", "scenes/default.json", "--out",
             (out() / "cap.npy").string(), "--frames", "5000"},
            [&] { return nonempty_file(out() / "cap.npy.partial"); }, SIGINT, false, before);
}

TEST_F(Interrupt, SimulateRemovesTheStagingDirectoryOnSigterm) {
  write_file(out() / "summary.json", "earlier summary\n");
  write_file(out() / "tracks" / "dynamic_ranging_run0000.csv", "earlier track\n");
  const auto before = snapshot(out());
  interrupt({"simulate", "--scenario", "scenarios/default.json", "--runs", "5000", "--tracks", "2", "--threads", "2",
             "--out", out().string()},
            [&] { return staging_dir_in(out()); }, SIGTERM, false, before);
}

TEST_F(Interrupt, ReproduceRemovesTheStagingDirectory) {
  write_file(out() / "table1.md", "earlier table\n");
  const auto before = snapshot(out());
  interrupt({"reproduce", "table1", "--runs", "5000", "--threads", "2", "--out", out().string()},
            [&] { return staging_dir_in(out()); }, SIGINT, false, before);
}

TEST_F(Interrupt, DemoRemovesTheStagingDirectory) {
  write_file(out() / "scene.png", "earlier picture\n");
  const auto before = snapshot(out());
  interrupt({"demo", "--slots", "5000", "--out", out().string()}, [&] { return staging_dir_in(out()); }, SIGINT,
            false, before);
}

// Ctrl-C in a terminal signals the whole job: drn demo --capture and its child drn synth. Both clean
// up; the parent waits for the child and exits 130 itself. The demo's radar.cfg and scene.json are
// whole files written before the child started (the same embedded text every time): they stay.
TEST_F(Interrupt, DemoCaptureStopsItsChildAndBothCleanUp) {
  write_file(out() / "capture.npy", "earlier capture\n");
  write_file(out() / "processed" / "detections.csv", "earlier detections\n");
  auto expected = snapshot(out());
  Job probe({"demo", "--capture", "--frames", "1", "--out", (dir_ / "probe").string()}, dir_ / "probe.log");
  ASSERT_TRUE(probe.wait(120)) << probe.log();
  expected["radar.cfg"] = read_file(dir_ / "probe" / "radar.cfg");
  expected["scene.json"] = read_file(dir_ / "probe" / "scene.json");
  interrupt({"demo", "--capture", "--frames", "5000", "--out", out().string()},
            [&] { return nonempty_file(out() / "capture.npy.partial"); }, SIGINT, true, expected);
}

TEST_F(Interrupt, ProcessRemovesItsTemporaryFiles) {
  const fs::path in = sparse_capture(dir_ / "in.bin", 20000);  // all-zero frames: about 1 ms each
  write_file(out() / "detections.csv", "earlier detections\n");
  const auto before = snapshot(out());
  interrupt({"process", in.string(), "--radar", "configs/awr1843_drone.cfg", "--threads", "2", "--out",
             out().string()},
            [&] { return fs::exists(out() / ".detections.csv.tmp"); }, SIGINT, false, before);
}

}  // namespace
