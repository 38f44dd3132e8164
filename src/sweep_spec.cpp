// Sweep file loader and point generator (issue 5; reference: docs/sweeps.md). Every rule
// names its sweep-file path; every swept key is validated by the normal config validator.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string_view>

#include "boostdesign/sweep.hpp"
#include "json_reader.hpp"
#include "units.hpp"

namespace boostdesign {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

namespace {

// More points than this is a typo in a sweep file, and ids stay exact in a double.
constexpr std::uint64_t kMaxPoints = std::uint64_t{1} << 40;
// A linspace/logspace axis is materialised at load: its count is bounded like the file size.
constexpr std::uint64_t kMaxAxisValues = 1000000;
// κ's row count is found by loading every combination of the axes that shape the exo-model.
constexpr std::uint64_t kMaxShapeCombinations = 100000;

using input::fail;
using input::join;

void check_keys(const ojson& obj, const std::string& path, std::initializer_list<std::string_view> keys) {
  input::check_known_keys(obj, path, keys);
}

const ojson* find(const ojson& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

const ojson& require(const ojson& obj, const std::string& path, const char* key, const std::string& what) {
  const ojson* j = find(obj, key);
  if (j == nullptr) fail(join(path, key), "", "required field is missing (" + what + ")");
  return *j;
}

double finite_number(const ojson& j, const std::string& path) {
  if (!j.is_number()) fail(path, json_excerpt(j), "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(path, json_excerpt(j), "must be a finite number");
  return v;
}

std::uint64_t integer_at_least(const ojson& j, const std::string& path, std::uint64_t lo) {
  const std::string rule = "must be an integer \u2265 " + std::to_string(lo);
  // As in the config loader, 3.0 is 3; a fraction, a negative or a non-number is not.
  std::uint64_t v = 0;
  if (j.is_number_unsigned()) {
    v = j.get<std::uint64_t>();
  } else if (j.is_number_integer()) {
    if (j.get<std::int64_t>() < 0) fail(path, json_excerpt(j), rule);
    v = static_cast<std::uint64_t>(j.get<std::int64_t>());
  } else if (j.is_number_float()) {
    const double d = j.get<double>();
    if (!(d >= 0.0 && d < 1.8e19 && d == std::floor(d))) fail(path, json_excerpt(j), rule);
    v = static_cast<std::uint64_t>(d);
  } else {
    fail(path, json_excerpt(j), rule);
  }
  if (v < lo) fail(path, json_excerpt(j), rule);
  return v;
}

json plain(const ojson& j) { return json::parse(j.dump()); }

// ---- grid axes --------------------------------------------------------------------------

// A value from linspace/logspace: integral values of an integer-endpoint axis stay integers,
// so integer config keys (hysteresis.grid.vin) can be swept with linspace.
json axis_number(double v, bool integer_endpoints) {
  if (integer_endpoints && v == std::floor(v) && std::fabs(v) < 9.0e15)
    return json(static_cast<std::int64_t>(v));
  return json(v);
}

struct SpaceArgs {
  double a = 0.0, b = 0.0;
  std::uint64_t n = 0;
  bool integers = false;
};

SpaceArgs space_args(const ojson& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3) fail(path, json_excerpt(j), "must be [first, last, count]");
  SpaceArgs s;
  s.a = finite_number(j[0], path + "[0]");
  s.b = finite_number(j[1], path + "[1]");
  s.n = integer_at_least(j[2], path + "[2]", 2);
  if (s.n > kMaxAxisValues)
    fail(path + "[2]", json_excerpt(j[2]), "must be \u2264 " + std::to_string(kMaxAxisValues) + " (values of one axis)");
  s.integers = j[0].is_number_integer() && j[1].is_number_integer();
  return s;
}

// Evenly spaced from a to b inclusive; both ends exact.
std::vector<json> linspace(const SpaceArgs& s) {
  std::vector<json> v;
  const double last = static_cast<double>(s.n - 1);
  for (std::uint64_t i = 0; i < s.n; ++i) {
    const double x = i == 0 ? s.a : i + 1 == s.n ? s.b : s.a + (s.b - s.a) * (static_cast<double>(i) / last);
    v.push_back(axis_number(x, s.integers));
  }
  return v;
}

// Geometric from a to b inclusive (the values, not exponents as in numpy); both ends exact.
std::vector<json> logspace(const SpaceArgs& s) {
  std::vector<json> v;
  const double last = static_cast<double>(s.n - 1);
  for (std::uint64_t i = 0; i < s.n; ++i) {
    const double x =
        i == 0 ? s.a : i + 1 == s.n ? s.b : s.a * std::pow(s.b / s.a, static_cast<double>(i) / last);
    v.push_back(axis_number(x, s.integers));
  }
  return v;
}

void check_dotted_key(const std::string& key, const std::string& path) {
  const std::string rule = "must be a dotted config key such as \"controller.alpha\"";
  if (key.empty() || key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos)
    fail(path, "\"" + key + "\"", rule);
}

GridAxis read_axis(const std::string& key, const ojson& j, const std::string& path) {
  check_dotted_key(key, path);
  GridAxis axis{key, {}};
  if (j.is_array()) {
    if (j.empty()) fail(path, json_excerpt(j), "must list at least one value");
    for (std::size_t i = 0; i < j.size(); ++i) {
      const ojson& v = j[i];
      if (v.is_null()) fail(path + "[" + std::to_string(i) + "]", "null", "must be a config value, not null");
      axis.values.push_back(plain(v));
    }
    return axis;
  }
  const std::string rule = "must be an array of values, {\"linspace\": [first, last, count]} or "
                           "{\"logspace\": [first, last, count]}";
  if (!j.is_object() || j.size() != 1) fail(path, json_excerpt(j), rule);
  if (const ojson* lin = find(j, "linspace")) {
    axis.values = linspace(space_args(*lin, join(path, "linspace")));
  } else if (const ojson* log = find(j, "logspace")) {
    const std::string lpath = join(path, "logspace");
    const SpaceArgs s = space_args(*log, lpath);
    if (s.a <= 0.0) fail(lpath + "[0]", json_excerpt((*log)[0]), "must be > 0 for a logspace");
    if (s.b <= 0.0) fail(lpath + "[1]", json_excerpt((*log)[1]), "must be > 0 for a logspace");
    axis.values = logspace(s);
  } else {
    fail(path, json_excerpt(j), rule);
  }
  return axis;
}

// ---- Monte Carlo ------------------------------------------------------------------------

const json* find_dotted(const json& root, const std::string& key) {
  const json* node = &root;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string seg = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object()) return nullptr;
    const auto it = node->find(seg);
    if (it == node->end()) return nullptr;
    node = &*it;
    if (dot == std::string::npos) return node;
    start = dot + 1;
  }
}

// x_base of a relative parameter: the base's number, or (for "1 mH" and other unit
// strings) the SI value of the resolved base config.
double relative_base_value(const std::string& key, const json& base, const json& resolved,
                           const std::string& path) {
  const json* raw = find_dotted(base, key);
  if (raw != nullptr && raw->is_number()) return raw->get<double>();
  const json* si = find_dotted(resolved, key);
  if (raw != nullptr && raw->is_string() && si != nullptr && si->is_number()) return si->get<double>();
  fail(path, raw == nullptr ? "" : json_excerpt(*raw),
       "a relative tolerance needs a plain number at " + key +
           " in the base config; give \"min\"/\"max\" (uniform) or \"mean\"/\"sigma\" (normal) instead");
}

double relative_width(const ojson& j, const std::string& path) {
  const double r = finite_number(j, path);
  if (!(r > 0.0 && r < 1.0)) fail(path, json_excerpt(j), "must be > 0 and < 1");
  return r;
}

MonteCarloParam read_param(const std::string& key, const ojson& j, const std::string& path,
                           const json& base, const json& resolved) {
  check_dotted_key(key, path);
  if (!j.is_object()) fail(path, json_excerpt(j), "must be an object {\"dist\": \"uniform\" | \"normal\", ...}");
  MonteCarloParam p;
  p.key = key;
  const ojson& dist = require(j, path, "dist", "\"uniform\" or \"normal\"");
  const std::string dpath = join(path, "dist");
  if (dist == "uniform") {
    p.dist = Distribution::Uniform;
    check_keys(j, path, {"dist", "rel", "min", "max"});
    if (const ojson* rel = find(j, "rel")) {
      if (find(j, "min") || find(j, "max"))
        fail(path, json_excerpt(j), "give either \"rel\" or \"min\" and \"max\", not both");
      const double r = relative_width(*rel, join(path, "rel"));
      p.relative = true;
      p.a = -r;
      p.b = r;
    } else {
      p.a = finite_number(require(j, path, "min", "a number; or give \"rel\" instead"), join(path, "min"));
      p.b = finite_number(require(j, path, "max", "a number, with \"min\""), join(path, "max"));
      if (!(p.a < p.b)) fail(join(path, "min"), json_excerpt(j["min"]), "must be < " + join(path, "max") + " = " + json_excerpt(j["max"]));
    }
  } else if (dist == "normal") {
    p.dist = Distribution::Normal;
    check_keys(j, path, {"dist", "rel_3sigma", "mean", "sigma"});
    if (const ojson* rel = find(j, "rel_3sigma")) {
      if (find(j, "mean") || find(j, "sigma"))
        fail(path, json_excerpt(j), "give either \"rel_3sigma\" or \"mean\" and \"sigma\", not both");
      p.relative = true;
      p.a = 0.0;
      p.b = relative_width(*rel, join(path, "rel_3sigma")) / 3.0;
    } else {
      p.a = finite_number(require(j, path, "mean", "a number; or give \"rel_3sigma\" instead"), join(path, "mean"));
      p.b = finite_number(require(j, path, "sigma", "a number > 0, with \"mean\""), join(path, "sigma"));
      if (!(p.b > 0.0)) fail(join(path, "sigma"), json_excerpt(j["sigma"]), "must be > 0");
    }
  } else {
    fail(dpath, json_excerpt(dist), "must be \"uniform\" or \"normal\"");
  }
  if (p.relative) p.base_value = relative_base_value(key, base, resolved, path);
  return p;
}

MonteCarlo read_monte_carlo(const ojson& j, const json& base, const json& resolved) {
  const std::string path = "monte_carlo";
  if (!j.is_object()) fail(path, json_excerpt(j), "must be an object {\"samples\", \"seed\", \"params\"}");
  check_keys(j, path, {"samples", "seed", "params"});
  MonteCarlo mc;
  mc.samples = integer_at_least(require(j, path, "samples", "an integer \u2265 1"), join(path, "samples"), 1);
  if (mc.samples > kMaxPoints) fail(join(path, "samples"), json_excerpt(j["samples"]), "must be \u2264 2^40");
  mc.seed = integer_at_least(require(j, path, "seed", "an integer \u2265 0"), join(path, "seed"), 0);
  const ojson& params = require(j, path, "params", "an object of dotted config keys");
  const std::string ppath = join(path, "params");
  if (!params.is_object() || params.empty())
    fail(ppath, json_excerpt(params), "must be a non-empty object {\"circuit.L\": {\"dist\": ...}, ...}");
  for (auto it = params.begin(); it != params.end(); ++it)
    mc.params.push_back(read_param(it.key(), it.value(), join(ppath, it.key()), base, resolved));
  return mc;
}

// ---- base config ------------------------------------------------------------------------

json read_base(const ojson& j, const std::string& base_dir, std::string& base_source) {
  if (j.is_object()) {
    base_source = "";
    return plain(j);
  }
  if (!j.is_string() || j.get<std::string>().empty())
    fail("base", json_excerpt(j), "must be a config file path (relative to the sweep file) or a config object");
  std::filesystem::path p(j.get<std::string>());
  if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
  base_source = p.lexically_normal().string();
  std::string text;
  try {
    text = input::read_input_file(base_source, "config file");
  } catch (const ConfigError& e) {
    fail("base", json_excerpt(j), std::string("cannot read the base config: ") + e.what());
  }
  try {
    return input::parse_json(text, base_source);
  } catch (const ConfigError& e) {
    fail("base", json_excerpt(j), e.what());
  }
}

// True when `a` equals `b` or one is a dotted prefix of the other ("circuit.Ro", "circuit.Ro.max").
bool keys_overlap(const std::string& a, const std::string& b) {
  const std::string& s = a.size() <= b.size() ? a : b;
  const std::string& l = a.size() <= b.size() ? b : a;
  return l.compare(0, s.size(), s) == 0 && (l.size() == s.size() || l[s.size()] == '.');
}

// A swept key must be a config key: set it on the base and let the config validator judge.
// Only an "unknown key" at (or above) the swept key is a sweep-file error; any other rule
// is a property of the value, which makes that point invalid, not the sweep.
void check_config_key(const std::string& key, const json& value, const json& base, const std::string& path) {
  json trial = base;
  try {
    set_dotted_key(trial, key, value);
  } catch (const ConfigError& e) {
    fail(path, "", e.rule());
  }
  try {
    parse_config(trial);
  } catch (const ConfigError& e) {
    const bool at_or_above = key == e.path() || key.compare(0, e.path().size() + 1, e.path() + ".") == 0;
    if (at_or_above && e.rule().compare(0, 11, "unknown key") == 0)
      fail(path, "", "not a config key: " + std::string(e.what()));
  }
}

int exo_rows(const Config& cfg) { return static_cast<int>(cfg.estimator.A_p.rows()); }

// Axes that can change m, the exo-model's size: the model, its order and its matrices.
bool shapes_exo_model(const std::string& key) {
  for (const char* k : {"estimator", "estimator.model", "estimator.order", "estimator.A_p", "estimator.C_p"})
    if (keys_overlap(key, k)) return true;
  return false;
}

// κ is m×2 with m set by the estimator model: reserve the largest m over every combination of
// the axes that shape it (the other axes cannot change m, so they are not enumerated).
int kappa_rows_over_grid(const SweepSpec& spec, int base_rows) {
  std::vector<const GridAxis*> axes;
  std::uint64_t combinations = 1;
  for (const GridAxis& a : spec.grid) {
    if (!shapes_exo_model(a.key)) continue;
    axes.push_back(&a);
    if (a.values.size() > kMaxShapeCombinations / combinations)
      fail(join("grid", a.key), "",
           "the axes that shape the estimator (model, order, A_p, C_p) may have at most " +
               std::to_string(kMaxShapeCombinations) + " combinations");
    combinations *= a.values.size();
  }
  int rows = base_rows;
  for (std::uint64_t c = 0; c < (axes.empty() ? 0 : combinations); ++c) {
    json cfg = spec.base;
    std::uint64_t rest = c;
    for (const GridAxis* a : axes) {
      set_dotted_key(cfg, a->key, a->values[static_cast<std::size_t>(rest % a->values.size())]);
      rest /= a->values.size();
    }
    try {
      rows = std::max(rows, exo_rows(parse_config(cfg)));
    } catch (const ConfigError&) {
      continue;  // such a point is recorded as invalid when it runs
    }
  }
  return rows;
}

std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ULL;

// splitmix64 (Steele, Lea, Flood 2014): the generator of one (seed, sample, key) stream.
struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() { return mix64(state += kGolden); }
  // [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : s) h = (h ^ c) * 0x100000001B3ULL;
  return h;
}

}  // namespace

