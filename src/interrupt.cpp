#include "interrupt.hpp"

#include <signal.h>

namespace boostdesign {
namespace {

extern "C" void record_signal(int sig) { detail::g_interrupt_signal = sig; }

}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = record_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocked poll/read returns EINTR
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void clear_interrupt() { detail::g_interrupt_signal = 0; }

}  // namespace boostdesign
