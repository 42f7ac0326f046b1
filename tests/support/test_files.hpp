#pragma once
// Files and directories of the tests (link drn_test_support, include "test_files.hpp"):
//
//   drn::test::ScratchDir dir("npy");             // fresh, unique, removed at scope exit
//   write(dir / "a.npy"); ... dir.entries() ...
//   const fs::path out = drn::test::fresh_test_dir("test_process_cli");  // kept for inspection
//   const std::string bytes = drn::test::read_file(out / "detections.csv");
//   DRN_SKIP_IF_ABSENT(drn::test::shared_data("openradar/doppler_example_1.npy"));
//
// Written plainly with the standard library, so that no test shares code with the drn readers and
// writers it checks.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace drn::test {

/// The whole file, byte for byte; "" if it cannot be opened (check existence first where that
/// matters).
std::string read_file(const std::filesystem::path& path);

/// A fresh directory of its own (unique per process and object), removed with its contents at
/// scope exit, also when the test fails.
class ScratchDir {
 public:
  enum class Medium {
    /// /dev/shm when there is one (else the temporary directory): tests that rewrite a file
    /// thousands of times, since ext4 flushes a file that is truncated and rewritten
    /// (auto_da_alloc), which costs milliseconds each time.
    kMemoryIfAny,
    /// std::filesystem::temp_directory_path(): for larger outputs, e.g. of drn itself, which checks
    /// the free space where it writes.
    kTempDir,
  };
  explicit ScratchDir(const std::string& tag, Medium medium = Medium::kMemoryIfAny);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  const std::filesystem::path& path() const { return path_; }
  /// Every file name in the directory (to show that no temporary file was left behind).
  std::vector<std::string> entries() const;

 private:
  std::filesystem::path path_;
};

/// DRN_BINARY_DIR/GROUP/TEST, TEST the name of the running GoogleTest test: emptied and created
/// now, and kept after the test, so that what drn wrote there can be inspected in the build tree.
std::filesystem::path fresh_test_dir(const std::string& group);

/// ../shared/data/NAME: the project's shared data, beside the repository on the developers'
/// machines and in CI (relative to the repository root, the tests' working directory).
inline std::filesystem::path shared_data(const std::string& name) {
  return std::filesystem::path("../shared/data") / name;
}

}  // namespace drn::test

/// Skips the running test (GTEST_SKIP, with the reason) when PATH does not exist: for the shared
/// data, which a bare clone does not have.
#define DRN_SKIP_IF_ABSENT(path)                                                                   \
  do {                                                                                             \
    if (!std::filesystem::exists(path))                                                            \
      GTEST_SKIP() << (path) << " is absent (../shared/data is laid beside the repository in CI)"; \
  } while (0)
