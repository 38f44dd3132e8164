// Config loader and validator (STYLE.md item 2). Every key is read through a handful of
// helpers (read_number, read_range, read_int, read_bool, read_enum, section with
// check_known_keys), so each rule and its message is written once. The key reference is
// docs/config-reference.md.
#include "boostdesign/config.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "boostdesign/scenario.hpp"
#include "json_reader.hpp"
#include "units.hpp"

namespace boostdesign {

using json = nlohmann::json;

namespace {

std::string one_line(std::string s) {
  std::replace_if(
      s.begin(), s.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return s;
}

std::string error_message(const std::string& path, const std::string& value,
                          const std::string& rule) {
  std::string msg = path.empty() ? "config" : path;
  if (!value.empty()) msg += " = " + value;
  return one_line(msg + ": " + rule);
}

}  // namespace

ConfigError::ConfigError(std::string path, std::string value, std::string rule)
    : std::runtime_error(error_message(path, value, rule)),
      path_(std::move(path)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using input::fail;
using input::join;

const char* type_name(const json& j) { return input::type_name(j.type()); }

// Derived bounds and defaults in messages: 12 significant digits, so 1/(2·1e-5 s) reads
// 50000, not 49999.99999999999.
std::string readable(double v) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.12g", v);
  return buf.data();
}

std::string with_unit(const std::string& number, Unit unit) {
  return unit == Unit::None ? number : number + " " + unit_symbol(unit);
}

using Keys = std::initializer_list<std::string_view>;

void check_known_keys(const json& obj, const std::string& path, Keys keys) {
  input::check_known_keys(obj, path, keys);
}

// A JSON object with its dotted path.
struct Obj {
  const json& j;
  std::string path;
};

const json& empty_object() {
  static const json empty = json::object();
  return empty;
}

const json* find(const Obj& o, std::string_view key) {
  const auto it = o.j.find(key);
  return it == o.j.end() ? nullptr : &*it;
}

// A sub-object whose keys are all in `keys`; an absent optional section reads as {}.
Obj section(const Obj& parent, std::string_view key, Keys keys, bool required) {
  std::string path = join(parent.path, key);
  const json* j = find(parent, key);
  if (j == nullptr) {
    if (required) fail(path, "", "required section is missing");
    return {empty_object(), path};
  }
  if (!j->is_object())
    fail(path, json_excerpt(*j), std::string("must be an object, not ") + type_name(*j));
  check_known_keys(*j, path, keys);
  return {*j, path};
}

// An admissible interval for a number, with its rule text.
struct Bounds {
  double lo = -kInf;
  bool lo_open = false;
  double hi = kInf;
  bool hi_open = false;

  bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  std::string rule() const {
    std::string r = "must be";
    if (lo > -kInf) r += std::string(lo_open ? " > " : " \u2265 ") + readable(lo);
    if (lo > -kInf && hi < kInf) r += " and";
    if (hi < kInf) r += std::string(hi_open ? " < " : " \u2264 ") + readable(hi);
    return r;
  }
};
constexpr Bounds kAnyFinite{};
constexpr Bounds kPositive{0.0, true, kInf, false};
constexpr Bounds kNonNegative{0.0, false, kInf, false};
constexpr Bounds kOpenUnit{0.0, true, 1.0, true};

// A number read from the config: SI value, its path, and its text as written (or the
// default marked as such) for messages.
struct Number {
  double value = 0.0;
  std::string path;
  std::string text;
};

void check(const Number& n, const Bounds& b) {
  if (!b.contains(n.value)) fail(n.path, n.text, b.rule());
}

// A JSON number, or (for fields with a unit) a string with an SI prefix and unit.
Number number_at(const json& j, const std::string& path, Unit unit) {
  Number n{0.0, path, ""};
  if (j.is_number()) {
    n.value = j.get<double>();
    if (!std::isfinite(n.value)) {
      n.text = with_unit(std::isnan(n.value) ? "nan" : (n.value > 0 ? "inf" : "-inf"), unit);
      fail(path, n.text, "must be a finite number");
    }
    n.text = with_unit(j.dump(), unit);
  } else if (j.is_string() && unit != Unit::None) {
    n.text = j.get<std::string>();  // later rules quote it as written: "460 V"
    const ParsedQuantity q = parse_quantity(n.text, unit);
    if (!q.ok()) fail(path, json_excerpt(j), q.error);  // quoted, so "4000" reads as a string
    n.value = q.value_si;
  } else if (unit == Unit::None) {
    fail(path, json_excerpt(j), std::string("must be a number, not ") + type_name(j));
  } else {
    fail(path, json_excerpt(j),
         std::string("must be a number in ") + unit_symbol(unit) +
             " or a string with a unit such as \"" + with_unit("1", unit) + "\", not " +
             type_name(j));
  }
  return n;
}

Number read_number(const Obj& o, std::string_view key, Unit unit, const Bounds& bounds,
                   std::optional<double> fallback = std::nullopt) {
  const std::string path = join(o.path, key);
  Number n;
  if (const json* j = find(o, key)) {
    n = number_at(*j, path, unit);
  } else if (fallback) {
    n = {*fallback, path, with_unit(readable(*fallback), unit) + " (default)"};
  } else {
    fail(path, "",
         unit == Unit::None
             ? std::string("required field is missing (a number)")
             : std::string("required field is missing (a number in ") + unit_symbol(unit) + ")");
  }
  check(n, bounds);
  return n;
}

// nominal ≤ max etc. for a Range, with the Number of each end for later rules.
struct NumberRange {
  Number nominal, min, max;
  Range range() const { return {nominal.value, min.value, max.value}; }
};

// {"nominal", "min", "max"} (all required), or a plain number meaning min = max = nominal.
NumberRange read_range(const Obj& o, std::string_view key, Unit unit, const Bounds& bounds) {
  const std::string path = join(o.path, key);
  const json* j = find(o, key);
  if (j == nullptr)
    fail(path, "", "required field is missing ({\"nominal\", \"min\", \"max\"} or a number)");
  if (!j->is_object()) {
    Number n = number_at(*j, path, unit);
    check(n, bounds);
    return {n, n, n};
  }
  check_known_keys(*j, path, {"nominal", "min", "max"});
  const Obj r{*j, path};
  NumberRange nr{read_number(r, "nominal", unit, bounds), read_number(r, "min", unit, bounds),
                 read_number(r, "max", unit, bounds)};
  if (nr.min.value > nr.max.value)
    fail(nr.min.path, nr.min.text, "must be \u2264 " + nr.max.path + " = " + nr.max.text);
  if (nr.nominal.value < nr.min.value || nr.nominal.value > nr.max.value)
    fail(nr.nominal.path, nr.nominal.text,
         "must lie within [" + nr.min.path + ", " + nr.max.path + "] = [" + nr.min.text + ", " +
             nr.max.text + "]");
  return nr;
}

// An integer in [lo, hi]; a number with a fractional part is rejected, 3.0 is 3.
long long read_int(const Obj& o, std::string_view key, long long lo, long long hi,
                   std::optional<long long> fallback = std::nullopt) {
  const std::string path = join(o.path, key);
  const json* j = find(o, key);
  if (j == nullptr) {
    if (!fallback) fail(path, "", "required field is missing (an integer)");
    return *fallback;
  }
  if (!j->is_number())
    fail(path, json_excerpt(*j), std::string("must be an integer, not ") + type_name(*j));
  const std::string range_rule = "must be from " + std::to_string(lo) + " to " + std::to_string(hi);
  if (j->is_number_unsigned() && j->get<unsigned long long>() > static_cast<unsigned long long>(hi))
    fail(path, json_excerpt(*j), range_rule);
  if (j->is_number_integer()) {
    const long long v = j->get<long long>();
    if (v < lo || v > hi) fail(path, json_excerpt(*j), range_rule);
    return v;
  }
  const double v = j->get<double>();
  if (!std::isfinite(v)) fail(path, std::isnan(v) ? "nan" : "inf", "must be a finite integer");
  if (v != std::floor(v)) fail(path, json_excerpt(*j), "must be an integer (no fractional part)");
  if (v < static_cast<double>(lo) || v > static_cast<double>(hi))
    fail(path, json_excerpt(*j), range_rule);
  return static_cast<long long>(v);
}

bool read_bool(const Obj& o, std::string_view key, bool fallback) {
  const json* j = find(o, key);
  if (j == nullptr) return fallback;
  if (!j->is_boolean())
    fail(join(o.path, key), json_excerpt(*j),
         std::string("must be true or false, not ") + type_name(*j));
  return j->get<bool>();
}

// Enum spellings, shared by the reader and resolved_config.
template <class E, std::size_t N>
using Names = std::array<std::pair<std::string_view, E>, N>;

constexpr Names<ExoModelKind, 3> kExoModelNames{{{"constant", ExoModelKind::Constant},
                                                 {"polynomial", ExoModelKind::Polynomial},
                                                 {"general", ExoModelKind::General}}};
constexpr Names<LmiObjective, 2> kObjectiveNames{{{"analytic-center", LmiObjective::AnalyticCenter},
                                                  {"fast-sliding", LmiObjective::FastSliding}}};
constexpr Names<NoiseSeenBy, 4> kSeenByNames{{{"both", NoiseSeenBy::Both},
                                              {"estimator", NoiseSeenBy::Estimator},
                                              {"controller", NoiseSeenBy::Controller},
                                              {"none", NoiseSeenBy::None}}};
constexpr Names<HysteresisCalibration, 2> kCalibrationNames{
    {{"implementation", HysteresisCalibration::Implementation}, {"formula", HysteresisCalibration::Formula}}};
constexpr Names<Precision, 2> kPrecisionNames{
    {{"float", Precision::Float}, {"double", Precision::Double}}};
constexpr Names<Core, 3> kCoreNames{
    {{"cortex-m4f", Core::CortexM4F}, {"cortex-m7", Core::CortexM7}, {"c28x", Core::C28x}}};
constexpr Names<SimEngine, 3> kEngineNames{{{"fixed-step", SimEngine::FixedStep},
                                            {"event-located", SimEngine::EventLocated},
                                            {"exact", SimEngine::Exact}}};
constexpr Names<Rectifier, 2> kRectifierNames{
    {{"synchronous", Rectifier::Synchronous}, {"diode", Rectifier::Diode}}};
const std::initializer_list<std::string_view> kFirmwareKeys = {
    "f_ctrl", "precision", "slow_divider", "f_slow", "core", "core_clock", "load_limit"};

template <class E, std::size_t N>
std::string name_of(const Names<E, N>& names, E value) {
  for (const auto& [text, v] : names)
    if (v == value) return std::string(text);
  return {};
}

template <class E, std::size_t N>
E read_enum(const Obj& o, std::string_view key, const Names<E, N>& names, E fallback) {
  const std::string path = join(o.path, key);
  const json* j = find(o, key);
  if (j == nullptr) return fallback;
  if (j->is_string()) {
    for (const auto& [text, v] : names)
      if (j->get_ref<const std::string&>() == text) return v;
  }
  std::string rule = "must be one of";
  std::vector<std::string_view> texts;
  for (const auto& entry : names) {
    rule += std::string(texts.empty() ? " \"" : ", \"") + std::string(entry.first) + "\"";
    texts.push_back(entry.first);
  }
  if (j->is_string()) {
    const std::string guess = input::closest(j->get<std::string>(), texts);
    if (!guess.empty()) rule += " (did you mean \"" + guess + "\"?)";
  }
  fail(path, json_excerpt(*j), rule);
}

// name: a C identifier (it prefixes generated C symbols and names the output directory). It
// starts with a letter and has no "__" and no trailing "_": the emitted symbols bd_<name>_… and
// BD_<NAME>_… would otherwise hold "__", which C++ reserves (and C, after a leading _).
std::string read_name(const Obj& root) {
  const json* j = find(root, "name");
  if (j == nullptr)
    fail("name", "", "required field is missing (a C identifier such as \"paper\")");
  const std::string rule = "must be a C identifier: a letter followed by at most " +
                           std::to_string(limits::kNameMaxLength - 1) +
                           " letters, digits or single _, not ending in _ (no reserved identifiers in the "
                           "generated C)";
  if (!j->is_string()) fail("name", json_excerpt(*j), rule + ", not " + type_name(*j));
  const std::string name = j->get<std::string>();
  auto ascii_alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  auto ascii_alnum = [&](char c) { return ascii_alpha(c) || c == '_' || (c >= '0' && c <= '9'); };
  const bool ok = !name.empty() &&
                  name.size() <= static_cast<std::size_t>(limits::kNameMaxLength) &&
                  ascii_alpha(name[0]) && std::all_of(name.begin(), name.end(), ascii_alnum) &&
                  name.find("__") == std::string::npos && name.back() != '_';
  if (!ok) fail("name", json_excerpt(*j), rule);
  return name;
}

// One of r_L, r_C, r_on, v_f, r_d: a number (default 0) or, like Ro, {"nominal", "min", "max"}
// (docs/plant.md "Parasitics given as ranges"); returns the nominal, the range in `range`.
double read_parasitic(const Obj& o, std::string_view key, Unit unit, std::optional<Range>& range) {
  const json* j = find(o, key);
  if (j != nullptr && j->is_object()) {
    range = read_range(o, key, unit, kNonNegative).range();
    return range->nominal;
  }
  return read_number(o, key, unit, kNonNegative, 0.0).value;
}

// circuit.parasitics (docs/plant.md): every field optional, default the ideal converter.
void read_parasitics(const Obj& circuit, Parasitics& q, ParasiticRanges& ranges) {
  const Obj o = section(circuit, "parasitics", {"r_L", "r_C", "r_on", "rectifier", "v_f", "r_d", "t_dead"}, false);
  q.r_L_ohm = read_parasitic(o, "r_L", Unit::Ohm, ranges.r_L_ohm);
  q.r_C_ohm = read_parasitic(o, "r_C", Unit::Ohm, ranges.r_C_ohm);
  q.r_on_ohm = read_parasitic(o, "r_on", Unit::Ohm, ranges.r_on_ohm);
  q.rectifier = read_enum(o, "rectifier", kRectifierNames, Rectifier::Synchronous);
  q.v_f_V = read_parasitic(o, "v_f", Unit::Volt, ranges.v_f_V);
  q.r_d_ohm = read_parasitic(o, "r_d", Unit::Ohm, ranges.r_d_ohm);
  const Number t_dead = read_number(o, "t_dead", Unit::Second, kNonNegative, 0.0);
  q.t_dead_s = t_dead.value;
}

// circuit.ratings (optional): component limits that validation checks every run against; an
// absent rating is 0 (not rated). The capacitor and switch must at least hold vo* itself.
Ratings read_ratings(const Obj& circuit, const Number& vo_ref) {
  const Obj r = section(circuit, "ratings", {"vo_max", "iL_max"}, false);
  Ratings ratings;
  if (find(r, "vo_max")) {
    const Number vo_max = read_number(r, "vo_max", Unit::Volt, kPositive);
    if (!(vo_max.value > vo_ref.value))
      fail(vo_max.path, vo_max.text, "must be above " + vo_ref.path + " = " + vo_ref.text +
                                         " (the output sits at vo* in steady state)");
    ratings.vo_max_V = vo_max.value;
  }
  if (find(r, "iL_max")) ratings.iL_max_A = read_number(r, "iL_max", Unit::Ampere, kPositive).value;
  return ratings;
}

Circuit read_circuit(const Obj& root) {
  const Obj c = section(root, "circuit", {"L", "C", "Ro", "vin", "iload", "vo_ref", "parasitics", "ratings"}, true);
  Circuit circuit;
  const Number L = read_number(c, "L", Unit::Henry, kPositive);
  if (L.value < limits::kMinInductance_H || L.value > limits::kMaxInductance_H)
    fail(L.path, L.text, "must be from 1 nH to 1 H (the physical range of a boost inductor)");
  circuit.L_H = L.value;
  const Number C = read_number(c, "C", Unit::Farad, kPositive);
  if (C.value < limits::kMinCapacitance_F || C.value > limits::kMaxCapacitance_F)
    fail(C.path, C.text, "must be from 1 nF to 10 F (the physical range of an output capacitor)");
  circuit.C_F = C.value;
  circuit.Ro_ohm = read_range(c, "Ro", Unit::Ohm, kPositive).range();
  const NumberRange vin = read_range(c, "vin", Unit::Volt, kPositive);
  circuit.vin_V = vin.range();
  circuit.iload_A = read_range(c, "iload", Unit::Ampere, kNonNegative).range();
  const Number vo_ref = read_number(c, "vo_ref", Unit::Volt, kPositive);
  circuit.vo_ref_V = vo_ref.value;
  // A boost converter only steps up: σ* = 1 - vin/vo* must stay in (0, 1) (DESIGN.md §2).
  if (vin.max.value >= vo_ref.value)
    fail(vin.max.path, vin.max.text, "must be below " + vo_ref.path + " = " + vo_ref.text);
  read_parasitics(c, circuit.parasitics, circuit.parasitic_ranges);
  circuit.ratings = read_ratings(c, vo_ref);
  return circuit;
}

ControllerSettings read_controller(const Obj& root) {
  const Obj c = section(root, "controller", {"alpha", "fs"}, true);
  ControllerSettings s;
  s.alpha_per_s = read_number(c, "alpha", Unit::PerSecond, kNonNegative).value;
  s.fs_Hz = read_number(c, "fs", Unit::Hertz, kPositive).value;
  return s;
}

// circuit.parasitics.t_dead against the switching period: both switches are off for t_dead after
// every change of the switch command, twice a period, and a body diode conducts (docs/plant.md).
// A diode rectifier has no second gate, so no dead time. The averaged model counts 2 t_dead a
// period at controller.fs (docs/plant.md §2).
void check_dead_time(Circuit& c, const ControllerSettings& ctrl) {
  const double t_dead = c.parasitics.t_dead_s;
  if (t_dead == 0.0) return;
  const std::string path = "circuit.parasitics.t_dead";
  const std::string text = with_unit(readable(t_dead), Unit::Second);
  const double period = 1.0 / ctrl.fs_Hz;
  if (t_dead >= period)
    fail(path, text, "must be below one switching period 1/controller.fs = " + with_unit(readable(period), Unit::Second));
  if (c.parasitics.rectifier == Rectifier::Diode)
    fail(path, text, "applies to the synchronous rectifier only (circuit.parasitics.rectifier = \"diode\" has no dead time)");
  c.parasitics.t_dead_fs_Hz = ctrl.fs_Hz;
}

// Per channel ζ = [p, p', …, p^(k)]: an integrator chain (superdiagonal ones), p = first
// state of each block (DESIGN.md §5, Remark 4). Order 0 is the constant model.
void polynomial_exo_model(int order, Eigen::MatrixXd& A_p, Eigen::MatrixXd& C_p) {
  const Eigen::Index n = order + 1;
  A_p = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  C_p = Eigen::MatrixXd::Zero(2, 2 * n);
  for (Eigen::Index channel = 0; channel < 2; ++channel) {
    for (Eigen::Index i = 0; i + 1 < n; ++i) A_p(channel * n + i, channel * n + i + 1) = 1.0;
    C_p(channel, channel * n) = 1.0;
  }
}

// rows × cols nested arrays of plain numbers; `shape` explains the expected size.
Eigen::MatrixXd matrix_at(const json& j, const std::string& path, Eigen::Index rows,
                          Eigen::Index cols, const std::string& shape) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows)
    fail(path, json_excerpt(j), "must be " + shape + ": an array of " + std::to_string(rows) + " rows");
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index i = 0; i < rows; ++i) {
    const json& row = j[static_cast<std::size_t>(i)];
    const std::string row_path = path + "[" + std::to_string(i) + "]";
    if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
      fail(row_path, json_excerpt(row),
           "must be a row of " + std::to_string(cols) + " numbers (" + shape + ")");
    for (Eigen::Index k = 0; k < cols; ++k)
      m(i, k) = number_at(row[static_cast<std::size_t>(k)],
                          row_path + "[" + std::to_string(k) + "]", Unit::None)
                    .value;
  }
  return m;
}

