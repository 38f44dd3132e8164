// Scratch directories for the sweep tests: private to the test process (CTest runs test
// processes in parallel, and one must not clear another's files), removed at the end of the
// run when every test passed (kept for inspection otherwise).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace boostdesign::testing {

inline std::vector<std::string>& scratch_dirs() {
  static std::vector<std::string> dirs;
  return dirs;
}

inline std::string scratch(const std::string& name) {
  scratch_dirs().push_back(fresh_dir(name));  // fresh_dir adds the PID
  return scratch_dirs().back();
}

class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!::testing::UnitTest::GetInstance()->Passed()) return;
    for (const std::string& d : scratch_dirs()) std::filesystem::remove_all(d);
  }
};

// One registration per test executable (each includes this header from one source file).
[[maybe_unused]] inline ::testing::Environment* const kScratchCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

}  // namespace boostdesign::testing
