// Running sweeps (issue 5): rows against independent checks, failing points recorded, summary
// and JUnit consistent with the rows, byte-identical outputs for any thread count, shards that
// merge into exactly the bytes of a single run (in process and through GNU parallel + the CLI).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "boostdesign/sweep.hpp"
#include "boostdesign/validation.hpp"
#include "cli_runner.hpp"
#include "environment.hpp"
#include "test_sweep_scratch.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using json = nlohmann::json;
using ojson = nlohmann::ordered_json;
namespace bt = boostdesign::testing;
namespace fs = std::filesystem;

namespace {

const char* const kOutputs[] = {"results.csv", "results.jsonl", "summary.json", "junit.xml"};

std::string ci_sweep() { return bt::source_dir() + "/configs/sweeps/ci.json"; }

SweepOutcome run(const SweepSpec& spec, const std::string& dir, unsigned threads, unsigned k = 1,
                 unsigned n = 1, const ProgressSink& sink = {}, bool validate = false) {
  SweepOptions o;
  o.threads = threads;
  o.shard_index = k;
  o.shard_count = n;
  o.validate = validate;
  o.out_dir = dir;
  return run_sweep(spec, o, sink);
}

std::vector<ojson> rows_of(const std::string& dir) {
  std::vector<ojson> rows;
  std::istringstream in(bt::slurp(dir + "/results.jsonl"));
  for (std::string line; std::getline(in, line);) rows.push_back(ojson::parse(line));
  return rows;
}

std::vector<std::string> file_names(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

void expect_same_bytes(const std::string& a, const std::string& b) {
  EXPECT_EQ(file_names(a), file_names(b));
  for (const char* f : kOutputs) {
    const std::string x = bt::slurp(a + "/" + f), y = bt::slurp(b + "/" + f);
    EXPECT_FALSE(x.empty()) << a << "/" << f;
    EXPECT_TRUE(x == y) << f << " differs between " << a << " and " << b;
  }
}

// A minimal XML 1.0 well-formedness check (prolog, nested elements, quoted attributes, only
// the five named entities and numeric references), returning each element's attributes decoded.
struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attrs;
  std::string text;
};

std::string decode_entities(const std::string& s, bool& ok) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '<') ok = false;
    if (s[i] != '&') {
      out += s[i];
      continue;
    }
    const std::size_t semi = s.find(';', i);
    if (semi == std::string::npos) {
      ok = false;
      return out;
    }
    const std::string e = s.substr(i + 1, semi - i - 1);
    if (e == "amp") out += '&';
    else if (e == "lt") out += '<';
    else if (e == "gt") out += '>';
    else if (e == "quot") out += '"';
    else if (e == "apos") out += '\'';
    else if (e.size() > 1 && e[0] == '#') out += static_cast<char>(std::stoi(e.substr(1)));
    else ok = false;
    i = semi;
  }
  return out;
}

std::vector<XmlElement> parse_xml(const std::string& doc, bool& ok) {
  ok = true;
  std::vector<XmlElement> all;
  std::vector<std::size_t> open;
  std::size_t i = 0;
  if (doc.compare(0, 5, "<?xml") == 0) i = doc.find("?>") + 2;
  bool root_seen = false;
  while (i < doc.size() && ok) {
    const std::size_t lt = doc.find('<', i);
    const std::string text = doc.substr(i, (lt == std::string::npos ? doc.size() : lt) - i);
    const std::string decoded = decode_entities(text, ok);
    if (open.empty() && text.find_first_not_of(" \n") != std::string::npos) ok = false;
    if (!open.empty()) all[open.back()].text += decoded;
    if (lt == std::string::npos) break;
    const std::size_t gt = doc.find('>', lt);
    if (gt == std::string::npos) return ok = false, all;
    std::string tag = doc.substr(lt + 1, gt - lt - 1);
    i = gt + 1;
    if (tag[0] == '/') {
      if (open.empty() || all[open.back()].name != tag.substr(1)) return ok = false, all;
      open.pop_back();
      continue;
    }
    const bool self_closing = tag.back() == '/';
    if (self_closing) tag.pop_back();
    if (open.empty() && root_seen) return ok = false, all;  // one root element
    root_seen = true;
    XmlElement el;
    std::size_t p = tag.find(' ');
    el.name = tag.substr(0, p);
    while (p != std::string::npos && p < tag.size()) {
      p = tag.find_first_not_of(' ', p);
      if (p == std::string::npos) break;
      const std::size_t eq = tag.find('=', p);
      if (eq == std::string::npos || eq + 1 >= tag.size() || tag[eq + 1] != '"') return ok = false, all;
      const std::size_t close = tag.find('"', eq + 2);
      if (close == std::string::npos) return ok = false, all;
      const std::string name = tag.substr(p, eq - p);
      if (el.attrs.count(name)) ok = false;
      el.attrs[name] = decode_entities(tag.substr(eq + 2, close - eq - 2), ok);
      p = close + 1;
    }
    all.push_back(el);
    if (!self_closing) open.push_back(all.size() - 1);
  }
  if (!open.empty() || !root_seen) ok = false;
  return all;
}