void set_dotted_key(json& config, const std::string& key, const json& value) {
  json* node = &config;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    const std::string seg = key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object())
      fail(key, json_excerpt(*node), "cannot set: " + key.substr(0, start == 0 ? 0 : start - 1) + " is not an object");
    if (dot == std::string::npos) {
      (*node)[seg] = value;
      return;
    }
    const std::string next = key.substr(dot + 1, key.find('.', dot + 1) - dot - 1);
    json& child = (*node)[seg];  // creates a missing key as null
    if (child.is_null()) child = json::object();
    const bool range_end = next == "nominal" || next == "min" || next == "max";
    if (range_end && (child.is_number() || child.is_string())) {
      const json v = child;
      child = json{{"nominal", v}, {"min", v}, {"max", v}};
    }
    node = &child;
    start = dot + 1;
  }
}

SweepSpec parse_sweep(const ojson& doc, const std::string& base_dir, const std::string& source,
                      const std::string& default_name) {
  if (!doc.is_object()) fail("", json_excerpt(doc), "a sweep file must be a JSON object");
  check_keys(doc, "", {"name", "base", "grid", "monte_carlo", "validation"});
  SweepSpec spec;
  spec.source = source;
  spec.name = default_name;
  if (const ojson* name = find(doc, "name")) {
    if (!name->is_string() || name->get<std::string>().empty())
      fail("name", json_excerpt(*name), "must be a non-empty string");
    spec.name = name->get<std::string>();
  }

  std::string base_source;
  spec.base = read_base(require(doc, "", "base", "a config file path or a config object"), base_dir, base_source);
  Config base_cfg;
  try {
    base_cfg = parse_config(spec.base);
  } catch (const ConfigError& e) {
    fail("base." + e.path(), e.value(),
         e.rule() + (base_source.empty() ? "" : " (in " + base_source + ")"));
  }
  const json resolved = resolved_config(base_cfg);

  if (const ojson* grid = find(doc, "grid")) {
    if (!grid->is_object()) fail("grid", json_excerpt(*grid), "must be an object {\"dotted.key\": values, ...}");
    for (auto it = grid->begin(); it != grid->end(); ++it)
      spec.grid.push_back(read_axis(it.key(), it.value(), join("grid", it.key())));
  }
  if (const ojson* mc = find(doc, "monte_carlo")) spec.monte_carlo = read_monte_carlo(*mc, spec.base, resolved);
  if (const ojson* v = find(doc, "validation")) {
    if (!v->is_object()) fail("validation", json_excerpt(*v), "must be an object {\"time_scale\", \"noise\"}");
    check_keys(*v, "validation", {"time_scale", "noise"});
    if (const ojson* t = find(*v, "time_scale")) {
      spec.validation.time_scale = finite_number(*t, "validation.time_scale");
      if (!(spec.validation.time_scale > 0.0 && spec.validation.time_scale <= 1.0))
        fail("validation.time_scale", json_excerpt(*t), "must be > 0 and \u2264 1 (a shortening factor)");
    }
    if (const ojson* noise = find(*v, "noise")) {
      if (!noise->is_boolean()) fail("validation.noise", json_excerpt(*noise), "must be true or false");
      spec.validation.noise = noise->get<bool>();
    }
  }

  // Every swept key once, none inside another, each a real config key.
  std::vector<std::pair<std::string, std::string>> keys;  // (key, sweep-file path)
  for (const GridAxis& a : spec.grid) keys.emplace_back(a.key, join("grid", a.key));
  for (const MonteCarloParam& p : spec.monte_carlo.params)
    keys.emplace_back(p.key, join("monte_carlo.params", p.key));
  for (std::size_t i = 0; i < keys.size(); ++i)
    for (std::size_t k = 0; k < i; ++k)
      if (keys_overlap(keys[i].first, keys[k].first))
        fail(keys[i].second, "", "overlaps " + keys[k].second + ": each config key is swept by one axis");
  for (const GridAxis& a : spec.grid) check_config_key(a.key, a.values.front(), spec.base, join("grid", a.key));
  for (const MonteCarloParam& p : spec.monte_carlo.params) {
    const double probe = p.relative ? p.base_value : p.a;
    check_config_key(p.key, json(probe), spec.base, join("monte_carlo.params", p.key));
  }

  std::uint64_t n = std::max<std::uint64_t>(spec.monte_carlo.samples, 1);
  for (const GridAxis& a : spec.grid) {
    if (a.values.size() > kMaxPoints / n)
      fail("grid", "", "the sweep has more than 2^40 points (grid product \u00d7 samples)");
    n *= a.values.size();
  }
  spec.kappa_rows = kappa_rows_over_grid(spec, exo_rows(base_cfg));
  return spec;
}