// A_p, C_p for "general", or the implied matrices (which a resolved config spells out and
// which must then match) for "constant" and "polynomial".
void read_exo_matrices(const Obj& e, EstimatorSettings& s) {
  const json* a = find(e, "A_p");
  const json* c = find(e, "C_p");
  const std::string a_path = join(e.path, "A_p"), c_path = join(e.path, "C_p");
  if (s.model != ExoModelKind::General) {
    polynomial_exo_model(s.order, s.A_p, s.C_p);
    const std::string model = name_of(kExoModelNames, s.model);
    const std::string size = std::to_string(s.A_p.rows());
    const std::string rule = "must equal the matrix implied by " + join(e.path, "model") + " = \"" +
                             model + "\" (use model \"general\" for another exo-model)";
    if (a && matrix_at(*a, a_path, s.A_p.rows(), s.A_p.cols(), size + "\u00d7" + size) != s.A_p)
      fail(a_path, json_excerpt(*a), rule);
    if (c && matrix_at(*c, c_path, 2, s.C_p.cols(), "2\u00d7" + size) != s.C_p)
      fail(c_path, json_excerpt(*c), rule);
    return;
  }
  const std::string a_shape =
      "an m\u00d7m array of rows with 1 \u2264 m \u2264 " + std::to_string(limits::kMaxExoStates);
  if (a == nullptr)
    fail(a_path, "", "required field is missing with model \"general\" (" + a_shape + ")");
  const std::string a_rule = "must be " + a_shape;
  if (!a->is_array() || a->empty() || a->size() > static_cast<std::size_t>(limits::kMaxExoStates))
    fail(a_path, json_excerpt(*a), a_rule);
  const auto m = static_cast<Eigen::Index>(a->size());
  const std::string mm = std::to_string(m);
  s.A_p = matrix_at(*a, a_path, m, m, mm + "\u00d7" + mm);
  if (c == nullptr)
    fail(c_path, "",
         "required field is missing with model \"general\" (a 2\u00d7" + mm + " array)");
  s.C_p = matrix_at(*c, c_path, 2, m, "2\u00d7" + mm + ", m = " + mm + " states as in " + a_path);
}

