#include "boostdesign/scenario.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <set>
#include <string>
#include <string_view>

#include "battery.hpp"
#include "json_reader.hpp"
#include "pv.hpp"
#include "units.hpp"

namespace boostdesign {

namespace {

using nlohmann::json;

// Below this the array S3 would need to carry the load grows without bound (W/m²).
constexpr double kMinSizingIrradiance_W_m2 = 50.0;

// A whole field as a finite or infinite double (surrounding blanks allowed), as from_chars reads it.
bool parse_number(const std::string& field, double& out) {
  const auto b = field.find_first_not_of(" \t"), e = field.find_last_not_of(" \t");
  if (b == std::string::npos) return false;
  const char* first = field.data() + b;
  const char* last = field.data() + e + 1;
  const auto res = std::from_chars(first, last, out);
  return res.ec == std::errc() && res.ptr == last;
}

Profile steps(std::initializer_list<std::pair<double, double>> pts) {
  Profile p;
  for (const auto& [t, v] : pts) p.points.push_back({t, v, false});
  return p;
}

Scenario paper_steps(const Circuit& c, const std::string& name, bool estimator) {
  Scenario s;
  s.name = name;
  s.t_end_s = 0.4;
  s.estimator = estimator;
  const Range& v = c.vin_V;
  const Range& i = c.iload_A;
  s.vin = steps({{0.0, v.nominal}, {0.1, v.min}, {0.2, v.max}, {0.3, v.nominal}});
  s.iload = steps({{0.0, i.min}, {0.15, i.max}, {0.25, 0.5 * (i.min + i.max)}, {0.3, i.min}});
  s.events_s = profile_events(s.vin, s.iload, s.t_end_s);
  return s;
}

// The steady operating point right of the MPP where the array delivers power P (V).
double operating_voltage(const PvArray& a, double G, double P) {
  double lo = a.max_power_point(G).v_V, hi = a.open_circuit_voltage(G);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid * a.current(mid, G) > P) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

[[noreturn]] void bad(const std::string& path, const json& v, const std::string& rule) {
  input::fail(path, v.is_null() ? "" : json_excerpt(v), rule);
}

double read_positive(const json& obj, const std::string& key, const std::string& path) {
  const auto it = obj.find(key);
  if (it == obj.end()) bad(path + "." + key, json(nullptr), "required field is missing (a time in s)");
  if (!it->is_number() || !(it->get<double>() > 0.0) || !std::isfinite(it->get<double>()))
    bad(path + "." + key, *it, "must be a positive number (s)");
  return it->get<double>();
}

Profile read_profile(const json& arr, const std::string& path, double t_end, bool positive) {
  if (!arr.is_array() || arr.empty()) bad(path, arr, "must be a non-empty array of {\"t\", \"value\", \"ramp\"}");
  Profile p;
  for (size_t i = 0; i < arr.size(); ++i) {
    const std::string pi = path + "[" + std::to_string(i) + "]";
    const json& e = arr[i];
    if (!e.is_object()) bad(pi, e, "must be an object {\"t\": s, \"value\": number, \"ramp\": bool}");
    input::check_known_keys(e, pi, {"t", "value", "ramp"});
    const auto t = e.find("t");
    const auto v = e.find("value");
    if (t == e.end() || !t->is_number()) bad(pi + ".t", t == e.end() ? json(nullptr) : *t, "must be a number (s)");
    if (v == e.end() || !v->is_number()) bad(pi + ".value", v == e.end() ? json(nullptr) : *v, "must be a number");
    ProfilePoint q;
    q.t_s = t->get<double>();
    q.value = v->get<double>();
    if (const auto r = e.find("ramp"); r != e.end()) {
      if (!r->is_boolean()) bad(pi + ".ramp", *r, "must be true or false");
      q.ramp = r->get<bool>();
    }
    if (i == 0 && q.t_s != 0.0) bad(pi + ".t", *t, "the first point must be at t = 0");
    if (i == 0 && q.ramp) bad(pi + ".ramp", json(true), "the first point cannot be a ramp end");
    if (i > 0 && !(q.t_s > p.points.back().t_s)) bad(pi + ".t", *t, "times must increase strictly");
    if (q.t_s > t_end) bad(pi + ".t", *t, "must not exceed t_end = " + format_number(t_end) + " s");
    if (!std::isfinite(q.value) || (positive && !(q.value > 0.0)))
      bad(pi + ".value", *v, positive ? "must be a positive voltage (V)" : "must be a finite current (A)");
    p.points.push_back(q);
  }
  return p;
}

}  // namespace

double Profile::value(double t) const {
  if (points.empty()) return 0.0;
  double v = points.front().value;
  for (size_t i = 1; i < points.size(); ++i) {
    const ProfilePoint& q = points[i];
    if (t >= q.t_s) {
      v = q.value;
      continue;
    }
    if (q.ramp) {
      const ProfilePoint& a = points[i - 1];
      v = a.value + (q.value - a.value) * (t - a.t_s) / (q.t_s - a.t_s);
    }
    break;
  }
  return v;
}

double IrradianceProfile::value(double t) const {
  if (t_s.empty()) return 0.0;
  if (t <= t_s.front()) return G_W_m2.front();
  for (size_t i = 1; i < t_s.size(); ++i)
    if (t < t_s[i]) return G_W_m2[i - 1] + (G_W_m2[i] - G_W_m2[i - 1]) * (t - t_s[i - 1]) / (t_s[i] - t_s[i - 1]);
  return G_W_m2.back();
}

std::vector<double> profile_events(const Profile& vin, const Profile& iload, double t_end_s) {
  std::set<double> ev;
  for (const Profile* p : {&vin, &iload})
    for (const ProfilePoint& q : p->points)
      if (q.t_s > 0.0 && q.t_s < t_end_s) ev.insert(q.t_s);
  return {ev.begin(), ev.end()};
}

Scenario scenario_s1(const Circuit& c) { return paper_steps(c, "S1", false); }
Scenario scenario_s2(const Circuit& c) { return paper_steps(c, "S2", true); }

IrradianceProfile synthetic_irradiance() {
  // Clear sky at 900–1000 W/m² with two cloud passages (docs/simulator.md); time contracted
  // 1000:1 (0.4 s of simulation ≈ 400 s of weather), so each 20–40 ms edge stands for a
  // 20–40 s cloud edge.
  IrradianceProfile p;
  p.t_s = {0.0, 0.04, 0.07, 0.11, 0.14, 0.21, 0.23, 0.26, 0.29, 0.33, 0.4};
  p.G_W_m2 = {900, 900, 650, 680, 950, 950, 740, 720, 900, 1000, 1000};
  return p;
}

Scenario scenario_s3(const Circuit& c) { return scenario_s3(c, synthetic_irradiance()); }

namespace {

// A header names the two columns: each field starts with a letter ("t,G", "time_s,G_W_m2").
// A line that starts with a digit, a sign or a point is a data line however malformed, so a
// broken first data line ("0,9OO") is reported, not skipped as a header.
bool is_header(const std::string& line, std::size_t comma) {
  if (comma == std::string::npos || line.find(',', comma + 1) != std::string::npos) return false;
  auto starts_with_letter = [](std::string_view field) {
    const auto b = field.find_first_not_of(" \t\"");
    return b != std::string_view::npos &&
           ((field[b] >= 'a' && field[b] <= 'z') || (field[b] >= 'A' && field[b] <= 'Z'));
  };
  const std::string_view v(line);
  return starts_with_letter(v.substr(0, comma)) && starts_with_letter(v.substr(comma + 1));
}

}  // namespace

IrradianceProfile load_irradiance_csv(const std::string& path, double time_scale) {
  if (!(time_scale > 0.0) || !std::isfinite(time_scale))
    throw ConfigError("irradiance time scale", format_number(time_scale), "must be a finite number > 0");
  std::istringstream in(input::read_input_file(path, "irradiance file"));
  IrradianceProfile p;
  std::string line;
  bool header_allowed = true;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    // The line as written, cut like a JSON value so that one message line stays short.
    const std::string shown = line.size() <= 80 ? line : line.substr(0, 77) + "...";
    const std::string where = path + " line " + std::to_string(n) + ": '" + shown + "'";
    const auto comma = line.find(',');
    double t = NAN, G = NAN;
    const bool numeric = comma != std::string::npos && parse_number(line.substr(0, comma), t) &&
                         parse_number(line.substr(comma + 1), G);
    if (!numeric) {
      if (header_allowed && is_header(line, comma)) {
        header_allowed = false;
        continue;
      }
      throw ConfigError("irradiance", where,
                        "each line must be 'time in s,irradiance in W/m²' (two numbers); only the first "
                        "line may be a header, two names starting with a letter");
    }
    header_allowed = false;
    t *= time_scale;
    if (!std::isfinite(t) || t < 0.0) throw ConfigError("irradiance", where, "time must be finite and >= 0 s");
    if (!p.t_s.empty() && !(t > p.t_s.back()))
      throw ConfigError("irradiance", where, "times must be strictly increasing");
    if (!std::isfinite(G) || G < 0.0 || G > 1500.0)
      throw ConfigError("irradiance", where, "irradiance must be within [0, 1500] W/m²");
    p.t_s.push_back(t);
    p.G_W_m2.push_back(G);
  }
  if (p.t_s.empty())
    throw ConfigError("irradiance", path + " (" + std::to_string(n) + " lines)",
                      "holds no data line 'time,irradiance': every line is blank, a comment or the header");
  return p;
}

