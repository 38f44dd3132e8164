// Batch sweeps (issue 5): a grid over config keys times Monte Carlo tolerance samples,
// every point synthesized (and validated), results streamed to CSV/JSONL/JUnit/summary
// files that are byte-identical whatever the thread count or sharding. docs/sweeps.md
// is the reference for the sweep file and the outputs.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/errors.hpp"

namespace boostdesign {

// One grid axis: a dotted config key and the JSON values written there, in file order.
struct GridAxis {
  std::string key;                   // e.g. "controller.alpha"
  std::vector<nlohmann::json> values;  // numbers, unit strings ("1 mH") or objects (a Ro range)
};

enum class Distribution {
  Uniform,  // flat on [a, b)
  Normal,   // mean a, standard deviation b (Box–Muller, never std::normal_distribution)
};

// One Monte Carlo parameter. Relative parameters scale the base value: x = x_base · (1 + δ),
// δ drawn from the distribution; absolute ones are drawn directly.
struct MonteCarloParam {
  std::string key;
  Distribution dist = Distribution::Uniform;
  bool relative = false;
  double base_value = 0.0;  // x_base, SI (relative parameters only)
  double a = 0.0;           // Uniform: lower end; Normal: mean (δ or x)
  double b = 0.0;           // Uniform: upper end; Normal: standard deviation (δ or x)
};

struct MonteCarlo {
  std::uint64_t samples = 0;  // 0: no Monte Carlo axis
  std::uint64_t seed = 0;
  std::vector<MonteCarloParam> params;  // file order
};

// The sweep file's "validation" object: how every point's validation (validation.hpp,
// validate_design) is shortened. The pass criteria stay those of each point's config.
struct SweepValidationSettings {
  double time_scale = 1.0;  // multiplies every validation horizon (ValidationOptions::time_scale)
  std::optional<bool> noise;  // measurement noise in validation runs (empty: each config's)
};

struct SweepSpec {
  std::string name;          // "name" in the file, else the file's stem
  std::string source;        // file path (or "<inline>"), for messages
  nlohmann::json base;       // the base config JSON, as written (validated at load)
  std::vector<GridAxis> grid;  // first axis varies slowest
  MonteCarlo monte_carlo;
  SweepValidationSettings validation;
  int kappa_rows = 0;        // rows m of κ (m×2) reserved in the columns: max over the grid
};

// Parses a sweep document. base_dir resolves a relative "base" path. Throws ConfigError
// naming the sweep-file path ("grid.controller.alpha.linspace"), the value and the rule.
SweepSpec parse_sweep(const nlohmann::ordered_json& doc, const std::string& base_dir,
                      const std::string& source, const std::string& default_name);
// Reads a sweep file (malformed JSON reported with line/column) then parse_sweep.
SweepSpec load_sweep(const std::string& path);

// Number of points: grid product × max(samples, 1).
std::uint64_t point_count(const SweepSpec& spec);

// One point. id = grid_flat · S + sample, S = max(samples, 1); the grid index is
// mixed-radix with the last axis fastest.
struct SweepPoint {
  std::uint64_t id = 0;
  std::vector<std::size_t> grid_index;     // per axis
  std::vector<nlohmann::json> grid_values;  // per axis
  std::uint64_t sample = 0;
  std::vector<double> mc_values;           // per Monte Carlo parameter, SI
};
SweepPoint sweep_point(const SweepSpec& spec, std::uint64_t id);

// The point's config JSON: base with every swept key set. Throws ConfigError when a key
// cannot be set (its parent is not an object).
nlohmann::json point_config(const SweepSpec& spec, const SweepPoint& point);

// Sets a dotted key in a config JSON, creating missing objects. A plain value met on the way
// to "nominal", "min" or "max" becomes the range {"nominal": v, "min": v, "max": v} first,
// so "circuit.Ro.max" can be swept when the base has "Ro": 10.
void set_dotted_key(nlohmann::json& config, const std::string& key, const nlohmann::json& value);

// The Monte Carlo value of parameter `param` in sample `sample`. Its generator is seeded from
// (seed, sample, key) alone (splitmix64), so a value does not depend on the thread, the shard,
// the other parameters or the grid point (common random numbers across the grid).
double monte_carlo_value(const MonteCarloParam& param, std::uint64_t seed, std::uint64_t sample);

// Output columns, in order (results.csv header; results.jsonl keys). Stable: they depend on
// the sweep file only, never on options or results.
std::vector<std::string> result_columns(const SweepSpec& spec);

// 64-bit FNV-1a of everything that defines the points and their validation (hex): shards must
// share it to be merged.
std::string sweep_fingerprint(const SweepSpec& spec);

struct SweepOptions {
  unsigned threads = 0;      // 0: std::thread::hardware_concurrency()
  unsigned shard_index = 1;  // K of --shard K/N, 1-based
  unsigned shard_count = 1;  // N; point p belongs to shard K when p % N == K - 1
  bool sharded = false;      // --shard given (also 1/1): the outputs carry shard.json for merge
  bool validate = true;      // run the validation after a successful synthesis
  std::string out_dir;       // created if missing
};

// Most shards a sweep may be split into (--shard K/N, shard.json of merge).
inline constexpr unsigned kMaxShards = 100000;

// Parses "K/N" (1 ≤ K ≤ N ≤ kMaxShards; the CLI's --shard). Throws ConfigError("--shard", ...)
// with the rule.
void parse_shard(const std::string& text, unsigned& shard_index, unsigned& shard_count);

struct SweepProgress {
  std::uint64_t done = 0;   // points finished (this shard)
  std::uint64_t total = 0;  // points in this shard
  double rate_per_s = 0.0;  // points per second since the start
  double eta_s = -1.0;      // seconds left at that rate (< 0: unknown)
};
// Called from the thread that called run_sweep, at start, at most every 0.2 s while points
// finish, and once at the end. Owned by the CLI: the library never prints.
using ProgressSink = std::function<void(const SweepProgress&)>;

struct SweepCounts {
  std::uint64_t points = 0;
  std::uint64_t passed = 0;
  std::uint64_t failed = 0;  // = the sum of the per-status counts below
  std::uint64_t invalid_config = 0;
  std::uint64_t infeasible = 0;
  std::uint64_t solver_failure = 0;
  std::uint64_t design_refused = 0;
  std::uint64_t validation_failed = 0;
  std::uint64_t error = 0;  // unexpected exception inside a point (its message is the reason)
};

struct SweepOutcome {
  SweepCounts counts;
  std::vector<std::string> files;  // written outputs, in commit order
  // Every point done (also true for an empty shard); the CLI maps false to exit 1.
  bool all_done() const { return counts.failed == 0; }
};

// Runs the sweep (or one shard of it) and writes, atomically and byte-deterministically,
// results.csv, results.jsonl, summary.json and junit.xml into options.out_dir (a shard also
// writes shard.json for merge_shards). A failing point is a row, never an exception; I/O
// errors throw OutputError and a SIGINT/SIGTERM throws Interrupted (errors.hpp), both
// leaving the earlier outputs as they were and no temporary behind.
SweepOutcome run_sweep(const SweepSpec& spec, const SweepOptions& options,
                       const ProgressSink& progress = {});

// Joins the outputs of shard runs 1..N of one sweep into out_dir: exactly the bytes of an
// unsharded run. Throws std::runtime_error when the directories are not the complete set of
// shards of one sweep (missing, duplicate or mismatched shards, rows out of place).
SweepOutcome merge_shards(const std::vector<std::string>& shard_dirs, const std::string& out_dir);

}  // namespace boostdesign