// A shared single-threaded reference run of configs/sweeps/ci.json.
class CiSweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    spec_ = new SweepSpec(load_sweep(ci_sweep()));
    dir_ = new std::string(bt::scratch("sweep_ci_j1"));
    outcome_ = new SweepOutcome(run(*spec_, *dir_, 1));
  }
  static void TearDownTestSuite() {
    delete spec_;
    delete dir_;
    delete outcome_;
  }
  static SweepSpec* spec_;
  static std::string* dir_;
  static SweepOutcome* outcome_;
};
SweepSpec* CiSweep::spec_ = nullptr;
std::string* CiSweep::dir_ = nullptr;
SweepOutcome* CiSweep::outcome_ = nullptr;

}  // namespace

TEST_F(CiSweep, RowsMatchPointsAndIndependentChecks) {
  const std::vector<ojson> rows = rows_of(*dir_);
  ASSERT_EQ(rows.size(), point_count(*spec_));
  const std::vector<std::string> columns = result_columns(*spec_);
  for (std::uint64_t id = 0; id < rows.size(); ++id) {
    const ojson& row = rows[id];
    std::vector<std::string> keys;
    for (auto it = row.begin(); it != row.end(); ++it) keys.push_back(it.key());
    EXPECT_EQ(keys, columns);  // every column, in order
    EXPECT_EQ(row["point"].get<std::uint64_t>(), id);
    const SweepPoint p = sweep_point(*spec_, id);
    EXPECT_EQ(row["controller.alpha"], ojson(p.grid_values[0]));
    EXPECT_EQ(row["circuit.L"], ojson(p.grid_values[1]));
    EXPECT_EQ(row["sample"].get<std::uint64_t>(), p.sample);
    EXPECT_EQ(row["circuit.C"].get<double>(), p.mc_values[0]);
    EXPECT_EQ(row["circuit.Ro"].get<double>(), p.mc_values[1]);
    EXPECT_EQ(row["pass"].get<bool>(), row["status"] == "done");
    EXPECT_EQ(row["validated"].get<bool>(), false);
    const Config cfg = parse_config(point_config(*spec_, p));
    // κ = diag(λ L, -λ C) for the constant exo-model (DESIGN.md §5), from the point's own L, C.
    const double lambda = cfg.estimator.lambda_per_s;
    EXPECT_NEAR(row["kappa_1_1"].get<double>(), lambda * cfg.circuit.L_H, lambda * cfg.circuit.L_H * tol::kAlgebraRel);
    EXPECT_NEAR(row["kappa_2_2"].get<double>(), -lambda * row["circuit.C"].get<double>(),
                lambda * cfg.circuit.C_F * tol::kAlgebraRel);
    EXPECT_EQ(row["kappa_1_2"].get<double>(), 0.0);
    EXPECT_EQ(row["kappa_2_1"].get<double>(), 0.0);
    // ᾱ is below the single-vertex bound 1/(2 Ro C) (DESIGN.md §3).
    const double bound = 1.0 / (2.0 * row["circuit.Ro"].get<double>() * row["circuit.C"].get<double>());
    EXPECT_GT(row["alpha_max"].get<double>(), 0.0);
    EXPECT_LE(row["alpha_max"].get<double>(), bound * (1 + tol::kAlphaMaxRel));
    if (row["status"] == "done") {
      EXPECT_TRUE(row["feasible"].get<bool>());
      EXPECT_EQ(row["reason"], "");
      EXPECT_GT(row["min_eig_P"].get<double>(), 0.0);
      EXPECT_LT(row["max_eig_lmi"].get<double>(), 0.0);
      EXPECT_GE(row["alpha_max"].get<double>(), cfg.controller.alpha_per_s * (1 - tol::kAlphaMaxRel));
      EXPECT_GT(row["h_nominal"].get<double>(), 0.0);
    } else {
      EXPECT_FALSE(row["reason"].get<std::string>().empty());
    }
  }
  // The CSV holds the same cells: header = columns, one line per row, numbers as in the JSONL.
  std::istringstream csv(bt::slurp(*dir_ + "/results.csv"));
  std::string line;
  std::getline(csv, line);
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) header += (i ? "," : "") + columns[i];
  EXPECT_EQ(line, header);
  std::size_t n = 0;
  for (; std::getline(csv, line); ++n) {
    ASSERT_LT(n, rows.size());
    EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(n));
    const std::string alpha_max = rows[n]["alpha_max"].dump();
    EXPECT_NE(line.find("," + alpha_max + ","), std::string::npos) << line;
    EXPECT_EQ(json::parse(alpha_max).get<double>(), rows[n]["alpha_max"].get<double>());  // round trip
  }
  EXPECT_EQ(n, rows.size());
}

