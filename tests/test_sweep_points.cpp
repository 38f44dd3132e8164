// Sweep files and point generation (issue 5): grid product, linspace/logspace, Monte Carlo
// sampling statistics and determinism, dotted keys, and one test per sweep-file rule.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "boostdesign/sweep.hpp"
#include "cli_runner.hpp"
#include "test_sweep_scratch.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using ojson = nlohmann::ordered_json;
using json = nlohmann::json;
namespace bt = boostdesign::testing;

namespace {

ojson paper_base() {
  return ojson::parse(bt::slurp(bt::source_dir() + "/configs/paper.json"));
}

SweepSpec parse(const ojson& doc) { return parse_sweep(doc, "", "<test>", "test"); }

ojson with_base(ojson doc) {
  doc["base"] = paper_base();
  return doc;
}

// 1-based index arithmetic of the documented point order: last grid axis fastest, samples
// innermost. Computed here independently of sweep_point.
struct Index3 {
  std::size_t a, b, c;
  std::uint64_t sample;
};
Index3 decompose(std::uint64_t id, std::size_t nb, std::size_t nc, std::uint64_t samples) {
  const std::uint64_t g = id / samples;
  return {static_cast<std::size_t>(g / (nb * nc)), static_cast<std::size_t>((g / nc) % nb),
          static_cast<std::size_t>(g % nc), id % samples};
}

}  // namespace