Scenario scenario_s3(const Circuit& c, const IrradianceProfile& irradiance) {
  if (irradiance.t_s.empty() || irradiance.t_s.size() != irradiance.G_W_m2.size())
    throw ConfigError("irradiance", std::to_string(irradiance.t_s.size()) + " points",
                      "needs at least one (time, irradiance) point");
  Scenario s;
  s.name = "S3";
  IrradianceProfile held = irradiance;
  if (held.t_s.front() > 0.0) {  // the first value holds from t = 0
    held.t_s.insert(held.t_s.begin(), 0.0);
    held.G_W_m2.insert(held.G_W_m2.begin(), held.G_W_m2.front());
  }
  s.t_end_s = 0.4;
  s.estimator = true;
  s.pv_battery = true;
  PvBatterySetup& pv = s.pv;
  pv.irradiance = held;
  pv.battery = tremblay_parameters(pack_300V_50Ah());
  pv.soc0 = 0.5;
  const double G_min = *std::min_element(pv.irradiance.G_W_m2.begin(), pv.irradiance.G_W_m2.end());
  const double G_max = *std::max_element(pv.irradiance.G_W_m2.begin(), pv.irradiance.G_W_m2.end());
  // Sizing: the most modules in series whose open-circuit voltage at G_max stays ≤ vin.max; then
  // strings in parallel so that the MPP power at G_min is ≥ 1.5 × the largest demand, and more
  // if needed to hold the operating point (right of the MPP, where it is stable) at G_min and
  // the largest demand above vin.min: more strings carry the same power nearer to Voc.
  if (G_min < kMinSizingIrradiance_W_m2)
    throw ConfigError("irradiance", format_number(G_min) + " W/m² (minimum of the profile)",
                      "S3 sizes the PV array to carry the load at the profile's lowest irradiance, which must "
                      "be at least " + format_number(kMinSizingIrradiance_W_m2) + " W/m²");
  const PvModuleParams mod = kyocera_kc200gt();
  const PvArray one(mod, 1, 1);
  const int ns = static_cast<int>(std::floor(c.vin_V.max / one.open_circuit_voltage(G_max)));
  const PvArray string(mod, std::max(ns, 1), 1);
  const std::string vin_range = "[" + format_number(c.vin_V.min) + ", " + format_number(c.vin_V.max) + "] V";
  if (ns < 1 || !(string.open_circuit_voltage(G_min) > c.vin_V.min))
    throw ConfigError("circuit.vin", vin_range,
                      "S3 needs a vin range that a string of KC200GT modules can span: its open-circuit voltage "
                      "must stay <= vin.max at " + format_number(G_max) + " W/m² and above vin.min at " + format_number(G_min) + " W/m²");
  Battery full(pv.battery, 1.0);
  const double v_bat_max = full.voltage(-pv.charging.i_cc_A);
  const double p_demand = c.vo_ref_V * c.vo_ref_V / c.Ro_ohm.nominal + pv.charging.i_cc_A * v_bat_max / pv.charging.efficiency;
  int np = static_cast<int>(std::ceil(1.5 * p_demand / string.max_power_point(G_min).p_W));
  const double v_floor = c.vin_V.min + 0.02 * (c.vin_V.max - c.vin_V.min);
  constexpr int kMaxStrings = 4096;
  while (np < kMaxStrings && operating_voltage(PvArray(mod, ns, np), G_min, p_demand) < v_floor) ++np;
  if (np >= kMaxStrings)
    throw ConfigError("circuit.vin", vin_range,
                      "S3 cannot hold the PV voltage above vin.min at " + format_number(G_min) + " W/m² with up to " +
                          std::to_string(kMaxStrings) + " strings of " + std::to_string(ns) + " KC200GT modules");
  pv.array = PvArray(mod, ns, np);
  // Start at the steady state for the initial irradiance (the paper shows no start-up).
  const double G0 = pv.irradiance.value(0.0);
  const double p0 = c.vo_ref_V * c.vo_ref_V / c.Ro_ohm.nominal;
  pv.vin0_V = operating_voltage(pv.array, G0, p0);
  s.has_initial_state = true;
  s.iL0_A = pv.array.current(pv.vin0_V, G0);
  s.vo0_V = c.vo_ref_V;
  s.events_s = {pv.charging.t_start_s, pv.charging.t_start_s + pv.charging.i_cc_A / pv.charging.ramp_A_per_s,
                pv.charging.t_cv_s};
  return s;
}