EstimatorSettings read_estimator(const Obj& root) {
  const Obj e =
      section(root, "estimator", {"model", "order", "A_p", "C_p", "lambda", "gamma", "r"}, true);
  EstimatorSettings s;
  s.model = read_enum(e, "model", kExoModelNames, ExoModelKind::Constant);
  if (s.model == ExoModelKind::Polynomial) {
    s.order = static_cast<int>(
        read_int(e, "order", 1, limits::kMaxPolynomialOrder, defaults::kPolynomialOrder));
  } else if (const json* order = find(e, "order")) {
    fail(join(e.path, "order"), json_excerpt(*order),
         "only allowed with " + join(e.path, "model") + " = \"polynomial\"");
  }
  read_exo_matrices(e, s);
  s.lambda_per_s = read_number(e, "lambda", Unit::PerSecond, kPositive).value;
  s.gamma = read_number(e, "gamma", Unit::None, {1.0, true, kInf, false}, defaults::kEstimatorGamma)
                .value;
  s.r = static_cast<int>(
      read_int(e, "r", 1, limits::kMaxFilterOrder, defaults::kEstimatorFilterOrder));
  return s;
}

LmiSettings read_lmi(const Obj& root) {
  const Obj l = section(root, "lmi", {"objective", "margin"}, false);
  LmiSettings s;
  s.objective = read_enum(l, "objective", kObjectiveNames, LmiObjective::AnalyticCenter);
  s.margin_rel =
      read_number(l, "margin", Unit::None, {0.0, true, 0.5, true}, defaults::kLmiMarginRel).value;
  return s;
}