TEST(SweepPoints, GridProductOrderAndValues) {
  const SweepSpec spec = parse(with_base(ojson::parse(R"({
    "grid": {
      "controller.alpha": [20, 40, 80],
      "circuit.L": {"linspace": [0.5e-3, 1.5e-3, 5]},
      "controller.fs": {"logspace": [1e5, 4e5, 3]}
    }})")));
  ASSERT_EQ(spec.grid.size(), 3u);
  EXPECT_EQ(spec.grid[0].key, "controller.alpha");  // file order, not sorted
  EXPECT_EQ(spec.grid[1].key, "circuit.L");
  EXPECT_EQ(point_count(spec), 3u * 5u * 3u);

  // linspace: ends exact, interior a + (b - a) i / (n - 1), uniform steps.
  const auto& L = spec.grid[1].values;
  ASSERT_EQ(L.size(), 5u);
  EXPECT_EQ(L.front().get<double>(), 0.5e-3);
  EXPECT_EQ(L.back().get<double>(), 1.5e-3);
  for (std::size_t i = 1; i < 5; ++i)
    EXPECT_NEAR(L[i].get<double>() - L[i - 1].get<double>(), 0.25e-3, 1e-3 * tol::kAlgebraRel);
  // logspace: geometric, ends exact, middle = geometric mean.
  const auto& fs = spec.grid[2].values;
  ASSERT_EQ(fs.size(), 3u);
  EXPECT_EQ(fs.front().get<double>(), 1e5);
  EXPECT_EQ(fs.back().get<double>(), 4e5);
  EXPECT_NEAR(fs[1].get<double>(), 2e5, 2e5 * tol::kAlgebraRel);

  std::set<std::string> seen;
  for (std::uint64_t id = 0; id < point_count(spec); ++id) {
    const SweepPoint p = sweep_point(spec, id);
    const Index3 ix = decompose(id, 5, 3, 1);
    EXPECT_EQ(p.id, id);
    EXPECT_EQ(p.grid_index, (std::vector<std::size_t>{ix.a, ix.b, ix.c}));
    EXPECT_EQ(p.sample, 0u);
    const json cfg = point_config(spec, p);
    EXPECT_EQ(cfg["controller"]["alpha"], json({20, 40, 80})[ix.a]);
    EXPECT_EQ(cfg["circuit"]["L"].get<double>(), L[ix.b].get<double>());
    EXPECT_EQ(cfg["controller"]["fs"].get<double>(), fs[ix.c].get<double>());
    EXPECT_EQ(cfg["circuit"]["C"], 50e-6);  // untouched base keys stay
    seen.insert(cfg.dump());
  }
  EXPECT_EQ(seen.size(), point_count(spec));  // every point distinct
}

TEST(SweepPoints, IntegerLinspaceStaysInteger) {
  const SweepSpec spec =
      parse(with_base(ojson::parse(R"({"grid": {"hysteresis.grid.vin": {"linspace": [3, 9, 4]}}})")));
  ASSERT_EQ(spec.grid[0].values.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_TRUE(spec.grid[0].values[i].is_number_integer());
    EXPECT_EQ(spec.grid[0].values[i].get<int>(), 3 + 2 * static_cast<int>(i));
  }
  // Each such point is a valid config (integer key accepted by the validator).
  EXPECT_NO_THROW(parse_config(point_config(spec, sweep_point(spec, 2))));
}

TEST(SweepPoints, GridTimesSamplesOrder) {
  const SweepSpec spec = parse(with_base(ojson::parse(R"({
    "grid": {"controller.alpha": [20, 40], "circuit.L": [1e-3, 2e-3, 3e-3]},
    "monte_carlo": {"samples": 4, "seed": 9, "params": {"circuit.C": {"dist": "uniform", "rel": 0.1}}}
  })")));
  EXPECT_EQ(point_count(spec), 2u * 3u * 4u);
  for (std::uint64_t id = 0; id < point_count(spec); ++id) {
    const SweepPoint p = sweep_point(spec, id);
    const Index3 ix = decompose(id, 2, 3, 4);  // (unused axis a = 0) alpha, L, sample
    EXPECT_EQ(p.grid_index[0], ix.b);
    EXPECT_EQ(p.grid_index[1], ix.c);
    EXPECT_EQ(p.sample, ix.sample);
    // Common random numbers: a sample's draw is the same at every grid point.
    EXPECT_EQ(p.mc_values[0], sweep_point(spec, ix.sample).mc_values[0]);
  }
}

TEST(SweepPoints, RangeExpansionAndUnitStrings) {
  // Sweeping circuit.Ro.max when the base has "Ro": 10 turns Ro into a range first.
  json cfg = paper_base();
  set_dotted_key(cfg, "circuit.Ro.max", 12);
  EXPECT_EQ(cfg["circuit"]["Ro"], json({{"nominal", 10}, {"min", 10}, {"max", 12}}));
  const Config parsed = parse_config(cfg);
  EXPECT_EQ(parsed.circuit.Ro_ohm.max, 12.0);
  EXPECT_EQ(parsed.circuit.Ro_ohm.nominal, 10.0);
  // A range object as a grid value where the base has a plain number.
  const SweepSpec spec = parse(with_base(ojson::parse(
      R"({"grid": {"circuit.Ro": [10, {"nominal": 10, "min": 8, "max": 12}], "circuit.L": ["1 mH", "2mH"]}})")));
  const Config p3 = parse_config(point_config(spec, sweep_point(spec, 3)));
  EXPECT_EQ(p3.circuit.Ro_ohm.min, 8.0);
  EXPECT_EQ(p3.circuit.L_H, 2e-3);
  // Missing intermediate objects are created (lmi is absent from paper.json).
  set_dotted_key(cfg, "lmi.objective", "fast-sliding");
  EXPECT_EQ(parse_config(cfg).lmi.objective, LmiObjective::FastSliding);
  // A plain value on the way to a non-range key cannot be set.
  EXPECT_THROW(set_dotted_key(cfg, "circuit.L.x", 1), ConfigError);
}

TEST(SweepPoints, MonteCarloStatistics) {
  constexpr std::uint64_t N = 20000;
  const SweepSpec spec = parse(with_base(ojson::parse(R"({
    "monte_carlo": {"samples": 20000, "seed": 12345, "params": {
      "circuit.L": {"dist": "uniform", "rel": 0.2},
      "circuit.C": {"dist": "normal", "rel_3sigma": 0.1},
      "circuit.Ro": {"dist": "uniform", "min": 8, "max": 12}
    }}})")));
  ASSERT_EQ(point_count(spec), N);
  std::vector<double> L, C, Ro;
  for (std::uint64_t id = 0; id < N; ++id) {
    const SweepPoint p = sweep_point(spec, id);
    L.push_back(p.mc_values[0]);
    C.push_back(p.mc_values[1]);
    Ro.push_back(p.mc_values[2]);
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return s / static_cast<double>(v.size());
  };
  auto central = [&](const std::vector<double>& v, int k) {
    const double m = mean(v);
    double s = 0;
    for (double x : v) s += std::pow(x - m, k);
    return s / static_cast<double>(v.size());
  };
  const double n = static_cast<double>(N), k = tol::kStatisticalSigmas;

  // Uniform L on [0.8, 1.2] mH: σ² = w²/12, var(s²) = σ⁴ (9/5 - 1) / N.
  const double Lmin = 0.8e-3, Lmax = 1.2e-3, Lsig = (Lmax - Lmin) / std::sqrt(12.0);
  for (double x : L) {
    EXPECT_GE(x, Lmin * (1 - tol::kAlgebraRel));
    EXPECT_LE(x, Lmax * (1 + tol::kAlgebraRel));
  }
  EXPECT_NEAR(mean(L), 1e-3, k * Lsig / std::sqrt(n));
  EXPECT_NEAR(central(L, 2), Lsig * Lsig, k * Lsig * Lsig * std::sqrt(0.8 / n));
  // χ² uniformity over 20 bins against the Wilson–Hilferty quantile at z = 4.75 (p ≈ 1e-6).
  std::vector<double> bins(20, 0.0);
  for (double x : L) bins[std::min<std::size_t>(19, static_cast<std::size_t>((x - Lmin) / (Lmax - Lmin) * 20))] += 1;
  double chi2 = 0;
  for (double b : bins) chi2 += (b - n / 20) * (b - n / 20) / (n / 20);
  const double dof = 19, z = 4.75;
  const double chi2_crit = dof * std::pow(1 - 2 / (9 * dof) + z * std::sqrt(2 / (9 * dof)), 3);
  EXPECT_LT(chi2, chi2_crit);

  // Normal C: mean 50 µF, σ = 50 µF · 0.1 / 3; var(s²) = 2σ⁴/N; skewness 0 (sd √(6/N)),
  // kurtosis 3 (sd √(24/N)); P(|z| < 1) = erf(1/√2).
  const double Cmu = 50e-6, Csig = 50e-6 * 0.1 / 3;
  EXPECT_NEAR(mean(C), Cmu, k * Csig / std::sqrt(n));
  EXPECT_NEAR(central(C, 2), Csig * Csig, k * Csig * Csig * std::sqrt(2 / n));
  EXPECT_NEAR(central(C, 3) / std::pow(central(C, 2), 1.5), 0.0, k * std::sqrt(6 / n));
  EXPECT_NEAR(central(C, 4) / std::pow(central(C, 2), 2), 3.0, k * std::sqrt(24 / n));
  double within = 0;
  for (double x : C) within += std::fabs(x - Cmu) < Csig ? 1 : 0;
  const double p1 = std::erf(1 / std::sqrt(2.0));
  EXPECT_NEAR(within / n, p1, k * std::sqrt(p1 * (1 - p1) / n));

  // Uniform Ro on [8, 12] Ω (absolute bounds).
  const double Rsig = 4 / std::sqrt(12.0);
  for (double x : Ro) {
    EXPECT_GE(x, 8.0);
    EXPECT_LT(x, 12.0);
  }
  EXPECT_NEAR(mean(Ro), 10.0, k * Rsig / std::sqrt(n));
  EXPECT_NEAR(central(Ro, 2), Rsig * Rsig, k * Rsig * Rsig * std::sqrt(0.8 / n));
  // Parameters are independent streams: sample correlation ~ N(0, 1/N).
  const double LR = [&] {
    const double mL = mean(L), mR = mean(Ro);
    double s = 0;
    for (std::uint64_t i = 0; i < N; ++i) s += (L[i] - mL) * (Ro[i] - mR);
    return s / n / std::sqrt(central(L, 2) * central(Ro, 2));
  }();
  EXPECT_NEAR(LR, 0.0, k / std::sqrt(n));
}

TEST(SweepPoints, MonteCarloDeterminism) {
  const ojson doc = with_base(ojson::parse(R"({
    "monte_carlo": {"samples": 50, "seed": 7, "params": {"circuit.L": {"dist": "uniform", "rel": 0.2}}}})"));
  const SweepSpec a = parse(doc);
  ojson more = doc;
  more["monte_carlo"]["params"]["circuit.C"] = {{"dist", "normal"}, {"rel_3sigma", 0.1}};
  more["grid"] = {{"controller.alpha", {20, 40}}};
  const SweepSpec b = parse(more);
  ojson reseeded = doc;
  reseeded["monte_carlo"]["seed"] = 8;
  const SweepSpec c = parse(reseeded);
  std::set<double> values;
  int differs = 0;
  for (std::uint64_t s = 0; s < 50; ++s) {
    const double x = sweep_point(a, s).mc_values[0];
    // Same (seed, sample, key) → same value, whatever else the sweep holds or the call order.
    EXPECT_EQ(x, monte_carlo_value(a.monte_carlo.params[0], 7, s));
    EXPECT_EQ(x, sweep_point(b, 50 + s).mc_values[0]);  // grid point 1, same sample
    differs += x != sweep_point(c, s).mc_values[0];
    values.insert(x);
  }
  EXPECT_EQ(values.size(), 50u);  // no repeated draws
  EXPECT_EQ(differs, 50);         // another seed gives another stream
}

TEST(SweepPoints, RelativeToleranceOfUnitString) {
  ojson doc = with_base(ojson::parse(R"({"monte_carlo": {"samples": 3, "seed": 1, "params": {
      "circuit.L": {"dist": "uniform", "rel": 0.2}}}})"));
  doc["base"]["circuit"]["L"] = "2 mH";
  const SweepSpec spec = parse(doc);
  EXPECT_EQ(spec.monte_carlo.params[0].base_value, 2e-3);
  for (std::uint64_t s = 0; s < 3; ++s) {
    const double x = sweep_point(spec, s).mc_values[0];
    EXPECT_GE(x, 1.6e-3);
    EXPECT_LE(x, 2.4e-3);
  }
}

TEST(SweepPoints, ColumnsAreStable) {
  const SweepSpec spec = parse(with_base(ojson::parse(R"({
    "grid": {"controller.alpha": [20, 40]},
    "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.Ro": {"dist": "uniform", "min": 8, "max": 12}}}})")));
  EXPECT_EQ(result_columns(spec),
            (std::vector<std::string>{"point", "controller.alpha", "sample", "circuit.Ro", "status",
                                      "feasible", "alpha_max", "min_eig_P", "max_eig_lmi", "h_nominal",
                                      "kappa_1_1", "kappa_1_2", "kappa_2_1", "kappa_2_2", "val_checks",
                                      "val_failed_checks", "val_worst_ratio", "val_vo_error", "val_fs_error",
                                      "val_p1_hat_error", "val_p2_hat_error", "val_settling_time",
                                      "val_simulated_s", "validated", "pass", "reason"}));
  // A polynomial estimator of order 1 has m = 4 exo-states: κ is 4×2.
  const SweepSpec poly = parse(with_base(ojson::parse(
      R"({"grid": {"estimator.model": ["constant", "polynomial"]}})")));
  EXPECT_EQ(poly.kappa_rows, 4);
}

