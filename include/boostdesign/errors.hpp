// The exceptions public calls throw besides ConfigError (config.hpp). Public so that a caller of
// run_sweep or validate_design can tell them apart; what throws them is private (src/io.hpp,
// src/interrupt.hpp).
#pragma once

#include <stdexcept>
#include <string>

namespace boostdesign {

// An output could not be written (exit 5 in the CLI). Thrown by everything in io.hpp
// that writes; the message names the path and the reason.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Thrown by the loops that cannot return a status of their own (the sweep) when a signal asked
// them to stop (which needs the handlers of install_interrupt_handlers, installed by the CLI).
struct Interrupted : std::runtime_error {
  int signal;
  explicit Interrupted(int sig) : std::runtime_error("interrupted by signal " + std::to_string(sig)), signal(sig) {}
};

}  // namespace boostdesign