HysteresisSettings read_hysteresis(const Obj& root, const Circuit& circuit) {
  const Obj h = section(root, "hysteresis", {"grid", "calibration"}, false);
  const Obj g = section(h, "grid", {"vin", "iload"}, false);
  HysteresisSettings s;
  s.grid_vin =
      static_cast<int>(read_int(g, "vin", 2, limits::kMaxGridPoints, defaults::kScheduleGridVin));
  // One point suffices only when the iLoad range is a single value.
  const long long iload_min_points = circuit.iload_A.min == circuit.iload_A.max ? 1 : 2;
  s.grid_iload = static_cast<int>(
      read_int(g, "iload", iload_min_points, limits::kMaxGridPoints, defaults::kScheduleGridIload));
  s.calibration = read_enum(h, "calibration", kCalibrationNames, HysteresisCalibration::Implementation);
  return s;
}

void read_initial_state(const Obj& sim, const Circuit& circuit, SimulationSettings& s) {
  const std::string path = join(sim.path, "initial_state");
  const json* j = find(sim, "initial_state");
  // Power-up default: inductor empty, output capacitor charged to vin through the diode.
  s.has_initial_state = false;
  s.iL0_A = 0.0;
  s.vo0_V = circuit.vin_V.nominal;
  if (j == nullptr || (j->is_string() && *j == "power-up")) return;
  if (!j->is_object())
    fail(path, json_excerpt(*j),
         std::string("must be \"power-up\" or an object {\"iL\", \"vo\"}, not ") + type_name(*j));
  const Obj x = section(sim, "initial_state", {"iL", "vo"}, false);
  s.has_initial_state = true;
  s.iL0_A = read_number(x, "iL", Unit::Ampere, kAnyFinite).value;
  s.vo0_V = read_number(x, "vo", Unit::Volt, kNonNegative).value;
}

SimulationSettings read_simulation(const Obj& root, const Config& cfg) {
  const Obj sim = section(root, "simulation",
                          {"Ts", "controller_period", "event_located", "engine", "h_scheduled",
                           "initial_state", "decimation", "noise"},
                          false);
  const Obj fw = section(root, "firmware", kFirmwareKeys, false);
  SimulationSettings s;
  const double fs = cfg.controller.fs_Hz;
  // One control rate for the firmware and the simulated controller: firmware.f_ctrl, or
  // 1/simulation.controller_period (both given: they must agree), else 1/Ts.
  std::optional<Number> f_ctrl, period;
  if (find(fw, "f_ctrl")) f_ctrl = read_number(fw, "f_ctrl", Unit::Hertz, kPositive);
  if (find(sim, "controller_period")) period = read_number(sim, "controller_period", Unit::Second, kPositive);
  if (f_ctrl && period && std::fabs(period->value * f_ctrl->value - 1.0) > 1e-9)
    fail(period->path, period->text,
         "must equal 1/" + f_ctrl->path + " = " + readable(1.0 / f_ctrl->value) + " s (one control rate)");
  const double Tc = f_ctrl ? 1.0 / f_ctrl->value : (period ? period->value : 0.0);
  // Default Ts: 1/(100 fs) (DESIGN.md §6), shortened to a whole fraction of the control period.
  const double Ts_base = 1.0 / (defaults::kStepsPerSwitchingPeriod * fs);
  const double Ts_default = Tc > 0.0 ? Tc / std::max(1.0, std::ceil(Tc / Ts_base - 1e-9)) : Ts_base;
  const Number Ts = read_number(sim, "Ts", Unit::Second, kPositive, Ts_default);
  // Hysteresis needs at least two steps per switching period to switch at fs.
  const double Ts_max = 1.0 / (2.0 * fs);
  if (Ts.value > Ts_max)
    fail(Ts.path, Ts.text, "must be \u2264 1/(2 controller.fs) = " + readable(Ts_max) + " s");
  s.Ts_s = Ts.value;
  s.controller_period_s = Tc > 0.0 ? Tc : Ts.value;
  const Number& rate_source = f_ctrl ? *f_ctrl : (period ? *period : Ts);
  if (s.controller_period_s < Ts.value * (1.0 - 1e-12))
    fail(rate_source.path, rate_source.text, "the control period must be \u2265 " + Ts.path + " = " + Ts.text);
  const double ratio = s.controller_period_s / Ts.value;
  if (std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio)
    fail(rate_source.path, rate_source.text,
         "the control period " + readable(s.controller_period_s) + " s must be a whole multiple of " + Ts.path +
             " = " + Ts.text);
  const double f_min = min_control_rate_Hz(cfg.circuit, fs);
  if (1.0 / s.controller_period_s < f_min * (1.0 - 1e-12))
    fail(f_ctrl ? f_ctrl->path : std::string("firmware.f_ctrl"),
         f_ctrl ? f_ctrl->text : readable(1.0 / s.controller_period_s) + " Hz (1/" + rate_source.path + ")",
         "must be at least " + readable(f_min) + " Hz: " + std::to_string(limits::kMinSamplesShortestPhase) +
             " control samples in the shortest on- or off-time of the box, min(sigma*min, 1 - sigma*max)/fs = " +
             readable(f_min > 0 ? limits::kMinSamplesShortestPhase / f_min : 0.0) + " s");
  s.sampled_controller = Tc > 0.0;
  s.event_located = read_bool(sim, "event_located", false);
  s.engine = s.event_located ? SimEngine::EventLocated : SimEngine::FixedStep;
  if (find(sim, "engine")) {
    const SimEngine e = read_enum(sim, "engine", kEngineNames, SimEngine::FixedStep);
    if (find(sim, "event_located") && s.event_located != (e != SimEngine::FixedStep))
      fail(join(sim.path, "event_located"), s.event_located ? "true" : "false",
           "contradicts simulation.engine = \"" + name_of(kEngineNames, e) +
               "\" (event_located is true for the engines \"event-located\" and \"exact\", false for "
               "\"fixed-step\"; give one of the two)");
    s.engine = e;
    s.event_located = e != SimEngine::FixedStep;
  }
  s.h_scheduled = read_bool(sim, "h_scheduled", true);
  read_initial_state(sim, cfg.circuit, s);
  s.decimation =
      static_cast<int>(read_int(sim, "decimation", 0, std::numeric_limits<int>::max(), 0));

  const Obj noise = section(sim, "noise", {"power", "highpass", "seen_by", "seed"}, false);
  s.noise.power =
      read_number(noise, "power", Unit::None, kNonNegative, defaults::kNoisePower).value;
  const Number highpass =
      read_number(noise, "highpass", Unit::Hertz, kPositive, defaults::kNoiseHighpass_Hz);
  const double nyquist = 1.0 / (2.0 * Ts.value);
  if (highpass.value >= nyquist)
    fail(
        highpass.path, highpass.text,
        "must be below the Nyquist frequency 1/(2 " + Ts.path + ") = " + readable(nyquist) + " Hz");
  s.noise.highpass_Hz = highpass.value;
  s.noise.seen_by = read_enum(noise, "seen_by", kSeenByNames, NoiseSeenBy::Both);
  s.noise.seed = static_cast<unsigned>(
      read_int(noise, "seed", 0, std::numeric_limits<std::uint32_t>::max(), defaults::kNoiseSeed));
  return s;
}

