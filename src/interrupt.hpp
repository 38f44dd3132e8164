// Cooperative interruption (SIGINT, SIGTERM): the CLI installs the handlers, the handler only
// records the signal, and the long loops (the simulator's step loop, the sweep loop) poll it and
// stop, so that the destructors of the staged outputs remove their temporaries on the way out.
#pragma once

#include <csignal>

#include "boostdesign/errors.hpp"

namespace boostdesign {

namespace detail {
// The last SIGINT/SIGTERM received, 0 for none. Written only by the handler.
inline volatile std::sig_atomic_t g_interrupt_signal = 0;
}  // namespace detail

// The signal number that asked this process to stop, or 0. Cheap: one volatile load.
inline int interrupt_signal() { return static_cast<int>(detail::g_interrupt_signal); }

// Installs the recording handler for SIGINT and SIGTERM (without SA_RESTART, so that a blocked
// poll or read returns EINTR and the loop sees the flag at once).
void install_interrupt_handlers();

// Clears the flag (tests).
void clear_interrupt();

// Throws Interrupted when a signal was received.
inline void throw_if_interrupted() {
  if (const int s = interrupt_signal()) throw Interrupted(s);
}

}  // namespace boostdesign
