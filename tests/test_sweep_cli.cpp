// `boostdesign sweep` and `boostdesign merge` as users run them (issue 5): exit codes, and
// two shards run through GNU parallel then merged into exactly the bytes of a single run.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "environment.hpp"
#include "test_sweep_scratch.hpp"

namespace bt = boostdesign::testing;
using json = nlohmann::json;

namespace {

const char* const kOutputs[] = {"results.csv", "results.jsonl", "summary.json", "junit.xml"};

std::string ci_sweep() { return "'" + bt::source_dir() + "/configs/sweeps/ci.json'"; }

int expected_exit(const std::string& dir) {
  const json s = json::parse(bt::slurp(dir + "/summary.json"));
  return s["counts"]["fail"].get<int>() == 0 ? 0 : 1;
}

}  // namespace

TEST(SweepCli, GnuParallelShardsMergeToSingleRunBytes) {
  BOOSTDESIGN_REQUIRE(bt::Prerequisite::GnuParallel);
  const std::string dir = bt::scratch("sweep_cli_parallel");
  const bt::CliRun single = bt::run_cli("sweep " + ci_sweep() + " -j 2 -o single", dir);
  ASSERT_TRUE(single.exit_code == 0 || single.exit_code == 1) << single.err;
  EXPECT_EQ(single.exit_code, expected_exit(dir + "/single"));
  EXPECT_EQ(json::parse(bt::slurp(dir + "/single/summary.json"))["validated"], true);

  // Two single-threaded shard processes side by side, as docs/sweeps.md shows.
  const std::string cmd = "cd '" + dir + "' && parallel --will-cite -j 2 '" BOOSTDESIGN_CLI "' sweep " +
                          ci_sweep() + " -j 1 --shard {}/2 -o shard-{} ::: 1 2 >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  // parallel's exit status is the number of failed jobs; a shard fails (1) when one of its points does.
  int failing_shards = 0;
  for (const char* k : {"1", "2"}) failing_shards += expected_exit(dir + "/shard-" + k);
  EXPECT_EQ(WEXITSTATUS(status), failing_shards);

  const bt::CliRun merged = bt::run_cli("merge shard-2 shard-1 -o merged", dir);
  EXPECT_EQ(merged.exit_code, single.exit_code) << merged.err;
  for (const char* f : kOutputs) {
    const std::string a = bt::slurp(dir + "/single/" + f), b = bt::slurp(dir + "/merged/" + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == b) << f << " differs between the single run and the merged shards";
  }
}

TEST(SweepCli, ExitCodes) {
  const std::string dir = bt::scratch("sweep_cli_exit");
  // 2: a bad sweep file, with the path and the rule on stderr, and no outputs.
  std::ofstream(dir + "/bad.json") << R"({"base": ")" + bt::source_dir() +
                                          R"(/configs/paper.json", "grid": {"controller.alpah": [1]}})";
  const bt::CliRun bad = bt::run_cli("sweep bad.json -o out", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("grid.controller.alpah"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("did you mean controller.alpha"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::ifstream(dir + "/out/results.csv").good());
  // 1: some points fail (α = 5000 1/s is above ᾱ), every point still recorded.
  std::ofstream(dir + "/failing.json") << R"({"base": ")" + bt::source_dir() +
                                              R"(/configs/paper.json", "grid": {"controller.alpha": [40, 5000]}})";
  const bt::CliRun failing = bt::run_cli("sweep failing.json --no-validate -o failing", dir);
  EXPECT_EQ(failing.exit_code, 1) << failing.err;
  const json s = json::parse(bt::slurp(dir + "/failing/summary.json"));
  EXPECT_EQ(s["counts"]["pass"], 1);
  EXPECT_EQ(s["counts"]["infeasible"], 1);
  // 0: every point passes (a one-point sweep of the paper design without validation).
  std::ofstream(dir + "/one.json") << R"({"base": ")" + bt::source_dir() + R"(/configs/paper.json"})";
  EXPECT_EQ(bt::run_cli("sweep one.json --no-validate -o one", dir).exit_code, 0);
  // Usage errors: a malformed --shard, merge without directories.
  EXPECT_EQ(bt::run_cli("sweep one.json --shard 3/2 -o x", dir).exit_code, 2);
  EXPECT_NE(bt::run_cli("merge -o x", dir).exit_code, 0);
}
