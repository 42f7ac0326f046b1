#pragma once
// Checks of the command line's files and numbers that every subcommand shares, made before any
// work starts, so that bad input is refused at once (exit code 2, drn::InputError) with the option,
// the value and what was expected, instead of a std::filesystem error after a long run (which
// main() reports as an internal error) or a file left half written. Header-only: the executable
// and the libdrn_cli_sim.so module both use it.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "drn/data/errors.hpp"
#include "interrupt.hpp"

namespace drn::cli {

/// An input file named by `option` (e.g. "--scenario"): it must exist and be a regular file (a
/// directory given for a file otherwise reaches the JSON parser as "basic_filebuf::underflow").
inline void require_input_file(const std::string& path, const std::string& option) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) throw InputError(option + " '" + path + "': no such file");
  if (std::filesystem::is_directory(st)) throw InputError(option + " '" + path + "' is a directory; expected a file");
  if (!std::filesystem::is_regular_file(st)) throw InputError(option + " '" + path + "' is not a regular file");
  if (::access(path.c_str(), R_OK) != 0) throw InputError(option + " '" + path + "': cannot be read (permission denied)");
}

/// True if `a` and `b` name the same existing file.
inline bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  std::error_code ec;
  return std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec) && std::filesystem::equivalent(a, b, ec);
}

/// An output file named by `option`: its directory must exist, the path must not be a directory,
/// and it must not be one of `inputs` (writing it would destroy an input before it is read again).
inline void check_output_file(const std::filesystem::path& path, const std::string& option,
                              std::initializer_list<std::string> inputs = {}) {
  std::error_code ec;
  const std::string shown = option + " '" + path.string() + "'";
  if (path.empty()) throw InputError(option + ": empty path; expected a file name");
  if (std::filesystem::is_directory(path, ec)) throw InputError(shown + " is a directory; expected a file name");
  const auto parent = path.parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec)) {
    throw InputError(shown + ": directory '" + parent.string() + "' does not exist");
  }
  for (const std::string& in : inputs) {
    if (!in.empty() && same_file(path, in)) {
      throw InputError(shown + " is the input file '" + in + "'; writing it would destroy the input: choose another name");
    }
  }
}

/// The output directory named by `option`: created if missing; refused if it is a file or cannot
/// be created or written. Called before the work, so that a long run does not end in this error.
inline void prepare_output_dir(const std::filesystem::path& dir, const std::string& option) {
  const std::string shown = option + " '" + dir.string() + "'";
  if (dir.empty()) throw InputError(option + ": empty path; expected a directory");
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) {
    throw InputError(shown + " exists and is not a directory; expected a directory (created if missing)");
  }
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw InputError(shown + ": cannot create the directory (" + (ec ? ec.message() : std::string("not a directory")) + ")");
  }
  if (::access(dir.c_str(), W_OK | X_OK) != 0) throw InputError(shown + ": the directory is not writable");
}

/// Output files of a command written into a staging directory inside the output directory and
/// moved into place by commit(): a run that fails half way (a write error, a bad value found late)
/// leaves the previous outputs as they were and no new ones, instead of a mix of both. The names
/// are checked first: an existing directory where a file goes is refused before any work. On Ctrl-C
/// the staging directory is removed (interrupt.hpp) and the output directory keeps what it had.
class StagedOutputs {
 public:
  StagedOutputs(std::filesystem::path dir, std::string option) : dir_(std::move(dir)), option_(std::move(option)) {
    prepare_output_dir(dir_, option_);
    stage_ = dir_ / (".drn-staging-" + std::to_string(::getpid()));
    cleanup_.set(stage_);  // before it exists: an interrupt right after its creation removes it
    // Creating directories in the stage is a critical section: create_directories after the
    // watcher's remove_all would make the staging directory again and leave it behind.
    const CriticalSection creating;
    std::error_code ec;
    std::filesystem::remove_all(stage_, ec);
    std::filesystem::create_directories(stage_, ec);
    if (ec) throw InputError(option_ + " '" + dir_.string() + "': cannot create '" + stage_.string() + "' (" + ec.message() + ")");
  }
  StagedOutputs(const StagedOutputs&) = delete;
  StagedOutputs& operator=(const StagedOutputs&) = delete;
  ~StagedOutputs() {
    std::error_code ec;
    std::filesystem::remove_all(stage_, ec);
  }

  /// Declares the output `relative` (e.g. "summary.json", "tracks/x.csv") and returns where to write
  /// it now. Refuses a name whose final place is an existing directory.
  std::string file(const std::filesystem::path& relative) {
    const auto final_path = dir_ / relative;
    std::error_code ec;
    if (std::filesystem::is_directory(final_path, ec)) {
      throw InputError(option_ + " '" + dir_.string() + "': '" + final_path.string() +
                       "' is a directory; expected to write a file there");
    }
    const auto staged = stage_ / relative;
    const CriticalSection creating;  // as in the constructor
    std::filesystem::create_directories(staged.parent_path(), ec);
    files_.push_back(relative);
    return staged.string();
  }

  /// Moves every declared file into the output directory (all of them: an interrupt waits).
  void commit() {
    const CriticalSection whole_set;
    for (const auto& rel : files_) {
      const auto final_path = dir_ / rel;
      std::error_code ec;
      std::filesystem::create_directories(final_path.parent_path(), ec);
      std::filesystem::rename(stage_ / rel, final_path, ec);
      if (ec) throw InputError("cannot move '" + (stage_ / rel).string() + "' to '" + final_path.string() + "' (" + ec.message() + ")");
    }
    files_.clear();
  }

 private:
  std::filesystem::path dir_, stage_;
  std::string option_;
  std::vector<std::filesystem::path> files_;
  CleanupPath cleanup_;  // released after the destructor's remove_all (members outlive the body)
};

/// CLI11 accepts "-1" for an unsigned option and wraps it to 2^64 - 1 (a seed the user did not
/// ask for); this validator refuses a leading minus sign.
inline CLI::Validator non_negative_integer() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const auto first = s.find_first_not_of(" \t");
        if (first != std::string::npos && s[first] == '-') return "value " + s + ": expected an integer >= 0";
        return {};
      },
      "INT >= 0");
}

/// An integer option in [lo, hi], with a message that names the range in integers (CLI::Range on an
/// integer option prints "0.000000 to 1.79769e+308").
inline CLI::Validator integer_range(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        long long v = 0;
        std::size_t used = 0;
        try {
          v = std::stoll(s, &used);
        } catch (...) {
          used = 0;
        }
        if (used == 0 || used != s.size() || v < lo || v > hi) {
          return "value '" + s + "': expected an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
        }
        return {};
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

/// A finite number in [lo, hi] for option `option`.
inline void require_finite_in(double v, double lo, double hi, const std::string& option, const std::string& unit = "") {
  if (!std::isfinite(v) || v < lo || v > hi) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s %g: expected a finite number in [%g, %g]%s%s", option.c_str(), v, lo, hi,
                  unit.empty() ? "" : " ", unit.c_str());
    throw InputError(buf);
  }
}

}  // namespace drn::cli
