#pragma once
// Files of the tests (link drn_test_support, include "test_files.hpp"):
//
//   const std::string bytes = drn::test::read_file(dir / "detections.csv");
//
// Written plainly with the standard library, so that no test shares code with the drn readers and
// writers it checks.
#include <filesystem>
#include <string>

namespace drn::test {

/// The whole file, byte for byte; "" if it cannot be opened (check existence first where that
/// matters).
std::string read_file(const std::filesystem::path& path);

}  // namespace drn::test
