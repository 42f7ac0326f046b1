#pragma once
// Ctrl-C (SIGINT) or SIGTERM during a command: the outputs it has begun and not finished (the
// ".partial" files of captures and text files, DIR/.drn-staging-PID, temporary files) are removed,
// drn prints one line on stderr and exits with 128 + the signal number (130 for SIGINT, 143 for
// SIGTERM), as a shell reports a process ended by that signal. Files already in place before the
// command are never touched: only what a command registered as its own is removed.
//
// Design: no signal handler. main() blocks both signals before any thread starts (threads inherit
// the mask), and one watcher thread takes them with sigwait(). The clean-up therefore runs in an
// ordinary thread, where any function may be called (a handler may call only async-signal-safe
// functions; std::filesystem::remove_all is not one), and the long loops of the libraries (frames,
// Monte Carlo runs) need no flag to poll: the watcher ends the process with _exit once the clean-up
// is done, without unwinding the other threads. Three things keep it consistent with the main thread:
//  - CleanupPath (RAII): a path is removed on interrupt while it is registered, i.e. while it is the
//    command's own unfinished output; unregistered when committed or removed normally.
//  - CriticalSection (RAII): moving a set of finished outputs into place (synth's capture, .cfg and
//    truth; a staging directory's files) holds the interrupt back until the set is complete, so the
//    set appears whole or not at all.
//  - start_child(): a child drn (demo --capture) is started under the registry's lock; on interrupt
//    the watcher passes the signal on and waits until the child has cleaned up and ended.
// A thread that reaches the registry after the interrupt (registering, leaving a critical section,
// reaping the child, or main() finishing) waits there for the watcher's _exit. A critical section
// holds only bounded work (creating a file or directory, renames): one around a computation would make
// a hung command deaf to SIGTERM (timeout(1) could no longer stop it).
//
// The registry lives in the executable (interrupt.cpp). libdrn_cli_sim.so (demo, simulate, reproduce,
// microdoppler) has its own copy of these inline functions but is handed the executable's registry
// when it is loaded (drn_cli_attach_interrupts); without one (a test linking the module alone) every
// call is a no-op.
#include <signal.h>
#include <sys/types.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace drn::cli {