TEST_F(CiSweep, SummaryConsistentWithRows) {
  const std::vector<ojson> rows = rows_of(*dir_);
  const json summary = json::parse(bt::slurp(*dir_ + "/summary.json"));
  std::map<std::string, std::uint64_t> by_status;
  std::uint64_t pass = 0;
  double worst_alpha = INFINITY, worst_lmi = -INFINITY;
  std::uint64_t worst_alpha_point = 0;
  std::vector<std::uint64_t> failing;
  for (const ojson& r : rows) {
    ++by_status[r["status"].get<std::string>()];
    if (r["pass"].get<bool>()) ++pass;
    else failing.push_back(r["point"].get<std::uint64_t>());
    if (r["alpha_max"].is_number() && r["alpha_max"].get<double>() < worst_alpha) {
      worst_alpha = r["alpha_max"].get<double>();
      worst_alpha_point = r["point"].get<std::uint64_t>();
    }
    if (r["max_eig_lmi"].is_number()) worst_lmi = std::max(worst_lmi, r["max_eig_lmi"].get<double>());
  }
  EXPECT_EQ(summary["sweep"], "ci");
  EXPECT_EQ(summary["points"].get<std::uint64_t>(), rows.size());
  EXPECT_EQ(summary["sweep_points"].get<std::uint64_t>(), rows.size());
  EXPECT_FALSE(summary.contains("shard"));
  const json& c = summary["counts"];
  EXPECT_EQ(c["pass"].get<std::uint64_t>(), pass);
  EXPECT_EQ(c["fail"].get<std::uint64_t>(), rows.size() - pass);
  for (const char* s : {"invalid_config", "infeasible", "solver_failure", "design_refused", "validation_failed", "error"})
    EXPECT_EQ(c[s].get<std::uint64_t>(), by_status[s]) << s;
  EXPECT_EQ(outcome_->counts.passed, pass);
  EXPECT_EQ(outcome_->counts.points, rows.size());
  EXPECT_EQ(outcome_->all_done(), pass == rows.size());
  EXPECT_EQ(summary["worst"]["alpha_max"]["value"].get<double>(), worst_alpha);
  EXPECT_EQ(summary["worst"]["alpha_max"]["point"].get<std::uint64_t>(), worst_alpha_point);
  EXPECT_EQ(summary["worst"]["max_eig_lmi"]["value"].get<double>(), worst_lmi);
  EXPECT_EQ(summary["ranges"]["alpha_max"]["min"].get<double>(), worst_alpha);
  std::vector<std::uint64_t> listed;
  for (const json& f : summary["failing"]) {
    listed.push_back(f["point"].get<std::uint64_t>());
    EXPECT_EQ(f["reason"].get<std::string>(), rows[listed.back()]["reason"].get<std::string>());
    EXPECT_EQ(f["values"]["circuit.L"], json::parse(rows[listed.back()]["circuit.L"].dump()));
  }
  EXPECT_EQ(listed, failing);
}

