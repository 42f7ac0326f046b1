#include "test_files.hpp"

#include <fstream>
#include <iterator>

namespace drn::test {

std::string read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

}  // namespace drn::test
