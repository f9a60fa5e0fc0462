// Stopping on SIGINT (Ctrl-C) and SIGTERM (a cluster's time limit, `kill`):
// the handler only records the signal; a run ends at its next force
// evaluation with status "interrupted" in run.json (what was written is
// kept), and a sweep passes the signal on to its points and tabulates the
// finished ones.
#pragma once

#include "myodem/error.h"

namespace myodem {

// Installs the handlers (once per process; without SA_RESTART, so a blocked
// waitpid returns with EINTR), except for a signal the process was started
// with ignored (a shell's background job: SIGINT).
void install_stop_handlers();

// 0, or the signal received since install_stop_handlers.
int stop_signal();

// For tests: as if `sig` had been received (0: clears it).
void set_stop_signal(int sig);

// "SIGINT (Ctrl-C)", "SIGTERM", ...
const char* signal_description(int sig);

// Thrown where a run notices the signal.
class Interrupted : public RunFailure {
 public:
  explicit Interrupted(int sig);
  int signal() const { return signal_; }

 private:
  int signal_;
};

// Throws Interrupted when a signal has been received.
inline void stop_if_signalled() {
  if (const int sig = stop_signal()) throw Interrupted(sig);
}

}  // namespace myodem