TEST(SweepPoints, ShardParsing) {
  unsigned k = 0, n = 0;
  parse_shard("2/5", k, n);
  EXPECT_EQ(k, 2u);
  EXPECT_EQ(n, 5u);
  for (const char* bad : {"0/2", "3/2", "1", "a/b", "1/0", "-1/2", "1/2/3", ""})
    EXPECT_THROW(parse_shard(bad, k, n), ConfigError) << bad;
}

// ---- sweep-file rules: each rule fires with its path and message ------------------------

namespace {

struct RuleCase {
  const char* doc;   // sweep document; "BASE" in it stands for the paper config object
  const char* path;  // expected ConfigError::path()
  const char* rule;  // a fragment of ConfigError::rule()
};

ojson expand(const char* doc) {
  std::string s = doc;
  const std::size_t at = s.find("BASE");
  if (at != std::string::npos) s.replace(at, 4, paper_base().dump());
  return ojson::parse(s);
}

}  // namespace

TEST(SweepFileRules, EachRuleNamesPathAndRule) {
  const RuleCase cases[] = {
      {R"([1, 2])", "", "must be a JSON object"},
      {R"({"base": BASE, "grd": {}})", "grd", "unknown key"},
      {R"({"grid": {}})", "base", "required field is missing"},
      {R"({"base": 5})", "base", "config file path"},
      {R"({"base": "no_such_file.json"})", "base", "cannot read the base config"},
      {R"({"base": {"name": "x"}})", "base.circuit", "required section is missing"},
      {R"({"base": BASE, "name": 3})", "name", "non-empty string"},
      {R"({"base": BASE, "grid": [1]})", "grid", "must be an object"},
      {R"({"base": BASE, "grid": {"controller..alpha": [1]}})", "grid.controller..alpha", "dotted config key"},
      {R"({"base": BASE, "grid": {"controller.alpha": []}})", "grid.controller.alpha", "at least one value"},
      {R"({"base": BASE, "grid": {"controller.alpha": [20, null]}})", "grid.controller.alpha[1]", "not null"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"range": [1, 2]}}})", "grid.controller.alpha", "linspace"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"linspace": [1, 2]}}})", "grid.controller.alpha.linspace", "[first, last, count]"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"linspace": [1, 2, 1]}}})", "grid.controller.alpha.linspace[2]", "integer \u2265 2"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"linspace": [1, 2, 2.5]}}})", "grid.controller.alpha.linspace[2]", "integer"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"linspace": ["a", 2, 3]}}})", "grid.controller.alpha.linspace[0]", "must be a number"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"logspace": [0, 2, 3]}}})", "grid.controller.alpha.logspace[0]", "> 0"},
      {R"({"base": BASE, "grid": {"controller.alpha": {"logspace": [1, -2, 3]}}})", "grid.controller.alpha.logspace[1]", "> 0"},
      {R"({"base": BASE, "grid": {"controller.alpah": [20]}})", "grid.controller.alpah", "did you mean controller.alpha"},
      {R"({"base": BASE, "grid": {"sweeper.alpha": [20]}})", "grid.sweeper.alpha", "not a config key"},
      {R"({"base": BASE, "grid": {"circuit.L.x": [1]}})", "grid.circuit.L.x", "circuit.L is not an object"},
      {R"({"base": BASE, "grid": {"circuit.Ro": [10]}, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.Ro.max": {"dist": "uniform", "min": 11, "max": 12}}}})",
       "monte_carlo.params.circuit.Ro.max", "overlaps grid.circuit.Ro"},
      {R"({"base": BASE, "monte_carlo": 3})", "monte_carlo", "must be an object"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {}, "n": 1}})", "monte_carlo.n", "unknown key"},
      {R"({"base": BASE, "monte_carlo": {"seed": 1, "params": {}}})", "monte_carlo.samples", "required field is missing"},
      {R"({"base": BASE, "monte_carlo": {"samples": 0, "seed": 1, "params": {}}})", "monte_carlo.samples", "integer \u2265 1"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2.5, "seed": 1, "params": {}}})", "monte_carlo.samples", "integer \u2265 1"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "params": {}}})", "monte_carlo.seed", "required field is missing"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": -1, "params": {}}})", "monte_carlo.seed", "integer \u2265 0"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {}}})", "monte_carlo.params", "non-empty object"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": 0.2}}})", "monte_carlo.params.circuit.L", "must be an object"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"rel": 0.2}}}})", "monte_carlo.params.circuit.L.dist", "required field is missing"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "gauss", "rel": 0.2}}}})", "monte_carlo.params.circuit.L.dist", "\"uniform\" or \"normal\""},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "uniform", "rel": 1.5}}}})", "monte_carlo.params.circuit.L.rel", "> 0 and < 1"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "uniform", "rel": 0.1, "min": 1}}}})", "monte_carlo.params.circuit.L", "not both"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "uniform", "min": 2e-3, "max": 1e-3}}}})", "monte_carlo.params.circuit.L.min", "must be <"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "uniform"}}}})", "monte_carlo.params.circuit.L.min", "required field is missing"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.L": {"dist": "uniform", "sigma": 1}}}})", "monte_carlo.params.circuit.L.sigma", "unknown key"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.C": {"dist": "normal", "rel_3sigma": 0}}}})", "monte_carlo.params.circuit.C.rel_3sigma", "> 0 and < 1"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.C": {"dist": "normal", "mean": 5e-5, "sigma": 0}}}})", "monte_carlo.params.circuit.C.sigma", "must be > 0"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.vin": {"dist": "uniform", "rel": 0.1}}}})", "monte_carlo.params.circuit.vin", "plain number"},
      {R"({"base": BASE, "monte_carlo": {"samples": 2, "seed": 1, "params": {"circuit.Lx": {"dist": "uniform", "min": 1, "max": 2}}}})", "monte_carlo.params.circuit.Lx", "did you mean circuit.L"},
      {R"({"base": BASE, "validation": []})", "validation", "must be an object"},
      {R"({"base": BASE, "validation": {"horizon": 1}})", "validation.horizon", "unknown key"},
      {R"({"base": BASE, "validation": {"time_scale": 0}})", "validation.time_scale", "> 0 and \u2264 1"},
      {R"({"base": BASE, "validation": {"time_scale": 1.5}})", "validation.time_scale", "> 0 and \u2264 1"},
      {R"({"base": BASE, "validation": {"noise": "yes"}})", "validation.noise", "true or false"},
      {R"({"base": BASE, "grid": {"controller.alpha": [1, 2]}, "monte_carlo": {"samples": 1099511627776, "seed": 1, "params": {"circuit.L": {"dist": "uniform", "rel": 0.1}}}})", "grid", "more than 2^40 points"},
  };
  for (const RuleCase& c : cases) {
    SCOPED_TRACE(c.doc);
    try {
      parse(expand(c.doc));
      ADD_FAILURE() << "no error";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.path(), c.path);
      EXPECT_NE(e.rule().find(c.rule), std::string::npos) << e.rule();
      EXPECT_NE(std::string(e.what()).find(c.path), std::string::npos) << e.what();
    }
  }
}