class InterruptRegistry {
 public:
  /// Registers `path` (a file or a directory tree) for removal on interrupt; returns its key.
  std::uint64_t add(std::filesystem::path path) {
    std::unique_lock<std::mutex> lock(mutex_);
    // Inside a critical section the watcher has removed nothing yet: the path will be removed.
    if (critical_ == 0) wait_if_interrupted(lock);
    paths_.emplace_back(++last_key_, std::move(path));
    return last_key_;
  }
  void remove(std::uint64_t key) {
    std::unique_lock<std::mutex> lock(mutex_);
    for (auto it = paths_.begin(); it != paths_.end(); ++it)
      if (it->first == key) {
        paths_.erase(it);
        break;
      }
  }
  void enter_critical() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (critical_ == 0) wait_if_interrupted(lock);  // a nested section goes on: the watcher waits for the outer
    ++critical_;
  }
  void leave_critical() {
    std::unique_lock<std::mutex> lock(mutex_);
    --critical_;
    changed_.notify_all();
    wait_if_interrupted(lock);
  }
  /// fork + execv(path, argv) with the signals unblocked in the child; the child's pid (-1 if fork
  /// failed). Under the lock, so that an interrupt either finds the child registered or comes before
  /// the fork (then no child is started: this thread waits for the exit).
  pid_t start_child(const char* path, char* const argv[]) {
    std::unique_lock<std::mutex> lock(mutex_);
    wait_if_interrupted(lock);
    const pid_t pid = ::fork();
    if (pid == 0) {
      // The child inherited the blocked mask (exec keeps it): restore drn's original one, then
      // exec. Only async-signal-safe calls between fork and exec.
      pthread_sigmask(SIG_SETMASK, &original_mask, nullptr);
      ::execv(path, argv);
      ::_exit(127);
    }
    if (pid > 0) child_ = pid;
    return pid;
  }
  /// Called once the child started by start_child() has been reaped (waitpid returned).
  void child_ended() {
    std::unique_lock<std::mutex> lock(mutex_);
    child_ = 0;
    changed_.notify_all();
    wait_if_interrupted(lock);
  }
  /// A child ended by an interrupt (exit code 130 or 143, or killed by SIGINT/SIGTERM) before this
  /// process's own signal was handled (a terminal signals both; the child's watcher may come first),
  /// or without one (only the child was signalled): the parent is interrupted too, with `signal`.
  /// Does not return: the watcher's _exit ends the process.
  [[noreturn]] void interrupt_self(int signal) {
    ::kill(::getpid(), signal);  // merges with a pending one: handled once
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) changed_.wait(lock);
  }
  /// End of main(): an interrupt that comes later finds the command finished and is ignored; one
  /// already being handled ends the process with its exit code.
  void finish() {
    std::unique_lock<std::mutex> lock(mutex_);
    wait_if_interrupted(lock);
    finished_ = true;
  }

  /// The signal mask drn started with (set by install_interrupt_handling), given back to children.
  sigset_t original_mask{};

  /// The watcher's part, after sigwait() returned `signal`: waits for a critical section and a child
  /// to end, removes the registered paths and returns the number removed (false if finished).
  bool handle(int signal, int& removed) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (finished_) return false;
    signal_ = signal;
    changed_.wait(lock, [&] { return critical_ == 0; });
    if (child_ > 0) {
      ::kill(child_, signal);
      changed_.wait(lock, [&] { return child_ == 0; });
    }
    removed = 0;
    for (const auto& [key, path] : paths_) {
      // A thread may be creating a file in a staging directory while it is removed (ENOTEMPTY):
      // retried a few times. Once it is gone nothing is made there again: no file can be created in
      // a missing directory, and the stage's directories are made in critical sections.
      for (int attempt = 0; attempt < 20; ++attempt) {
        std::error_code ec;
        const auto n = std::filesystem::remove_all(path, ec);
        if (!ec) {
          removed += n != 0;
          break;
        }
      }
    }
    paths_.clear();
    return true;
  }

 private:
  void wait_if_interrupted(std::unique_lock<std::mutex>& lock) {
    while (signal_ != 0) changed_.wait(lock);  // the watcher's _exit ends the wait
  }

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::pair<std::uint64_t, std::filesystem::path>> paths_;
  std::uint64_t last_key_ = 0;
  int critical_ = 0;
  pid_t child_ = 0;
  int signal_ = 0;
  bool finished_ = false;
};

/// This image's registry (null: interrupts are not handled, every call below is a no-op).
inline InterruptRegistry*& interrupt_registry() {
  static InterruptRegistry* registry = nullptr;
  return registry;
}

/// Blocks SIGINT and SIGTERM in the calling thread (and so in every thread it starts) and starts the
/// watcher thread. A signal that drn inherited as ignored (nohup, a background job of a
/// non-interactive shell) stays ignored. Called first thing in main(), in the executable only
/// (interrupt.cpp).
void install_interrupt_handling();

/// Registers `path` for removal on interrupt for the lifetime of the object (release() earlier).
class CleanupPath {
 public:
  CleanupPath() = default;
  explicit CleanupPath(std::filesystem::path path) { set(std::move(path)); }
  CleanupPath(const CleanupPath&) = delete;
  CleanupPath& operator=(const CleanupPath&) = delete;
  ~CleanupPath() { release(); }
  void set(std::filesystem::path path) {
    release();
    if (InterruptRegistry* r = interrupt_registry()) key_ = r->add(std::move(path));
  }
  void release() {
    if (key_ != 0)
      if (InterruptRegistry* r = interrupt_registry()) r->remove(key_);
    key_ = 0;
  }

 private:
  std::uint64_t key_ = 0;
};

/// Holds an interrupt back while outputs are moved into place.
class CriticalSection {
 public:
  CriticalSection() {
    if (InterruptRegistry* r = interrupt_registry()) r->enter_critical();
  }
  CriticalSection(const CriticalSection&) = delete;
  CriticalSection& operator=(const CriticalSection&) = delete;
  ~CriticalSection() {
    if (InterruptRegistry* r = interrupt_registry()) r->leave_critical();
  }
};

}  // namespace drn::cli