TEST_F(CiSweep, JunitWellFormedAndCounted) {
  bool ok = false;
  const std::vector<XmlElement> xml = parse_xml(bt::slurp(*dir_ + "/junit.xml"), ok);
  ASSERT_TRUE(ok);
  const std::vector<ojson> rows = rows_of(*dir_);
  std::vector<const XmlElement*> cases, failures;
  for (const XmlElement& e : xml) {
    if (e.name == "testcase") cases.push_back(&e);
    if (e.name == "failure") failures.push_back(&e);
  }
  ASSERT_EQ(cases.size(), rows.size());
  std::uint64_t failed = 0;
  for (const ojson& r : rows) failed += !r["pass"].get<bool>();
  EXPECT_EQ(failures.size(), failed);
  ASSERT_GE(xml.size(), 2u);
  EXPECT_EQ(xml[0].name, "testsuites");
  EXPECT_EQ(xml[1].name, "testsuite");
  EXPECT_EQ(xml[1].attrs.at("tests"), std::to_string(rows.size()));
  EXPECT_EQ(xml[1].attrs.at("failures"), std::to_string(failed));
  for (std::size_t i = 0; i < rows.size(); ++i)
    EXPECT_EQ(cases[i]->attrs.at("name").rfind("point " + std::to_string(i) + ": controller.alpha=", 0), 0u);
}

TEST_F(CiSweep, ThreadCountDoesNotChangeBytes) {
  for (unsigned threads : {2u, 4u}) {
    const std::string dir = bt::scratch("sweep_ci_j" + std::to_string(threads));
    const SweepOutcome o = run(*spec_, dir, threads);
    EXPECT_EQ(o.counts.passed, outcome_->counts.passed);
    expect_same_bytes(*dir_, dir);
  }
}

TEST_F(CiSweep, ShardsMergeIntoSingleRunBytes) {
  std::vector<std::string> dirs;
  for (unsigned k = 1; k <= 3; ++k) {
    dirs.push_back(bt::scratch("sweep_ci_shard" + std::to_string(k)));
    const SweepOutcome o = run(*spec_, dirs.back(), 2, k, 3);
    const std::vector<ojson> rows = rows_of(dirs.back());
    EXPECT_EQ(o.counts.points, rows.size());
    EXPECT_EQ(rows.size(), 4u);  // 12 points, p % 3 == k - 1
    for (std::size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i]["point"].get<std::uint64_t>(), 3 * i + k - 1);
    const json summary = json::parse(bt::slurp(dirs.back() + "/summary.json"));
    EXPECT_EQ(summary["shard"], json({{"index", k}, {"count", 3}}));
    EXPECT_TRUE(fs::exists(dirs.back() + "/shard.json"));
  }
  const std::string merged = bt::scratch("sweep_ci_merged");
  const SweepOutcome m = merge_shards({dirs[2], dirs[0], dirs[1]}, merged);  // any order
  EXPECT_EQ(m.counts.points, 12u);
  EXPECT_EQ(m.counts.passed, outcome_->counts.passed);
  expect_same_bytes(*dir_, merged);
  EXPECT_FALSE(fs::exists(merged + "/shard.json"));

  auto merge_error = [&](const std::vector<std::string>& in) {
    try {
      merge_shards(in, bt::scratch("sweep_ci_merge_bad"));
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(merge_error({dirs[0], dirs[1]}).find("shard 3/3 is missing"), std::string::npos);
  EXPECT_NE(merge_error({dirs[0], dirs[1], dirs[1]}).find("are both shard 2/3"), std::string::npos);
  EXPECT_NE(merge_error({dirs[0], *dir_}).find("is not a shard output directory"), std::string::npos);
  EXPECT_NE(merge_error({}).find("no shard directories"), std::string::npos);
  // A shard of another sweep (2 shards of a 1-point sweep) does not mix in.
  const std::string other = bt::scratch("sweep_other_shard");
  ojson doc = ojson::parse(R"({"name": "other"})");
  doc["base"] = ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
  run(parse_sweep(doc, "", "<test>", "other"), other, 1, 2, 3);
  EXPECT_NE(merge_error({dirs[0], other, dirs[2]}).find("is from another sweep"), std::string::npos);
  // Same name, points and columns but another seed: the fingerprint tells them apart.
  SweepSpec reseeded = *spec_;
  reseeded.monte_carlo.seed += 1;
  EXPECT_NE(sweep_fingerprint(reseeded), sweep_fingerprint(*spec_));
  EXPECT_EQ(sweep_fingerprint(load_sweep(ci_sweep())), sweep_fingerprint(*spec_));
  const std::string reseeded_dir = bt::scratch("sweep_ci_reseeded");
  run(reseeded, reseeded_dir, 2, 2, 3);
  EXPECT_NE(merge_error({dirs[0], reseeded_dir, dirs[2]}).find("is from another sweep"), std::string::npos);
  // A truncated shard is caught.
  const std::string cut = bt::scratch("sweep_ci_cut");
  for (const auto& e : fs::directory_iterator(dirs[1])) fs::copy(e.path(), cut + "/" + e.path().filename().string());
  std::string jsonl = bt::slurp(cut + "/results.jsonl");
  jsonl.resize(jsonl.rfind('\n', jsonl.size() - 2) + 1);
  std::ofstream(cut + "/results.jsonl", std::ios::binary) << jsonl;
  EXPECT_NE(merge_error({dirs[0], cut, dirs[2]}).find("ends before point 10"), std::string::npos);
  // An unsharded run into a former shard directory drops the stale shard marker.
  run(*spec_, dirs[0], 2);
  EXPECT_FALSE(fs::exists(dirs[0] + "/shard.json"));
  expect_same_bytes(*dir_, dirs[0]);
}

TEST_F(CiSweep, EmptyShardAndProgress) {
  const std::string dir = bt::scratch("sweep_ci_empty_shard");
  const SweepOutcome o = run(*spec_, dir, 2, 30, 40);  // 12 points: shard 30 of 40 has none
  EXPECT_EQ(o.counts.points, 0u);
  EXPECT_TRUE(o.all_done());
  EXPECT_EQ(bt::slurp(dir + "/results.jsonl"), "");
  EXPECT_EQ(json::parse(bt::slurp(dir + "/summary.json"))["points"], 0);

  std::vector<SweepProgress> calls;
  const std::string pdir = bt::scratch("sweep_ci_progress");
  run(*spec_, pdir, 2, 2, 3, [&](const SweepProgress& p) { calls.push_back(p); });
  ASSERT_GE(calls.size(), 2u);
  EXPECT_EQ(calls.front().done, 0u);
  EXPECT_EQ(calls.back().done, 4u);
  EXPECT_EQ(calls.back().eta_s, 0.0);
  EXPECT_GT(calls.back().rate_per_s, 0.0);
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_EQ(calls[i].total, 4u);
    if (i > 0) {
      EXPECT_GE(calls[i].done, calls[i - 1].done);
    }
  }
}

