#include "common/interrupt.h"

#include <atomic>
#include <csignal>

namespace darkslam {

namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int signo) {
  g_stop.store(true);
  std::signal(signo, SIG_DFL);  // a second Ctrl-C ends the process
}

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

bool interrupted() { return g_stop.load(); }

void request_interrupt() { g_stop.store(true); }

void clear_interrupt() { g_stop.store(false); }

}  // namespace darkslam
