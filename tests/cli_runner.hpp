// Runs the boostdesign CLI as a user would (a child process), capturing exit code and output.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace boostdesign::testing {

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// args are passed through the shell: quote them yourself where needed.
inline CliRun run_cli(const std::string& args, const std::string& workdir) {
  const std::string out = workdir + "/.stdout", err = workdir + "/.stderr";
  const std::string cmd = "cd '" + workdir + "' && '" BOOSTDESIGN_CLI "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

// A fresh empty directory under the temp area, private to this process: the name carries the
// PID, so two suite runs at once (or CTest's parallel test processes) never share one.
inline std::string fresh_dir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("boostdesign_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

inline const std::string& source_dir() {
  static const std::string dir = BOOSTDESIGN_SOURCE_DIR;
  return dir;
}

}  // namespace boostdesign::testing
