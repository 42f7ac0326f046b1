// The executable's interrupt registry and its watcher thread (interrupt.hpp says why there is no
// signal handler).
#include "interrupt.hpp"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <thread>

namespace drn::cli {

namespace {

// SIGINT and SIGTERM, less those inherited as ignored: a blocked signal is queued even when ignored
// (Linux), so sigwait() would take a Ctrl-C that the caller meant drn not to see.
sigset_t interrupt_signals() {
  sigset_t set;
  sigemptyset(&set);
  for (int signal : {SIGINT, SIGTERM}) {
    struct sigaction current {};
    if (sigaction(signal, nullptr, &current) == 0 && current.sa_handler == SIG_IGN) continue;
    sigaddset(&set, signal);
  }
  return set;
}

void watch(InterruptRegistry* registry, sigset_t set) {
  for (;;) {
    int signal = 0;
    if (sigwait(&set, &signal) != 0) continue;
    int removed = 0;
    if (!registry->handle(signal, removed)) continue;  // the command had finished: exit as it does
    char line[200];
    const int n = std::snprintf(line, sizeof line, "\ndrn: interrupted by %s; removed %d unfinished output%s, "
                                "left every earlier file as it was\n",
                                signal == SIGINT ? "SIGINT (Ctrl-C)" : "SIGTERM", removed, removed == 1 ? "" : "s");
    // A leading newline ends a progress bar's line ("\r[###   ] ..."), if one was being drawn.
    if (n > 0 && ::write(STDERR_FILENO, line, static_cast<std::size_t>(n)) < 0) {
      // nothing more to do: the exit code still says what happened
    }
    ::_exit(128 + signal);
  }
}

}  // namespace

void install_interrupt_handling() {
  const sigset_t set = interrupt_signals();
  // Never destroyed: the watcher and the last threads may use it until the process ends.
  auto* registry = new InterruptRegistry;
  pthread_sigmask(SIG_BLOCK, &set, &registry->original_mask);
  interrupt_registry() = registry;
  // Both ignored: nothing to watch (sigwait on an empty set would never return, or fail at once).
  if (sigismember(&set, SIGINT) == 1 || sigismember(&set, SIGTERM) == 1) std::thread(watch, registry, set).detach();
}

}  // namespace drn::cli
