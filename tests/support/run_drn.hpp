#pragma once
// Running the built `drn` executable from a test: one helper for every test of the command line.
//
//   #include "run_drn.hpp"    // CMake: drn_add_test(T ... LIBS drn_test_support), add_dependencies(T drn)
//   using drn::test::run_drn;
//   const auto r = run_drn({"info", "--radar", "configs/awr1843_drone.cfg"});
//   ASSERT_EQ(r.exit_code, 0) << r.out;          // r.out: stdout and stderr, interleaved
//
//   drn::test::RunOptions o;                     // all optional:
//   o.merge_stderr = false;                      //   stderr into r.err, stdout alone in r.out
//   o.env = {{"XDG_CACHE_HOME", "/tmp/x"}};      //   set in drn's environment only
//   o.timeout_s = 60;                            //   a hang ends with exit code 124 (as timeout(1))
//   o.max_file_bytes = 100'000'000;              //   a runaway writer dies of SIGXFSZ (ulimit -f)
//   o.working_dir = DRN_SOURCE_DIR;              //   drn's working directory
//   const auto s = run_drn(drn::test::Args{"synth", "--out", path} + more_args, o);
//
// drn is started with fork + execve, not through a shell: every argument reaches drn as it is
// (spaces, quotes, '$' and '*' included), so nothing needs quoting. It inherits the test's working
// directory (the repository root under CTest, see drn_add_test) unless RunOptions::working_dir says
// otherwise. The captured output is read from temporary files that are removed before returning, so
// nothing is left in the test's own directories. Failure messages can print the arguments
// (`<< args`, shell-quoted where needed) and the output (`<< r.out`).
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace drn::test {

/// The drn executable of this build tree: DRN_BINARY_DIR/apps/drn (DRN_BINARY_DIR is the CMake
/// build directory, compiled into the support library as into every test).
std::string drn_executable();

/// drn's arguments (without the program name), one word each. `+` appends, for a common prefix.
struct Args {
  std::vector<std::string> words;
  Args() = default;
  Args(std::initializer_list<std::string> w) : words(w) {}
  explicit Args(std::vector<std::string> w) : words(std::move(w)) {}
  Args& operator+=(const Args& more) {
    words.insert(words.end(), more.words.begin(), more.words.end());
    return *this;
  }
  friend Args operator+(Args a, const Args& b) { return a += b; }
  /// The arguments as one line, each word shell-quoted when it needs it: for failure messages.
  std::string str() const;
  friend std::ostream& operator<<(std::ostream& os, const Args& a) { return os << a.str(); }
};

struct RunOptions {
  /// true: stderr goes to the same file as stdout (`> log 2>&1`), both in DrnRun::out in the order
  /// written; false: stdout in DrnRun::out, stderr in DrnRun::err.
  bool merge_stderr = true;
  /// Variables set (or replaced) in drn's environment; the test's own environment is not changed.
  std::vector<std::pair<std::string, std::string>> env;
  /// drn's working directory; empty: the test's.
  std::filesystem::path working_dir;
  /// > 0: drn gets SIGTERM after this many seconds (SIGKILL 5 s later if still running) and the
  /// result is exit code 124, as from timeout(1). 0: no limit.
  double timeout_s = 0;
  /// > 0: RLIMIT_FSIZE of drn (what `ulimit -f` sets): a write past this size kills drn with
  /// SIGXFSZ, exit code 128 + 25. 0: the test's limit.
  std::uintmax_t max_file_bytes = 0;
};

struct DrnRun {
  /// drn's exit status 0..255; 124 if the timeout ended it; 128 + N if signal N killed it and 127
  /// if it could not be executed (as a shell reports them); -1 if no process could be started
  /// (the reason is in `out`).
  int exit_code = -1;
  std::string out;  ///< stdout (with stderr when RunOptions::merge_stderr)
  std::string err;  ///< stderr when !RunOptions::merge_stderr, else empty
  bool timed_out = false;
};

/// Runs `drn ARGS` to its end and returns its exit code and output.
DrnRun run_drn(const Args& args, const RunOptions& options = {});

}  // namespace drn::test