// The pids of this thread's child processes (Linux /proc), i.e. the sweep's workers while a
// progress sink runs.
std::vector<pid_t> child_pids() {
  std::ifstream in("/proc/thread-self/children");
  std::vector<pid_t> pids;
  for (pid_t pid; in >> pid;) pids.push_back(pid);
  return pids;
}

// -j 1 runs in this process; -j N forks N workers (not threads: the MUMPS lock), and a worker
// that dies is an error naming it, with no output left behind.
TEST_F(CiSweep, WorkersAreProcessesAndADeadWorkerFailsTheRun) {
  BOOSTDESIGN_REQUIRE(bt::Prerequisite::ProcFs);
  std::vector<std::size_t> children;
  auto count_children = [&](const SweepProgress& p) {
    if (p.done == 0) children.push_back(child_pids().size());
  };
  run(*spec_, bt::scratch("sweep_ci_j1_children"), 1, 1, 1, count_children);
  run(*spec_, bt::scratch("sweep_ci_j3_children"), 3, 1, 1, count_children);
  EXPECT_EQ(children, (std::vector<std::size_t>{0, 3}));

  // Validated points take ~0.1 s each, so the worker killed at the start has not finished.
  const std::string dir = bt::scratch("sweep_ci_dead_worker");
  std::vector<pid_t> killed;
  auto kill_first = [&](const SweepProgress& p) {
    if (p.done != 0 || !killed.empty()) return;
    const std::vector<pid_t> pids = child_pids();
    ASSERT_EQ(pids.size(), 2u);
    killed.push_back(pids.front());
    ASSERT_EQ(::kill(pids.front(), SIGKILL), 0);
  };
  try {
    run(*spec_, dir, 2, 1, 1, kill_first, true);
    ADD_FAILURE() << "a killed worker must fail the run";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    ASSERT_EQ(killed.size(), 1u);
    EXPECT_NE(what.find("sweep worker"), std::string::npos) << what;
    EXPECT_NE(what.find("(pid " + std::to_string(killed[0]) + ")"), std::string::npos) << what;
    EXPECT_NE(what.find("killed by signal " + std::to_string(SIGKILL)), std::string::npos) << what;
  }
  EXPECT_EQ(file_names(dir), std::vector<std::string>{});
  EXPECT_EQ(child_pids(), std::vector<pid_t>{});  // every worker reaped
}