SweepSpec load_sweep(const std::string& path) {
  const ojson doc = input::parse_ordered_json(input::read_input_file(path, "sweep file"), path);
  const std::filesystem::path p(path);
  return parse_sweep(doc, p.parent_path().string(), path, p.stem().string());
}

std::uint64_t point_count(const SweepSpec& spec) {
  std::uint64_t n = std::max<std::uint64_t>(spec.monte_carlo.samples, 1);
  for (const GridAxis& a : spec.grid) n *= a.values.size();
  return n;
}

SweepPoint sweep_point(const SweepSpec& spec, std::uint64_t id) {
  SweepPoint pt;
  pt.id = id;
  const std::uint64_t samples = std::max<std::uint64_t>(spec.monte_carlo.samples, 1);
  pt.sample = id % samples;
  std::uint64_t g = id / samples;
  pt.grid_index.assign(spec.grid.size(), 0);
  pt.grid_values.resize(spec.grid.size());
  for (std::size_t i = spec.grid.size(); i-- > 0;) {  // last axis fastest
    const std::uint64_t size = spec.grid[i].values.size();
    pt.grid_index[i] = static_cast<std::size_t>(g % size);
    pt.grid_values[i] = spec.grid[i].values[pt.grid_index[i]];
    g /= size;
  }
  for (const MonteCarloParam& p : spec.monte_carlo.params)
    pt.mc_values.push_back(monte_carlo_value(p, spec.monte_carlo.seed, pt.sample));
  return pt;
}