ValidationSettings read_validation(const Obj& root) {
  const Obj v = section(root, "validation", {"vo_tol", "fs_tol", "vo_tol_noisy", "fs_tol_noisy", "p_tol"}, false);
  ValidationSettings s;
  s.vo_tol_rel =
      read_number(v, "vo_tol", Unit::None, kOpenUnit, defaults::kValidationVoTolRel).value;
  s.fs_tol_rel =
      read_number(v, "fs_tol", Unit::None, kOpenUnit, defaults::kValidationFsTolRel).value;
  s.vo_tol_noisy_rel =
      read_number(v, "vo_tol_noisy", Unit::None, kOpenUnit, defaults::kValidationVoTolRelNoisy).value;
  s.fs_tol_noisy_rel =
      read_number(v, "fs_tol_noisy", Unit::None, kOpenUnit, defaults::kValidationFsTolRelNoisy).value;
  s.p_tol_rel = read_number(v, "p_tol", Unit::None, kOpenUnit, defaults::kValidationPTolRel).value;
  return s;
}

FirmwareSettings read_firmware(const Obj& root, const SimulationSettings& sim) {
  const Obj f = section(root, "firmware", kFirmwareKeys, false);
  FirmwareSettings s;
  // Read and checked with the simulation (one rate); as written when given.
  s.f_ctrl_Hz = find(f, "f_ctrl") ? read_number(f, "f_ctrl", Unit::Hertz, kPositive).value : 1.0 / sim.controller_period_s;
  s.precision = read_enum(f, "precision", kPrecisionNames, Precision::Float);
  // The slow rate: a divider of the control rate, given as the divider or as a rate (both: they agree).
  const bool has_divider = find(f, "slow_divider") != nullptr;
  s.slow_divider = static_cast<int>(read_int(f, "slow_divider", 1, limits::kMaxSlowDivider, defaults::kSlowDivider));
  if (find(f, "f_slow")) {
    const Number f_slow = read_number(f, "f_slow", Unit::Hertz, kPositive);
    const double ratio = s.f_ctrl_Hz / f_slow.value;
    const double whole = std::round(ratio);
    if (!(whole >= 1.0 && whole <= limits::kMaxSlowDivider) || std::fabs(ratio - whole) > 1e-9 * ratio)
      fail(f_slow.path, f_slow.text,
           "must be f_ctrl / N for a whole N from 1 to " + std::to_string(limits::kMaxSlowDivider) + " (f_ctrl = " +
               readable(s.f_ctrl_Hz) + " Hz)");
    if (has_divider && static_cast<int>(whole) != s.slow_divider)
      fail(f_slow.path, f_slow.text,
           "must equal f_ctrl / firmware.slow_divider = " + readable(s.f_ctrl_Hz / s.slow_divider) +
               " Hz (one slow rate)");
    s.slow_divider = static_cast<int>(whole);
  }
  // The split controller is firmware with a sampled comparator; the continuous one is not split.
  if (s.slow_divider > 1 && sim.event_located)
    fail("firmware.slow_divider", std::to_string(s.slow_divider),
         "must be 1 with simulation.event_located = true (the multi-rate controller samples its comparator)");
  s.core = read_enum(f, "core", kCoreNames, Core::CortexM4F);
  if (find(f, "core_clock")) s.core_clock_Hz = read_number(f, "core_clock", Unit::Hertz, kPositive).value;
  s.load_limit = read_number(f, "load_limit", Unit::None, Bounds{0.0, true, 1.0, false}, defaults::kFirmwareLoadLimit).value;
  return s;
}

// The largest steady-state inductor current over the box: iL* at every corner of (vin, iLoad, Ro)
// (model.hpp equilibrium; a corner where vo* is out of reach is skipped, synthesis reports it).
// With parasitic ranges, at every parasitic corner too (losses raise iL*).
double max_steady_inductor_current(const Circuit& c) {
  double worst = 0.0;
  for (const Parasitics& q : parasitic_corners(c)) {
    const Circuit cq = with_parasitics(c, q);
    for (double vin : {c.vin_V.min, c.vin_V.max})
      for (double iload : {c.iload_A.min, c.iload_A.max})
        for (double Ro : {c.Ro_ohm.min, c.Ro_ohm.max}) {
          const double iL = equilibrium(cq, Vector2(vin, iload), Ro)(0);
          if (std::isfinite(iL)) worst = std::max(worst, iL);
        }
  }
  return worst;
}

// measurement.iL / measurement.vo: an ADC channel, both keys required when the channel is given.
AdcChannel read_adc(const Obj& m, std::string_view key, Unit unit, double box_max, const std::string& what) {
  AdcChannel a;
  if (!find(m, key)) return a;
  const Obj ch = section(m, key, {"bits", "full_scale"}, false);
  a.bits = static_cast<int>(read_int(ch, "bits", limits::kMinAdcBits, limits::kMaxAdcBits));
  const Number fs = read_number(ch, "full_scale", unit, kPositive);
  const double need = (1.0 + limits::kAdcHeadroom) * box_max;
  if (fs.value < need)
    fail(fs.path, fs.text,
         "must be \u2265 " + with_unit(readable(need), unit) + ": " + what + " = " + with_unit(readable(box_max), unit) +
             " plus " + readable(100.0 * limits::kAdcHeadroom) + " % headroom (docs/plant.md \"Measurement chain\")");
  a.full_scale = fs.value;
  return a;
}