TEST_F(CiSweep, ValidatedPointsCarryTheirFigures) {
  const std::string dir = bt::scratch("sweep_ci_validated");
  const SweepOutcome o = run(*spec_, dir, 2, 1, 6, {}, true);  // points 0 and 6
  const std::vector<ojson> rows = rows_of(dir), reference = rows_of(*dir_);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(json::parse(bt::slurp(dir + "/summary.json"))["validated"], true);
  EXPECT_EQ(o.counts.passed + o.counts.validation_failed, 2u);
  for (const ojson& row : rows) {
    const std::uint64_t id = row["point"].get<std::uint64_t>();
    SCOPED_TRACE(id);
    // The design columns do not depend on validation.
    for (const char* c : {"alpha_max", "min_eig_P", "max_eig_lmi", "h_nominal", "kappa_1_1", "kappa_2_2"})
      EXPECT_EQ(row[c].get<double>(), reference[id][c].get<double>()) << c;
    ASSERT_TRUE(row["validated"].get<bool>());
    // The figures against a direct validation of the same design, aggregated here.
    const DesignResult d = synthesize(parse_config(point_config(*spec_, sweep_point(*spec_, id))));
    const ValidationResult v = validate_design(d.design);
    std::uint64_t failed = 0;
    double ratio = 0, vo = 0, fs = 0;
    for (const ValidationCheck& c : v.checks) {
      failed += !c.pass;
      if (c.quantity != "status" && c.limit > 0) ratio = std::max(ratio, std::fabs(c.value) / c.limit);
      if (c.quantity == "vo_error") vo = std::max(vo, std::fabs(c.value));
      if (c.quantity == "fs_error") fs = std::max(fs, std::fabs(c.value));
    }
    EXPECT_EQ(row["val_checks"].get<std::uint64_t>(), v.checks.size());
    EXPECT_EQ(row["val_failed_checks"].get<std::uint64_t>(), failed);
    EXPECT_EQ(row["val_worst_ratio"].get<double>(), ratio);
    EXPECT_EQ(row["val_vo_error"].get<double>(), vo);
    EXPECT_EQ(row["val_fs_error"].get<double>(), fs);
    EXPECT_EQ(row["val_simulated_s"].get<double>(), v.simulated_s);
    EXPECT_EQ(row["pass"].get<bool>(), v.pass);
    if (v.pass) {
      EXPECT_EQ(row["status"], "done");
      EXPECT_LE(ratio, 1.0);
    } else {
      EXPECT_EQ(row["status"], "validation_failed");
      EXPECT_EQ(row["reason"].get<std::string>(), "validation failed: " + v.reason);
    }
  }
}

TEST_F(CiSweep, PlotScriptWritesPng) {
  BOOSTDESIGN_REQUIRE(bt::Prerequisite::Matplotlib);
  const std::string out = bt::scratch("sweep_plot") + "/ci.png";
  const std::string cmd = "/usr/bin/python3 '" + bt::source_dir() + "/scripts/plot_sweep.py' '" + *dir_ +
                          "' -o '" + out + "' --metric max_eig_lmi >/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string png = bt::slurp(out);
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // A column that is not swept is refused.
  const std::string bad = "/usr/bin/python3 '" + bt::source_dir() + "/scripts/plot_sweep.py' '" + *dir_ +
                          "' -o '" + out + "' --x alpha_max 2>/dev/null";
  EXPECT_NE(std::system(bad.c_str()), 0);
}