json point_config(const SweepSpec& spec, const SweepPoint& point) {
  json cfg = spec.base;
  for (std::size_t i = 0; i < spec.grid.size(); ++i) set_dotted_key(cfg, spec.grid[i].key, point.grid_values[i]);
  for (std::size_t i = 0; i < spec.monte_carlo.params.size(); ++i)
    set_dotted_key(cfg, spec.monte_carlo.params[i].key, json(point.mc_values[i]));
  return cfg;
}

double monte_carlo_value(const MonteCarloParam& param, std::uint64_t seed, std::uint64_t sample) {
  SplitMix64 rng{mix64(mix64(seed ^ fnv1a64(param.key)) + kGolden * (sample + 1))};
  double x = 0.0;
  if (param.dist == Distribution::Uniform) {
    x = param.a + (param.b - param.a) * rng.uniform();
  } else {
    // Box–Muller, one of the pair; u1 ∈ (0, 1] keeps the logarithm finite.
    const double u1 = 1.0 - rng.uniform();
    const double u2 = rng.uniform();
    constexpr double kTwoPi = 6.283185307179586476925286766559;
    x = param.a + param.b * std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
  }
  return param.relative ? param.base_value * (1.0 + x) : x;
}

std::string sweep_fingerprint(const SweepSpec& spec) {
  json grid = json::array();
  for (const GridAxis& a : spec.grid) grid.push_back({a.key, a.values});
  json params = json::array();
  for (const MonteCarloParam& p : spec.monte_carlo.params)
    params.push_back({p.key, p.dist == Distribution::Uniform ? "uniform" : "normal", p.relative, p.base_value, p.a, p.b});
  const json all = {{"name", spec.name},
                    {"base", spec.base},
                    {"grid", grid},
                    {"samples", spec.monte_carlo.samples},
                    {"seed", spec.monte_carlo.seed},
                    {"params", params},
                    {"time_scale", spec.validation.time_scale},
                    {"noise", spec.validation.noise ? json(*spec.validation.noise) : json()}};
  static const char* const kHex = "0123456789abcdef";
  std::string hex;
  for (std::uint64_t h = fnv1a64(all.dump()), i = 0; i < 16; ++i, h >>= 4) hex.insert(hex.begin(), kHex[h & 15]);
  return hex;
}

std::vector<std::string> result_columns(const SweepSpec& spec) {
  std::vector<std::string> c{"point"};
  for (const GridAxis& a : spec.grid) c.push_back(a.key);
  if (spec.monte_carlo.samples > 0) {
    c.push_back("sample");
    for (const MonteCarloParam& p : spec.monte_carlo.params) c.push_back(p.key);
  }
  for (const char* k : {"status", "feasible", "alpha_max", "min_eig_P", "max_eig_lmi", "h_nominal"}) c.push_back(k);
  for (int r = 1; r <= spec.kappa_rows; ++r)
    for (int k = 1; k <= 2; ++k) c.push_back("kappa_" + std::to_string(r) + "_" + std::to_string(k));
  for (const char* k : {"val_checks", "val_failed_checks", "val_worst_ratio", "val_vo_error", "val_fs_error",
                        "val_p1_hat_error", "val_p2_hat_error", "val_settling_time", "val_simulated_s"})
    c.push_back(k);
  c.push_back("validated");
  c.push_back("pass");
  c.push_back("reason");
  return c;
}

}  // namespace boostdesign