// The measurement chain (docs/plant.md "Measurement chain"); absent: given = false, today's loop.
// The density noise form replaces simulation.noise.power (its power is then 0).
MeasurementSettings read_measurement(const Obj& root, Config& cfg) {
  MeasurementSettings s;
  if (!find(root, "measurement")) return s;
  const Obj m = section(root, "measurement",
                        {"iL", "vo", "sample_phase", "delay", "comparator_delay", "noise_density_iL",
                         "noise_density_vo", "bandwidth"},
                        false);
  s.given = true;
  const Circuit& c = cfg.circuit;
  s.iL = read_adc(m, "iL", Unit::Ampere, max_steady_inductor_current(c),
                  "the largest steady-state iL* over the box (vin, iload, Ro corners)");
  s.vo = read_adc(m, "vo", Unit::Volt, c.vo_ref_V, "circuit.vo_ref");
  s.sample_phase = read_number(m, "sample_phase", Unit::None, {0.0, false, 1.0, true}, defaults::kSamplePhase).value;
  const double Tc = cfg.simulation.controller_period_s;
  const Number delay = read_number(m, "delay", Unit::Second, kNonNegative, defaults::kDelayPeriods * Tc);
  const double max_delay = limits::kMaxDelayPeriods * Tc;
  if (delay.value > max_delay * (1.0 + 1e-12))
    fail(delay.path, delay.text,
         "must be \u2264 " + std::to_string(limits::kMaxDelayPeriods) + " control periods = " + readable(max_delay) + " s");
  s.delay_s = delay.value;
  const Number cdelay = read_number(m, "comparator_delay", Unit::Second, kNonNegative, 0.0);
  if (cdelay.value > max_delay * (1.0 + 1e-12))
    fail(cdelay.path, cdelay.text,
         "must be \u2264 " + std::to_string(limits::kMaxDelayPeriods) + " control periods = " + readable(max_delay) + " s");
  s.comparator_delay_s = cdelay.value;
  s.noise_density_iL = read_number(m, "noise_density_iL", Unit::None, kNonNegative, 0.0).value;
  s.noise_density_vo = read_number(m, "noise_density_vo", Unit::None, kNonNegative, 0.0).value;
  if (s.noise_density()) {
    s.bandwidth_Hz = read_number(m, "bandwidth", Unit::Hertz, kPositive).value;
    const Obj sim = section(root, "simulation", {"Ts", "controller_period", "event_located", "engine",
                                                 "h_scheduled", "initial_state", "decimation", "noise"}, false);
    const Obj noise = section(sim, "noise", {"power", "highpass", "seen_by", "seed"}, false);
    if (find(noise, "power")) {
      const Number power = read_number(noise, "power", Unit::None, kNonNegative);
      if (power.value > 0.0)
        fail(power.path, power.text,
             "measurement.noise_density_iL / noise_density_vo also give the measurement noise: use one of the two "
             "forms (set simulation.noise.power = 0 or drop the densities)");
    }
    cfg.simulation.noise.power = 0.0;  // the density form replaces the paper's
  } else if (find(m, "bandwidth")) {
    s.bandwidth_Hz = read_number(m, "bandwidth", Unit::Hertz, kPositive).value;
  }
  return s;
}

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    rows.push_back(std::move(row));
  }
  return rows;
}

json range_json(const Range& r) { return {{"nominal", r.nominal}, {"min", r.min}, {"max", r.max}}; }

}  // namespace

double min_control_rate_Hz(const Circuit& c, double fs_Hz) {
  const DutyBounds d = duty_bounds(c);
  const double shortest = std::min(d.sigma_star_min, 1.0 - d.sigma_star_max);
  // vo* out of reach somewhere (a lossy converter): no rate rule here, synthesis reports it (exit 3).
  if (std::isnan(shortest)) return 0.0;
  return shortest > 0.0 ? limits::kMinSamplesShortestPhase * fs_Hz / shortest : HUGE_VAL;
}

Config parse_config(const json& j) {
  if (!j.is_object())
    fail("", json_excerpt(j), std::string("must be a JSON object, not ") + type_name(j));
  check_known_keys(j, "",
                   {"name", "circuit", "controller", "estimator", "lmi", "hysteresis", "simulation",
                    "validation", "firmware", "measurement", "scenarios"});
  const Obj root{j, ""};
  Config cfg;
  cfg.name = read_name(root);
  cfg.circuit = read_circuit(root);
  cfg.controller = read_controller(root);
  check_dead_time(cfg.circuit, cfg.controller);
  cfg.estimator = read_estimator(root);
  cfg.lmi = read_lmi(root);
  cfg.hysteresis = read_hysteresis(root, cfg.circuit);
  cfg.simulation = read_simulation(root, cfg);
  cfg.validation = read_validation(root);
  cfg.firmware = read_firmware(root, cfg.simulation);
  // The estimator's DCM update (docs/plant.md §3) exists in the one-rate controller only.
  if (cfg.firmware.slow_divider > 1 && cfg.circuit.parasitics.rectifier == Rectifier::Diode)
    fail("firmware.slow_divider", std::to_string(cfg.firmware.slow_divider),
         "must be 1 with circuit.parasitics.rectifier = \"diode\" (the multi-rate controller has no estimator "
         "update for discontinuous conduction yet)");
  cfg.measurement = read_measurement(root, cfg);
  cfg.extra = json::object();
  if (const json* scenarios = find(root, "scenarios")) {
    cfg.extra["scenarios"] = *scenarios;
    custom_scenarios(cfg);  // checked now, not first when `simulate` runs one
  }
  return cfg;
}

Config parse_config_text(const std::string& text, const std::string& source) {
  return parse_config(input::parse_json(text, source));
}

Config load_config(const std::string& path) {
  return parse_config_text(input::read_input_file(path, "config file"), path);
}

const char* to_string(SimEngine e) {
  switch (e) {
    case SimEngine::FixedStep: return "fixed-step";
    case SimEngine::EventLocated: return "event-located";
    case SimEngine::Exact: return "exact";
  }
  return "fixed-step";
}