TEST(SweepFileRules, FileLevelErrors) {
  const std::string dir = bt::scratch("sweep_rules");
  // Unreadable sweep file.
  try {
    load_sweep(dir + "/missing.json");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), dir + "/missing.json");
    EXPECT_NE(e.rule().find("cannot open sweep file: No such file"), std::string::npos) << e.rule();
  }
  // Malformed JSON with line and column.
  std::ofstream(dir + "/bad.json") << "{\n  \"base\": \"x.json\",\n  \"grid\": {,}\n}\n";
  try {
    load_sweep(dir + "/bad.json");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.rule().find("line 3, column 12: malformed JSON"), std::string::npos) << e.rule();
  }
  // A relative base path resolves against the sweep file's directory, and the base's own
  // errors name its file.
  std::ofstream(dir + "/base.json") << R"({"name": "b", "circuit": {"L": -1}})";
  std::ofstream(dir + "/s.json") << R"({"base": "base.json"})";
  try {
    load_sweep(dir + "/s.json");
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "base.circuit.L");
    EXPECT_NE(e.rule().find("must be > 0"), std::string::npos) << e.rule();
    EXPECT_NE(e.rule().find("(in " + dir + "/base.json)"), std::string::npos) << e.rule();
  }
  std::ofstream(dir + "/base.json")
      << bt::slurp(bt::source_dir() + "/configs/paper.json");
  const SweepSpec spec = load_sweep(dir + "/s.json");
  EXPECT_EQ(spec.name, "s");  // the file's stem when "name" is absent
  EXPECT_EQ(point_count(spec), 1u);
  EXPECT_EQ(spec.base["name"], "paper");
}

