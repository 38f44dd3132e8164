// Issue 11, the pipeline side: one pass for synth and sweep, the status vocabulary, the exit code
// of every failure class, all-or-nothing outputs, signals, bounded work, generated-C validity
// and the plotter started without a shell. Every class ends in its documented exit code, one
// line on stderr, and nothing half-written.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "boostdesign/config.hpp"
#include "boostdesign/pipeline.hpp"
#include "cli_runner.hpp"
#include "environment.hpp"
#include "io.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json paper_json() { return json::parse(slurp(source_dir() + "/configs/paper.json")); }

std::string write_json(const std::string& path, const json& j) {
  std::ofstream(path) << j.dump(2);
  return path;
}

// Every file below dir (relative names), sorted.
std::set<std::string> tree(const std::string& dir) {
  std::set<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) out.insert(fs::relative(e.path(), dir).string());
  return out;
}

// Staged temporaries and backups anywhere below dir.
std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> out;
  for (const std::string& f : tree(dir))
    if (f.find(".tmp.") != std::string::npos || f.find(".bak.") != std::string::npos) out.push_back(f);
  return out;
}

// One line on stderr, naming what it says.
void expect_one_line(const CliRun& r, const std::string& needle) {
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

// The CLI as a child process that the test can signal: argv, no shell; stdout/stderr to files.
struct Child {
  pid_t pid = -1;
  static Child start(const std::vector<std::string>& args, const std::string& workdir) {
    std::vector<std::string> a{BOOSTDESIGN_CLI};
    a.insert(a.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, (workdir + "/.child_out").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, (workdir + "/.child_err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    Child c;
    const std::string cwd = fs::current_path().string();
    fs::current_path(workdir);
    const int err = posix_spawn(&c.pid, a[0].c_str(), &fa, nullptr, argv.data(), environ);
    fs::current_path(cwd);
    posix_spawn_file_actions_destroy(&fa);
    if (err != 0) c.pid = -1;
    return c;
  }
  // Exit code, or -signal when it was killed.
  int wait() const {
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  }
};

// Waits until a staged temporary shows up below dir (the run is in its long loop), at most 60 s.
bool wait_for_temporary(const std::string& dir) {
  for (int i = 0; i < 6000; ++i) {
    if (!temporaries(dir).empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

}  // namespace

// ---------------------------------------------------------------- vocabulary, pipeline

TEST(Pipeline, StatusNamesAreOneVocabulary) {
  std::set<std::string> names;
  for (RunStatus s : {RunStatus::Done, RunStatus::ValidationFailed, RunStatus::InvalidConfig, RunStatus::Infeasible,
                      RunStatus::SolverFailure, RunStatus::DesignRefused, RunStatus::OutputError,
                      RunStatus::Interrupted, RunStatus::InternalError})
    names.insert(to_string(s));
  EXPECT_EQ(names.size(), 9u);
  EXPECT_EQ(names.count("done"), 1u);
  EXPECT_EQ(names.count("solver_failure"), 1u);  // never "solver-failure"
  // The design step's names in report.json are the pipeline's.
  EXPECT_STREQ(to_string(DesignStatus::Done), to_string(RunStatus::Done));
  EXPECT_STREQ(to_string(DesignStatus::Infeasible), to_string(RunStatus::Infeasible));
  EXPECT_STREQ(to_string(DesignStatus::SolverFailure), to_string(RunStatus::SolverFailure));
}

// The f_ctrl rule applies through the pipeline, so synth and every sweep point agree.
TEST(Pipeline, ControlRateRuleAppliesToEveryCaller) {
  json j = paper_json();
  j["firmware"] = {{"f_ctrl", 1e6}};  // below 4 samples in the shortest phase: 7.2 MHz
  try {
    (void)parse_config(j);
    ADD_FAILURE() << "f_ctrl = 1 MHz accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "firmware.f_ctrl");
    EXPECT_NE(std::string(e.what()).find("must be at least 7200000 Hz"), std::string::npos) << e.what();
  }

  const std::string dir = fresh_dir("pipeline_fctrl_sweep");
  json sweep = {{"name", "fctrl"}, {"base", j}, {"grid", {{"controller.alpha", {40}}}}};
  write_json(dir + "/sweep.json", sweep);
  // The sweep file's base is a config like any other: refused at load, nothing written.
  const CliRun s = run_cli("sweep sweep.json -j 1 --no-validate -q -o out", dir);
  EXPECT_EQ(s.exit_code, 2) << s.err;
  EXPECT_NE(s.err.find("base.firmware.f_ctrl"), std::string::npos) << s.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// ---------------------------------------------------------------- wrong exit codes

// ᾱ is reported as proven feasible, so α = ᾱ designs (it used to be a singular phase-1 Newton
// system, exit 4), with a certificate.
TEST(PipelineExit, AlphaEqualToReportedAlphaMaxDesigns) {
  const std::string dir = fresh_dir("pipeline_alpha_max");
  ASSERT_EQ(run_cli("synth '" + source_dir() + "/configs/paper.json' --no-validate -q -o first", dir).exit_code, 0);
  const double alpha_max = json::parse(slurp(dir + "/first/report.json"))["lmi"]["alpha_max"].get<double>();
  json j = paper_json();
  j["controller"]["alpha"] = alpha_max;
  write_json(dir + "/at_max.json", j);
  const CliRun r = run_cli("synth at_max.json --no-validate -q -o out", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = json::parse(slurp(dir + "/out/report.json"));
  EXPECT_EQ(report["status"], "done");
  EXPECT_TRUE(report["lmi"]["certificate"]["valid"].get<bool>());
  for (const json& e : report["lmi"]["certificate"]["max_eig_lmi"]) EXPECT_LT(e.get<double>(), 0.0);
}

// Any α at or above the proven-infeasible bound is infeasible (3), however large: 1e308 used to
// overflow the shifted LMI into a solver failure (4).
TEST(PipelineExit, HugeAlphaIsInfeasibleNotSolverFailure) {
  const std::string dir = fresh_dir("pipeline_alpha_huge");
  for (double alpha : {1e308, 1e4, 1000.0}) {
    json j = paper_json();
    j["controller"]["alpha"] = alpha;
    write_json(dir + "/c.json", j);
    const CliRun r = run_cli("synth c.json --no-validate -o out", dir);
    EXPECT_EQ(r.exit_code, 3) << alpha << ": " << r.err;
    expect_one_line(r, "alpha_max = 850.845 1/s");
    EXPECT_FALSE(fs::exists(dir + "/out")) << alpha;
    const CliRun js = run_cli("synth c.json --no-validate --json -o out", dir);
    EXPECT_EQ(json::parse(js.out)["status"], "infeasible");
    // With validation on, the progress line is printed only when validation starts: still one line.
    expect_one_line(run_cli("synth c.json -o out", dir), "is not feasible");
  }
}

// A design that a later step refuses (codegen: a number that no float literal holds) is exit 3
// with the emitted table named, and leaves no folder (it used to be exit 5 with an empty one).
TEST(PipelineExit, CodegenRefusalIsExitThreeAndWritesNothing) {
  const std::string dir = fresh_dir("pipeline_codegen_refusal");
  json j = paper_json();
  j["firmware"] = {{"f_ctrl", 1e39}};
  j["hysteresis"] = {{"calibration", "formula"}};  // the calibration would refuse such a rate first
  write_json(dir + "/c.json", j);
  const CliRun r = run_cli("synth c.json --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  expect_one_line(r, "bd_paper_f_ctrl_Hz: 1e+39 is outside the float range");
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// `merge -o` into a path that cannot be a folder is an output error (5), not a usage error (2);
// `--shard 1/1` writes shard.json, so its outputs merge into the bytes of an unsharded run.
TEST(PipelineExit, ShardOneOfOneMergesAndMergeOutputErrorIsFive) {
  const std::string dir = fresh_dir("pipeline_merge");
  json sweep = {{"name", "tiny"}, {"base", paper_json()}, {"grid", {{"controller.alpha", {20, 40}}}}};
  write_json(dir + "/sweep.json", sweep);
  ASSERT_EQ(run_cli("sweep sweep.json -j 1 --no-validate -q -o single", dir).exit_code, 0);
  ASSERT_EQ(run_cli("sweep sweep.json -j 1 --no-validate -q --shard 1/1 -o shard", dir).exit_code, 0);
  EXPECT_TRUE(fs::exists(dir + "/shard/shard.json"));
  EXPECT_FALSE(fs::exists(dir + "/single/shard.json"));
  const CliRun m = run_cli("merge shard -o merged -q", dir);
  ASSERT_EQ(m.exit_code, 0) << m.err;
  for (const char* f : {"results.csv", "results.jsonl", "summary.json", "junit.xml"})
    EXPECT_EQ(slurp(dir + "/merged/" + f), slurp(dir + "/single/" + f)) << f;

  std::ofstream(dir + "/a_file") << "x";
  const CliRun bad = run_cli("merge shard -o a_file/sub", dir);
  EXPECT_EQ(bad.exit_code, 5) << bad.err;
  expect_one_line(bad, "a_file/sub");
}

// ---------------------------------------------------------------- silent results

// A custom scenario that overflows the controller (inf - inf in its surface) ends non_finite,
// exit 1, not completed / 0.
TEST(PipelineSilent, NonFiniteCustomScenarioIsNotCompleted) {
  const std::string dir = fresh_dir("pipeline_non_finite");
  json j = paper_json();
  j["scenarios"] = {{"boom",
                     {{"t_end", 0.01},
                      {"estimator", true},
                      {"vin", {{{"t", 0}, {"value", 350}}, {{"t", 0.002}, {"value", 1e300}}}}}}};
  write_json(dir + "/c.json", j);
  const CliRun r = run_cli("simulate c.json -s boom -q -o out", dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  expect_one_line(r, "non_finite");
  EXPECT_EQ(json::parse(slurp(dir + "/out/boom_metrics.json"))["status"], "non_finite");
}

// A general exo-model whose pole placement fails silently (κ = 0: the poles stay those of A_p,
// −1…−12 1/s) is refused even with --no-validate: exit 2 naming the estimator.
TEST(PipelineSilent, FailedPolePlacementIsRefused) {
  const std::string dir = fresh_dir("pipeline_poles");
  const int m = 12;
  json A = json::array(), C = {json::array(), json::array()};
  for (int i = 0; i < m; ++i) {
    json row = json::array();
    for (int k = 0; k < m; ++k) row.push_back(i == k ? -(i + 1.0) : 0.0);
    A.push_back(row);
    C[0].push_back(i < m / 2 ? 1.0 : 0.0);
    C[1].push_back(i < m / 2 ? 0.0 : 1.0);
  }
  json j = paper_json();
  j["estimator"] = {{"model", "general"}, {"A_p", A}, {"C_p", C}, {"lambda", 4000}, {"gamma", 2.5}, {"r", 1}};
  write_json(dir + "/c.json", j);
  const CliRun r = run_cli("synth c.json --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  expect_one_line(r, "estimator = A_p/C_p: pole placement failed");
  EXPECT_NE(r.err.find("mean pole -6.5 1/s"), std::string::npos) << r.err;  // trace(A_p)/12: κ = 0
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// ---------------------------------------------------------------- bounded work and output

// Work beyond a stated bound is refused before it starts, with the rule and the number: a tiny
// λ (validation horizons ∝ 1/λ), a huge fs (Ts = 1/(100 fs)), a tiny Ts, and a CSV row count.
TEST(PipelineBounds, WorkBeyondTheBoundIsRefusedAtOnce) {
  const std::string dir = fresh_dir("pipeline_bounds");
  struct Case {
    const char* what;
    std::string command;
    const char* needle;
  };
  // The formula's h (no calibration) reaches the validation and run bounds; the calibration has
  // its own bound (the last config).
  json tiny_lambda = paper_json();
  tiny_lambda["estimator"]["lambda"] = 1e-9;
  tiny_lambda["hysteresis"] = {{"calibration", "formula"}};
  write_json(dir + "/tiny_lambda.json", tiny_lambda);
  json huge_fs = paper_json();
  huge_fs["controller"]["fs"] = 1e14;
  huge_fs["hysteresis"] = {{"calibration", "formula"}};
  write_json(dir + "/huge_fs.json", huge_fs);
  json tiny_ts = paper_json();
  tiny_ts["simulation"] = {{"Ts", 1e-15}, {"controller_period", 1e-15}};
  tiny_ts["firmware"] = {{"f_ctrl", 1e15}};
  tiny_ts["hysteresis"] = {{"calibration", "formula"}};
  write_json(dir + "/tiny_ts.json", tiny_ts);
  tiny_ts.erase("hysteresis");
  write_json(dir + "/tiny_ts_calibrated.json", tiny_ts);
  const std::string paper = "'" + source_dir() + "/configs/paper.json'";
  const std::vector<Case> cases{
      {"tiny lambda, synth", "synth tiny_lambda.json -q -o out", "steps per validation"},
      {"huge fs, synth", "synth huge_fs.json -q -o out", "steps per validation"},
      {"tiny Ts, simulate", "simulate tiny_ts.json -q -o out", "steps per run"},
      {"tiny Ts, calibration", "synth tiny_ts_calibrated.json -q -o out", "the calibration would simulate"},
      {"CSV rows", "simulate " + paper + " --decimation 1 -q -o out", "rows (raise the decimation)"},
  };
  for (const Case& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const CliRun r = run_cli(c.command, dir);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.exit_code, 2) << c.what << ": " << r.err;
    expect_one_line(r, c.needle);
    EXPECT_LT(s, 30.0) << c.what;  // refused up front (a started run would take hours to 1e10 years)
    EXPECT_FALSE(fs::exists(dir + "/out")) << c.what;
  }
}

// An output beyond the size bound is refused before anything is written (a value kept verbatim,
// such as "scenarios", used to be re-printed into an 800 MB design.json).
TEST(PipelineBounds, OversizedOutputIsRefusedBeforeWriting) {
  const std::string dir = fresh_dir("pipeline_output_size");
  Config cfg = parse_config(paper_json());
  cfg.extra["scenarios"] = std::string(kMaxArtifactBytes + 1, 'x');  // past the loader, on purpose
  PipelineOptions o;
  o.validate = false;
  o.out_dir = dir + "/out";
  const PipelineResult r = run_pipeline(cfg, o);
  EXPECT_EQ(r.status, RunStatus::InvalidConfig);
  EXPECT_NE(r.message.find("design.json would be 6711"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("bytes: every output is limited to 67108864 bytes (64 MiB)"), std::string::npos)
      << r.message;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// ---------------------------------------------------------------- all-or-nothing outputs

// Rollback: when one rename of the set fails, the files already renamed get their old contents
// back and the others were never touched.
TEST(PipelineOutputs, AtomicFileSetRollsBackAPartialCommit) {
  const std::string dir = fresh_dir("pipeline_atomic");
  for (const char* f : {"a", "b", "c"}) std::ofstream(dir + "/" + f) << "old " << f;
  {
    AtomicFileSet set;
    set.stage(dir + "/a", "new a");
    set.stage_path(dir + "/b");  // registered but never written: its rename fails (ENOENT)
    set.stage(dir + "/c", "new c");
    EXPECT_THROW(set.commit(), OutputError);
  }
  for (const char* f : {"a", "b", "c"}) EXPECT_EQ(slurp(dir + "/" + f), std::string("old ") + f) << f;
  EXPECT_TRUE(temporaries(dir).empty());
  {
    AtomicFileSet set;
    set.stage(dir + "/a", "new a");
    set.stage(dir + "/d", "new d");
    set.commit();
  }
  EXPECT_EQ(slurp(dir + "/a"), "new a");
  EXPECT_EQ(slurp(dir + "/d"), "new d");
  EXPECT_TRUE(temporaries(dir).empty());
}

// Over an earlier design, an output that cannot be written (here a directory where design.json
// goes) leaves every earlier file as it was: exit 5, no new file in place, no temporary.
TEST(PipelineOutputs, UnwritableOutputKeepsTheEarlierSet) {
  const std::string dir = fresh_dir("pipeline_mixed_set");
  ASSERT_EQ(run_cli("synth '" + source_dir() + "/configs/paper.json' --no-validate -q -o out", dir).exit_code, 0);
  fs::remove(dir + "/out/design.json");
  fs::create_directories(dir + "/out/design.json/blocker");
  std::map<std::string, std::string> before;
  for (const std::string& f : tree(dir + "/out"))
    if (fs::is_regular_file(dir + "/out/" + f)) before[f] = slurp(dir + "/out/" + f);
  json j = paper_json();
  j["controller"]["alpha"] = 80;  // a different design: every file would change
  write_json(dir + "/c.json", j);
  const CliRun r = run_cli("synth c.json --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 5) << r.err;
  expect_one_line(r, "design.json");
  for (const auto& [f, bytes] : before) EXPECT_EQ(slurp(dir + "/out/" + f), bytes) << f;
  EXPECT_TRUE(temporaries(dir + "/out").empty());
}

// A kill -9 leaves temporaries nobody removes; the next run over the same output set removes
// those of dead processes (and leaves a live process's alone).
TEST(PipelineOutputs, StaleTemporariesAreRemovedByTheNextRun) {
  const std::string dir = fresh_dir("pipeline_stale");
  fs::create_directories(dir + "/out");
  pid_t dead = 4000000;
  while (kill(dead, 0) == 0 || errno != ESRCH) --dead;
  const std::string stale = "report.json.tmp." + std::to_string(dead);
  const std::string stale_bak = "paper_params.h.bak." + std::to_string(dead);
  const std::string live = "report.json.tmp." + std::to_string(getpid());
  for (const std::string& f : {stale, stale_bak, live}) std::ofstream(dir + "/out/" + f) << "partial";
  ASSERT_EQ(run_cli("synth '" + source_dir() + "/configs/paper.json' --no-validate -q -o out", dir).exit_code, 0);
  EXPECT_FALSE(fs::exists(dir + "/out/" + stale));
  EXPECT_FALSE(fs::exists(dir + "/out/" + stale_bak));
  EXPECT_TRUE(fs::exists(dir + "/out/" + live));
}

// ---------------------------------------------------------------- signals

// SIGINT or SIGTERM in the middle of a long simulate (a CSV streaming into its temporary) or a
// sweep (-j 1 in process, -j 2 with workers): exit 130 / 143, one line, no temporary, and no new
// output in place.
TEST(PipelineSignals, InterruptedRunsLeaveNoTemporaries) {
  struct Case {
    const char* what;
    std::vector<std::string> args;
    int sig;
  };
  const std::string paper = source_dir() + "/configs/paper.json";
  const std::string sweep = source_dir() + "/configs/sweeps/ci.json";
  const std::vector<Case> cases{
      {"simulate, SIGINT", {"simulate", paper, "--t-end", "5", "--decimation", "200", "-q", "-o", "out"}, SIGINT},
      {"simulate, SIGTERM", {"simulate", paper, "--t-end", "5", "--decimation", "200", "-q", "-o", "out"}, SIGTERM},
      {"sweep -j 1, SIGINT", {"sweep", sweep, "-j", "1", "-q", "-o", "out"}, SIGINT},
      {"sweep -j 2, SIGTERM", {"sweep", sweep, "-j", "2", "-q", "-o", "out"}, SIGTERM},
  };
  for (const Case& c : cases) {
    const std::string dir = fresh_dir("pipeline_signal");
    const Child child = Child::start(c.args, dir);
    ASSERT_GT(child.pid, 0) << c.what;
    ASSERT_TRUE(wait_for_temporary(dir + "/out")) << c.what;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    kill(child.pid, c.sig);
    const int code = child.wait();
    EXPECT_EQ(code, 128 + c.sig) << c.what << ": " << slurp(dir + "/.child_err");
    const std::string err = slurp(dir + "/.child_err");
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.what << ": " << err;
    EXPECT_NE(err.find("interrupted by signal " + std::to_string(c.sig)), std::string::npos) << err;
    EXPECT_TRUE(temporaries(dir + "/out").empty()) << c.what;
    EXPECT_TRUE(tree(dir + "/out").empty()) << c.what << ": " << *tree(dir + "/out").begin();
  }
}

// SIGINT while synth validates (a slow estimator, λ = 40 1/s: about 5 s of validation runs):
// exit 130, and neither the output folder nor any artifact exists (they come after validation).
TEST(PipelineSignals, SynthInterruptedDuringValidationWritesNothing) {
  const std::string dir = fresh_dir("pipeline_synth_sigint");
  json j = paper_json();
  j["estimator"]["lambda"] = 40;
  write_json(dir + "/slow.json", j);
  const Child child = Child::start({"synth", "slow.json", "-o", "out"}, dir);
  ASSERT_GT(child.pid, 0);
  bool validating = false;
  for (int i = 0; i < 6000 && !validating; ++i) {
    validating = slurp(dir + "/.child_err").find("validating paper") != std::string::npos;
    if (!validating) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(validating);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  kill(child.pid, SIGINT);
  EXPECT_EQ(child.wait(), 130) << slurp(dir + "/.child_err");
  EXPECT_NE(slurp(dir + "/.child_err").find("paper: interrupted by signal 2"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// A kill -9 cannot clean up: its temporary stays, and the next run writing the same outputs
// removes it.
TEST(PipelineSignals, RerunAfterKillNineRemovesItsTemporaries) {
  const std::string dir = fresh_dir("pipeline_kill9");
  const std::string paper = source_dir() + "/configs/paper.json";
  const Child child = Child::start({"simulate", paper, "--t-end", "5", "--decimation", "200", "-q", "-o", "out"}, dir);
  ASSERT_GT(child.pid, 0);
  ASSERT_TRUE(wait_for_temporary(dir + "/out"));
  kill(child.pid, SIGKILL);
  EXPECT_EQ(child.wait(), -SIGKILL);
  ASSERT_EQ(temporaries(dir + "/out").size(), 1u);  // S2.csv.tmp.<pid>, left behind
  const CliRun again = run_cli("simulate '" + paper + "' --t-end 0.01 -q -o out", dir);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_TRUE(temporaries(dir + "/out").empty());
  EXPECT_EQ(tree(dir + "/out"), (std::set<std::string>{"S2.csv", "S2_metrics.json"}));
}

// ---------------------------------------------------------------- generated C

// Names that differ only in case get distinct symbols, macros and include guards: both designs'
// headers compile into one translation unit with -Werror.
TEST(PipelineCodegen, NamesDifferingInCaseCoexistInOneTranslationUnit) {
  const std::string dir = fresh_dir("pipeline_case_names");
  for (const char* name : {"paper", "Paper", "PAPER"}) {
    json j = paper_json();
    j["name"] = name;
    write_json(dir + "/" + name + ".json", j);
    const CliRun r = run_cli(std::string("synth ") + name + ".json --no-validate -q -o out_" + name, dir);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
  }
  std::ofstream(dir + "/both.c") << "#include \"out_paper/paper_params.h\"\n"
                                    "#include \"out_paper/paper_controller.h\"\n"
                                    "#include \"out_Paper/Paper_params.h\"\n"
                                    "#include \"out_Paper/Paper_controller.h\"\n"
                                    "#include \"out_PAPER/PAPER_params.h\"\n"
                                    "#include \"out_PAPER/PAPER_controller.h\"\n"
                                    "int both_nx(void);\n"
                                    "int both_nx(void) { return BD_PAPER_NX + BD_1_PAPER_NX + BD_31_PAPER_NX; }\n";
  const std::string cmd = "cd '" + dir + "' && '" BOOSTDESIGN_C_COMPILER
                          "' -std=c99 -Wall -Wextra -Wpedantic -Werror -c both.c -o both.o 2>both.err";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(dir + "/both.err");
}

// Names whose symbols would be reserved identifiers are refused by the name rule (exit 2).
TEST(PipelineCodegen, ReservedIdentifierNamesAreRefused) {
  const std::string dir = fresh_dir("pipeline_reserved_names");
  for (const char* name : {"_", "a__b", "_paper", "paper_"}) {
    json j = paper_json();
    j["name"] = name;
    write_json(dir + "/c.json", j);
    const CliRun r = run_cli("synth c.json --no-validate -o out", dir);
    EXPECT_EQ(r.exit_code, 2) << name;
    expect_one_line(r, "name = \"" + std::string(name) + "\": must be a C identifier");
    EXPECT_FALSE(fs::exists(dir + "/out")) << name;
  }
}

// ---------------------------------------------------------------- no shell

// simulate --plot starts the plotter with an argument vector: an output path holding a quote and
// $(...) is a path, not a command.
TEST(PipelineShell, PlotPathIsNeverAShellCommand) {
  const std::string dir = fresh_dir("pipeline_plot_path");
  const std::string out = "it's $(touch pwned) `touch pwned2`";
  const Child child = Child::start({"simulate", source_dir() + "/configs/paper.json", "-s", "S1", "--t-end", "0.01",
                                    "--plot", "-q", "-o", out},
                                   dir);
  ASSERT_GT(child.pid, 0);
  const int code = child.wait();
  EXPECT_FALSE(fs::exists(dir + "/pwned"));
  EXPECT_FALSE(fs::exists(dir + "/pwned2"));
  EXPECT_TRUE(fs::exists(dir + "/" + out + "/S1.csv"));
  BOOSTDESIGN_REQUIRE(Prerequisite::Matplotlib);  // the figure itself needs matplotlib
  EXPECT_EQ(code, 0) << slurp(dir + "/.child_err");
  EXPECT_TRUE(fs::exists(dir + "/" + out + "/S1.png"));
}
