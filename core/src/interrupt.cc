#include "interrupt.h"

#include <signal.h>

#include <atomic>
#include <string>

namespace myodem {

namespace {
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void record_signal(int sig) { g_signal.store(sig, std::memory_order_relaxed); }
}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = record_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR
  for (int sig : {SIGINT, SIGTERM}) {
    // a signal ignored by whoever started us stays ignored (a shell's
    // background job ignores SIGINT, so that Ctrl-C stops only the
    // foreground one)
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaction(sig, &action, nullptr);
  }
}

int stop_signal() { return g_signal.load(std::memory_order_relaxed); }

void set_stop_signal(int sig) { g_signal.store(sig, std::memory_order_relaxed); }

const char* signal_description(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT (Ctrl-C)";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

Interrupted::Interrupted(int sig)
    : RunFailure(std::string("interrupted by ") + signal_description(sig)), signal_(sig) {}

}  // namespace myodem