TEST(SweepFileRules, ValidationSettings) {
  const SweepSpec plain = parse(with_base(ojson::object()));
  EXPECT_EQ(plain.validation.time_scale, 1.0);
  EXPECT_FALSE(plain.validation.noise.has_value());
  const SweepSpec quick = parse(with_base(ojson::parse(R"({"validation": {"time_scale": 0.5, "noise": false}})")));
  EXPECT_EQ(quick.validation.time_scale, 0.5);
  EXPECT_EQ(quick.validation.noise, std::optional<bool>(false));
}

TEST(SweepFileRules, ShippedSweepsLoad) {
  const SweepSpec ci = load_sweep(bt::source_dir() + "/configs/sweeps/ci.json");
  EXPECT_EQ(ci.name, "ci");
  EXPECT_EQ(point_count(ci), 3u * 2u * 2u);
  const SweepSpec study = load_sweep(bt::source_dir() + "/configs/sweeps/tolerance_1000.json");
  EXPECT_EQ(point_count(study), 1000u);
  ASSERT_EQ(study.monte_carlo.params.size(), 3u);
  EXPECT_EQ(study.monte_carlo.params[0].key, "circuit.L");
  EXPECT_TRUE(study.monte_carlo.params[0].relative);
  EXPECT_EQ(study.monte_carlo.params[0].b, 0.2);
  EXPECT_EQ(study.monte_carlo.params[1].dist, Distribution::Normal);
  EXPECT_DOUBLE_EQ(study.monte_carlo.params[1].b, 0.1 / 3);
  EXPECT_EQ(study.monte_carlo.params[2].a, 8.0);
  EXPECT_EQ(study.monte_carlo.params[2].b, 12.0);
}