TEST(SweepRun, FailingPointsAreRecordedNotFatal) {
  ojson doc = ojson::parse(R"({"name": "failing",
    "grid": {"circuit.vin.max": [400, 460], "controller.alpha": [40, 5000]}})");
  doc["base"] = ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
  const SweepSpec spec = parse_sweep(doc, "", "<test>", "failing");
  const std::string dir = bt::scratch("sweep_failing");
  const SweepOutcome o = run(spec, dir, 2);
  const std::vector<ojson> rows = rows_of(dir);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0]["status"], "done");
  EXPECT_EQ(rows[1]["status"], "infeasible");  // α = 5000 1/s > 1/(2 Ro C) = 1000 1/s ≥ ᾱ
  EXPECT_LT(rows[1]["alpha_max"].get<double>(), 1000.0 * (1 + tol::kAlphaMaxRel));
  EXPECT_NE(rows[1]["reason"].get<std::string>().find("alpha_max"), std::string::npos);
  EXPECT_FALSE(rows[1]["feasible"].get<bool>());
  for (int i : {2, 3}) {
    EXPECT_EQ(rows[i]["status"], "invalid_config");
    EXPECT_EQ(rows[i]["alpha_max"], nullptr);
    EXPECT_NE(rows[i]["reason"].get<std::string>().find("circuit.vin.max = 460"), std::string::npos);
    EXPECT_NE(rows[i]["reason"].get<std::string>().find("must be below circuit.vo_ref"), std::string::npos);
  }
  EXPECT_EQ(o.counts.passed, 1u);
  EXPECT_EQ(o.counts.infeasible, 1u);
  EXPECT_EQ(o.counts.invalid_config, 2u);
  EXPECT_EQ(o.counts.failed, 3u);
  EXPECT_FALSE(o.all_done());
}

TEST(SweepRun, JunitEscapesReasons) {
  ojson doc = ojson::parse(R"({"name": "esc<&\"'>", "grid": {"name": ["ok", "x<&\"'>y"]}})");
  doc["base"] = ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
  const SweepSpec spec = parse_sweep(doc, "", "<test>", "esc");
  const std::string dir = bt::scratch("sweep_escape");
  run(spec, dir, 1);
  const std::vector<ojson> rows = rows_of(dir);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1]["status"], "invalid_config");
  bool ok = false;
  const std::vector<XmlElement> xml = parse_xml(bt::slurp(dir + "/junit.xml"), ok);
  ASSERT_TRUE(ok);
  std::vector<const XmlElement*> failures;
  for (const XmlElement& e : xml)
    if (e.name == "failure") failures.push_back(&e);
  ASSERT_EQ(failures.size(), 1u);
  const std::string reason = rows[1]["reason"].get<std::string>();
  EXPECT_NE(reason.find("x<&\\\"'>y"), std::string::npos) << reason;
  EXPECT_EQ(failures[0]->attrs.at("message"), reason);  // decoded attribute = the reason exactly
  EXPECT_EQ(failures[0]->text, reason);
  EXPECT_EQ(xml[0].attrs.at("name"), "esc<&\"'>");
}

namespace {

// RFC 4180 reader for one line (no embedded line breaks in our cells).
std::vector<std::string> csv_cells(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
      cells.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

}  // namespace

TEST(SweepRun, CsvQuotesStructuredValues) {
  ojson doc = ojson::parse(R"({"grid": {"name": ["x,\"y"], "circuit.Ro": [{"nominal": 10, "min": 8, "max": 12}]}})");
  doc["base"] = ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
  const SweepSpec spec = parse_sweep(doc, "", "<test>", "csv");
  const std::string dir = bt::scratch("sweep_csv");
  run(spec, dir, 1);
  const ojson row = rows_of(dir).at(0);
  EXPECT_EQ(row["status"], "invalid_config");  // the name is not a C identifier
  std::istringstream csv(bt::slurp(dir + "/results.csv"));
  std::string header, line;
  std::getline(csv, header);
  std::getline(csv, line);
  const std::vector<std::string> names = csv_cells(header), cells = csv_cells(line);
  ASSERT_EQ(cells.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    const ojson& v = row[names[i]];
    const std::string expected = v.is_null() ? "" : v.is_string() ? v.get<std::string>() : v.dump();
    EXPECT_EQ(cells[i], expected) << names[i];
  }
  EXPECT_EQ(cells[1], "x,\"y");
  EXPECT_EQ(json::parse(cells[2]), json({{"nominal", 10}, {"min", 8}, {"max", 12}}));
}

TEST(SweepRun, OutputErrorThrowsAndWritesNothing) {
  const std::string dir = bt::scratch("sweep_io_error");
  std::ofstream(dir + "/file") << "x";
  ojson doc = ojson::parse(R"({"name": "io"})");
  doc["base"] = ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
  EXPECT_THROW(run(parse_sweep(doc, "", "<test>", "io"), dir + "/file/out", 1), std::runtime_error);
  EXPECT_EQ(file_names(dir), std::vector<std::string>{"file"});
}
