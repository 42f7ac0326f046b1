#pragma once
// Scratch files for the libFuzzer targets of the file readers: the input bytes are written to a
// per-process file (in /dev/shm when writable, since rewriting a file on disk costs milliseconds).
#include <fcntl.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace drn::fuzz {

/// "/dev/shm/drn-fuzz-<target>-<pid><tag>" (or under /tmp).
inline std::string scratch_path(const char* target, const char* tag) {
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return std::string(dir) + "/drn-fuzz-" + target + "-" + std::to_string(getpid()) + tag;
}

/// Writes all bytes or traps: a scratch file that cannot be written is a broken harness, not a finding.
inline void write_file(const std::string& path, const std::uint8_t* data, std::size_t size) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  if (fd < 0) __builtin_trap();
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = write(fd, data + done, size - done);
    if (n <= 0) __builtin_trap();
    done += static_cast<std::size_t>(n);
  }
  close(fd);
}

}  // namespace drn::fuzz