Scenario time_scaled(const Scenario& s, double f) {
  Scenario o = s;
  o.t_end_s *= f;
  for (double& e : o.events_s) e *= f;
  for (Profile* p : {&o.vin, &o.iload})
    for (ProfilePoint& q : p->points) q.t_s *= f;
  for (double& t : o.pv.irradiance.t_s) t *= f;
  o.pv.charging.t_start_s *= f;
  o.pv.charging.t_cv_s *= f;
  o.pv.charging.ramp_A_per_s /= f;
  return o;
}

std::vector<Scenario> custom_scenarios(const Config& cfg) {
  std::vector<Scenario> out;
  if (!cfg.extra.is_object()) return out;
  const auto it = cfg.extra.find("scenarios");
  if (it == cfg.extra.end()) return out;
  const json& all = *it;
  if (!all.is_object()) bad("scenarios", all, "must be an object NAME -> {t_end, estimator, vin, iload}");
  for (auto e = all.begin(); e != all.end(); ++e) {
    const std::string& name = e.key();
    const std::string path = "scenarios." + name;
    // A built-in name in any case would be shadowed by (or shadow) S1-S3 on a case-insensitive
    // file system and in the user's mind: refused like the exact spelling.
    const bool builtin = name.size() == 2 && (name[0] == 'S' || name[0] == 's') && name[1] >= '1' &&
                         name[1] <= '3';
    if (name.empty() || name.size() > static_cast<std::size_t>(limits::kNameMaxLength) || builtin ||
        !std::all_of(name.begin(), name.end(), [](char ch) {
          return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                 ch == '_' || ch == '-';
        }))
      bad(path, json(name),
          "a scenario name must be 1 to " + std::to_string(limits::kNameMaxLength) +
              " letters, digits, '_' or '-', and not a built-in name (S1, S2, S3 in any case)");
    const json& o = e.value();
    if (!o.is_object()) bad(path, o, "must be an object {t_end, estimator, vin, iload}");
    input::check_known_keys(o, path, {"t_end", "estimator", "vin", "iload"});
    Scenario s;
    s.name = name;
    s.t_end_s = read_positive(o, "t_end", path);
    if (const auto est = o.find("estimator"); est != o.end()) {
      if (!est->is_boolean()) bad(path + ".estimator", *est, "must be true or false");
      s.estimator = est->get<bool>();
    }
    const Circuit& c = cfg.circuit;
    s.vin = o.contains("vin") ? read_profile(o.at("vin"), path + ".vin", s.t_end_s, true)
                              : steps({{0.0, c.vin_V.nominal}});
    s.iload = o.contains("iload") ? read_profile(o.at("iload"), path + ".iload", s.t_end_s, false)
                                  : steps({{0.0, c.iload_A.nominal}});
    s.events_s = profile_events(s.vin, s.iload, s.t_end_s);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::string> scenario_names(const Config& cfg) {
  std::vector<std::string> names = {"S1", "S2", "S3"};
  for (const Scenario& s : custom_scenarios(cfg)) names.push_back(s.name);
  return names;
}

Scenario scenario_by_name(const Config& cfg, const std::string& name) {
  if (name == "S1") return scenario_s1(cfg.circuit);
  if (name == "S2") return scenario_s2(cfg.circuit);
  if (name == "S3") return scenario_s3(cfg.circuit);
  std::string known = "S1, S2, S3";
  for (Scenario& s : custom_scenarios(cfg)) {
    if (s.name == name) return s;
    known += ", " + s.name;
  }
  throw ConfigError("scenario", name, "unknown scenario (known: " + known + ")");
}

}  // namespace boostdesign
