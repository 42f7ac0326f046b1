#pragma once
// Errors for bad input. They are thrown at load time only (configuration, file headers, sizes);
// the per-frame hot path trusts validated inputs. The command line maps InputError to exit code 2.
#include <stdexcept>
#include <string>

namespace drn {

/// A file, key or value that does not fit what was expected. what() names the file, the line or
/// key, the value found and what was expected, in one sentence a user can act on.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A radar configuration (.cfg or JSON) that is invalid or inconsistent.
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace drn
