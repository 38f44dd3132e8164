// What a test needs from the machine beyond the build (scripts/setup.sh installs all of it).
// A test that lacks it skips with one clear line, through this one helper:
//   BOOSTDESIGN_REQUIRE(Prerequisite::Matplotlib);
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace boostdesign::testing {

enum class Prerequisite {
  Matplotlib,   // python3 with matplotlib (scripts/plot.py, scripts/plot_sweep.py)
  GnuParallel,  // GNU parallel on PATH (the sharded sweep recipe of the README)
  ProcFs,       // Linux /proc with /proc/thread-self/children (child-process checks)
  Ngspice,      // ngspice on PATH (the exported netlists, docs/spice.md)
};

// Empty when present, else what is missing and how to get it.
inline std::string missing(Prerequisite p) {
  switch (p) {
    case Prerequisite::Matplotlib:
      return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0
                 ? ""
                 : "python3-matplotlib is not installed (apt-get install python3-matplotlib, or scripts/setup.sh)";
    case Prerequisite::GnuParallel:
      return std::system("parallel --version >/dev/null 2>&1") == 0
                 ? ""
                 : "GNU parallel is not on PATH (apt-get install parallel, or scripts/setup.sh)";
    case Prerequisite::ProcFs:
      return std::filesystem::exists("/proc/thread-self/children")
                 ? ""
                 : "/proc/thread-self/children is not available (Linux procfs with CONFIG_PROC_CHILDREN)";
    case Prerequisite::Ngspice:
      return std::system("command -v ngspice >/dev/null 2>&1") == 0
                 ? ""
                 : "the ngspice executable cannot be found on PATH (apt-get install ngspice, or scripts/setup.sh)";
  }
  return "unknown prerequisite";
}

}  // namespace boostdesign::testing

// Skips the current test with the reason when the prerequisite is missing.
#define BOOSTDESIGN_REQUIRE(p)                                                                 \
  do {                                                                                         \
    const std::string boostdesign_missing_ = ::boostdesign::testing::missing(p);               \
    if (!boostdesign_missing_.empty()) GTEST_SKIP() << "skipped: " << boostdesign_missing_;   \
  } while (0)
