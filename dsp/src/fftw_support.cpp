// The process-wide FFTW planner lock and wisdom helpers; see fftw_support.hpp.
#include "drn/dsp/fftw_support.hpp"

#include <fftw3.h>

#include <filesystem>

namespace drn {

std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

bool fftw_import_wisdom_locked(const std::string& path) {
  if (path.empty()) return false;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;
  return fftwf_import_wisdom_from_filename(path.c_str()) != 0;
}

void fftw_export_wisdom_locked(const std::string& path) {
  if (path.empty()) return;
  // Written beside the target and renamed, so a crash leaves no truncated wisdom file.
  const std::string tmp = path + ".tmp";
  if (fftwf_export_wisdom_to_filename(tmp.c_str()) != 0) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) std::filesystem::remove(tmp, ec);
  }
}

}  // namespace drn