json resolved_config(const Config& cfg) {
  const Circuit& c = cfg.circuit;
  const EstimatorSettings& e = cfg.estimator;
  const SimulationSettings& s = cfg.simulation;
  json estimator = {{"model", name_of(kExoModelNames, e.model)},
                    {"A_p", matrix_json(e.A_p)},
                    {"C_p", matrix_json(e.C_p)},
                    {"lambda", e.lambda_per_s},
                    {"gamma", e.gamma},
                    {"r", e.r}};
  if (e.model == ExoModelKind::Polynomial) estimator["order"] = e.order;
  const json initial_state =
      s.has_initial_state ? json{{"iL", s.iL0_A}, {"vo", s.vo0_V}} : json("power-up");
  json out = {
      {"name", cfg.name},
      {"circuit",
       {{"L", c.L_H},
        {"C", c.C_F},
        {"Ro", range_json(c.Ro_ohm)},
        {"vin", range_json(c.vin_V)},
        {"iload", range_json(c.iload_A)},
        {"vo_ref", c.vo_ref_V}}},
      {"controller", {{"alpha", cfg.controller.alpha_per_s}, {"fs", cfg.controller.fs_Hz}}},
      {"estimator", estimator},
      {"lmi",
       {{"objective", name_of(kObjectiveNames, cfg.lmi.objective)},
        {"margin", cfg.lmi.margin_rel}}},
      {"hysteresis",
       {{"grid", {{"vin", cfg.hysteresis.grid_vin}, {"iload", cfg.hysteresis.grid_iload}}},
        {"calibration", name_of(kCalibrationNames, cfg.hysteresis.calibration)}}},
      {"simulation",
       {{"Ts", s.Ts_s},
        {"controller_period", s.controller_period_s},
        {"event_located", s.event_located},
        {"h_scheduled", s.h_scheduled},
        {"initial_state", initial_state},
        {"decimation", s.decimation},
        {"noise",
         {{"power", s.noise.power},
          {"highpass", s.noise.highpass_Hz},
          {"seen_by", name_of(kSeenByNames, s.noise.seen_by)},
          {"seed", s.noise.seed}}}}},
      {"validation",
       {{"vo_tol", cfg.validation.vo_tol_rel},
        {"fs_tol", cfg.validation.fs_tol_rel},
        {"vo_tol_noisy", cfg.validation.vo_tol_noisy_rel},
        {"fs_tol_noisy", cfg.validation.fs_tol_noisy_rel},
        {"p_tol", cfg.validation.p_tol_rel}}},
      {"firmware",
       {{"f_ctrl", cfg.firmware.f_ctrl_Hz},
        {"precision", name_of(kPrecisionNames, cfg.firmware.precision)},
        {"slow_divider", cfg.firmware.slow_divider},
        {"core", name_of(kCoreNames, cfg.firmware.core)},
        {"load_limit", cfg.firmware.load_limit}}},
  };
  if (cfg.firmware.core_clock_Hz > 0.0) out["firmware"]["core_clock"] = cfg.firmware.core_clock_Hz;
  // Only when given: the resolved config of an ideal converter stays what it was.
  if (!c.parasitics.ideal() || c.parasitic_ranges.any()) {
    const Parasitics& q = c.parasitics;
    const ParasiticRanges& r = c.parasitic_ranges;
    // A range as given (so that the resolved config parses back to the same ranges), else the number.
    auto value = [](double v, const std::optional<Range>& range) { return range ? range_json(*range) : json(v); };
    out["circuit"]["parasitics"] = {{"r_L", value(q.r_L_ohm, r.r_L_ohm)}, {"r_C", value(q.r_C_ohm, r.r_C_ohm)},
                                    {"r_on", value(q.r_on_ohm, r.r_on_ohm)},
                                    {"rectifier", name_of(kRectifierNames, q.rectifier)},
                                    {"v_f", value(q.v_f_V, r.v_f_V)}, {"r_d", value(q.r_d_ohm, r.r_d_ohm)},
                                    {"t_dead", q.t_dead_s}};
  }
  // The engine only when "exact" (the other two follow from event_located): every config without it
  // resolves (and hashes) as before the key existed.
  if (cfg.simulation.engine == SimEngine::Exact) {
    out["simulation"]["engine"] = name_of(kEngineNames, SimEngine::Exact);
    // The continuous controller has no control rate: written (controller_period, f_ctrl), it would
    // read back as a sampled one.
    if (!cfg.simulation.sampled_controller) {
      out["simulation"].erase("controller_period");
      out["firmware"].erase("f_ctrl");
    }
  }
  // Only the ratings given: a config without them resolves to the same bytes as before they existed.
  json ratings = json::object();
  if (c.ratings.vo_max_V > 0.0) ratings["vo_max"] = c.ratings.vo_max_V;
  if (c.ratings.iL_max_A > 0.0) ratings["iL_max"] = c.ratings.iL_max_A;
  if (!ratings.empty()) out["circuit"]["ratings"] = ratings;
  // Only when given: a config without the section resolves (and hashes) as before it existed.
  if (cfg.measurement.given) {
    const MeasurementSettings& m = cfg.measurement;
    json meas = {{"sample_phase", m.sample_phase}, {"delay", m.delay_s}, {"comparator_delay", m.comparator_delay_s}};
    if (m.iL.bits > 0) meas["iL"] = {{"bits", m.iL.bits}, {"full_scale", m.iL.full_scale}};
    if (m.vo.bits > 0) meas["vo"] = {{"bits", m.vo.bits}, {"full_scale", m.vo.full_scale}};
    if (m.noise_density()) {
      meas["noise_density_iL"] = m.noise_density_iL;
      meas["noise_density_vo"] = m.noise_density_vo;
    }
    if (m.bandwidth_Hz > 0.0) meas["bandwidth"] = m.bandwidth_Hz;
    out["measurement"] = meas;
  }
  if (cfg.extra.is_object())
    for (auto it = cfg.extra.begin(); it != cfg.extra.end(); ++it) out[it.key()] = it.value();
  return out;
}

}  // namespace boostdesign
