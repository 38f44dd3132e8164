// C code generation (issue 2 "Outputs", issue 4): the parameter header, the controller
// header and the example interrupt handler. See include/boostdesign/codegen.hpp and
// docs/firmware.md for the contract of the emitted code.
#include "boostdesign/codegen.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "boostdesign/model.hpp"
#include "controller.hpp"
#include "units.hpp"

#ifndef BOOSTDESIGN_VERSION
#error "BOOSTDESIGN_VERSION must be defined by the build (CMakeLists.txt)"
#endif

namespace boostdesign {

std::string c_identifier(const std::string& design_name) {
  // Lowercased, so that BD_<ID> macros and bd_<id> symbols share one spelling; the case pattern of
  // a name with capitals is kept as a decimal prefix (bit i: character i was upper case), so that
  // names differing only in case get distinct symbols, macros and include guards. The prefix
  // starts with a digit, which no config name does (a name starts with a letter): no collision
  // with a lowercase name either. "Paper" -> "1_paper", "paper" -> "paper".
  std::string id;
  unsigned long long mask = 0;
  for (std::size_t i = 0; i < design_name.size(); ++i) {
    const unsigned char u = static_cast<unsigned char>(design_name[i]);
    if (std::isupper(u) && i < 64) mask |= 1ULL << i;  // names are at most 32 characters
    id += std::isalnum(u) ? static_cast<char>(std::tolower(u)) : '_';
  }
  if (id.empty()) return "design";
  return mask == 0 ? id : std::to_string(mask) + "_" + id;
}

unsigned long long fnv1a64(const std::string& bytes) {
  unsigned long long hash = 0xcbf29ce484222325ULL;  // FNV-1a 64 offset basis
  for (const char ch : bytes) {
    hash ^= static_cast<unsigned char>(ch);
    hash *= 0x100000001b3ULL;  // FNV 64 prime
  }
  return hash;
}

std::string config_hash(const Design& design) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", fnv1a64(resolved_config(design.config).dump()));
  return std::string("fnv1a64:") + buf;
}

double control_rate_Hz(const Design& design) { return 1.0 / design.realization.period_s; }

double p1_floor_V(const Design& design) { return design.realization.p1_floor_V; }

// ---------------------------------------------------------------------------------------------
// Numbers.

std::string c_real_literal(double value) {
  if (!std::isfinite(value)) throw std::invalid_argument("codegen: non-finite number in the design");
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);  // shortest round-trip
  std::string text(buf, res.ptr);
  // The shortest double text rounds to (float)value except when value sits exactly on a float
  // rounding midpoint; then print more digits until both conversions are exact (the exact
  // decimal expansion of a double is finite, so this terminates).
  for (int digits = 17; static_cast<float>(std::strtod(text.c_str(), nullptr)) != static_cast<float>(value) ||
                        std::strtof(text.c_str(), nullptr) != static_cast<float>(value) ||
                        std::strtod(text.c_str(), nullptr) != value;
       digits += 4) {
    std::vector<char> wide(static_cast<size_t>(digits) + 32);
    std::snprintf(wide.data(), wide.size(), "%.*g", digits, value);
    text = wide.data();
  }
  if (text.find_first_of(".eE") == std::string::npos) text += ".0";
  return text;
}

namespace {

std::string upper(const std::string& s) {
  std::string u;
  for (const char ch : s) u += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return u;
}

// Names of one design's emitted symbols.
struct Names {
  std::string id;      // paper
  std::string p;       // bd_paper
  std::string P;       // BD_PAPER
  std::string lit;     // BD_PAPER_R
  explicit Names(const Design& d)
      : id(c_identifier(d.config.name)), p("bd_" + id), P("BD_" + upper(id)), lit(P + "_LIT") {}
};

// `value` as an emitted literal: BD_<NAME>_LIT(1.25) or -BD_<NAME>_LIT(1.25). Every number must
// also be a valid float literal, whatever the precision emitted: a consumer may build the header
// with BD_REAL = float, and a literal beyond float range (or one that rounds to zero) fails its
// -Werror build (-Woverflow). Refused, never clamped: a clamped table is another design.
std::string lit(const Names& n, double value) {
  if (std::isfinite(value)) {
    const float f = static_cast<float>(value);
    if (std::isinf(f) || (f == 0.0f && value != 0.0)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%.6g is outside the float range (%.6g <= |x| <= %.6g, or 0)", value,
                    0.5 * static_cast<double>(std::numeric_limits<float>::denorm_min()),
                    static_cast<double>(std::numeric_limits<float>::max()));
      throw std::invalid_argument(buf);
    }
  }
  std::string text = c_real_literal(value + 0.0);  // + 0.0: -0.0 is written as 0.0
  std::string sign;
  if (text[0] == '-') {
    sign = "-";
    text.erase(0, 1);
  }
  return sign + n.lit + "(" + text + ")";
}

void check_finite(const Eigen::MatrixXd& M, const char* what) {
  if (!M.allFinite()) throw std::invalid_argument(std::string("codegen: non-finite entry in ") + what);
}

// A uniform grid as (first node, reciprocal step); throws if the nodes are not equally spaced.
struct UniformAxis {
  double first = 0.0;
  double inv_step = 0.0;  // 0 for a single node
  int n = 1;
};
UniformAxis uniform_axis(const std::vector<double>& nodes, const char* what) {
  if (nodes.empty()) throw std::invalid_argument(std::string("codegen: empty h grid axis ") + what);
  UniformAxis a;
  a.n = static_cast<int>(nodes.size());
  a.first = nodes.front();
  if (a.n == 1) return a;
  const double step = (nodes.back() - nodes.front()) / (a.n - 1);
  if (!(step > 0.0)) throw std::invalid_argument(std::string("codegen: h grid not ascending: ") + what);
  const double scale = std::max(std::fabs(nodes.front()), std::fabs(nodes.back()));
  for (int i = 0; i < a.n; ++i)
    if (std::fabs(nodes[static_cast<size_t>(i)] - (a.first + i * step)) > 1e-12 * scale)
      throw std::invalid_argument(std::string("codegen: h grid not uniform: ") + what);
  a.inv_step = (a.n - 1) / (nodes.back() - nodes.front());
  return a;
}

// ---------------------------------------------------------------------------------------------
// Emission helpers. Every table is a flat `static const BD_REAL` array (STYLE.md item 5).

class Emitter {
 public:
  explicit Emitter(const Names& names) : n_(names) {}
  std::ostringstream& out() { return os_; }
  std::string str() const { return os_.str(); }

  void scalar(const std::string& name, double v, const std::string& comment) {
    const std::string text = named(name, [&] { return lit(n_, v); });
    os_ << "/* " << comment << " */\n"
        << "static const BD_REAL " << n_.p << "_" << name << " = " << text << ";\n\n";
  }
  void vector(const std::string& name, const std::string& dim, const std::vector<double>& v,
              const std::string& comment) {
    os_ << "/* " << comment << " */\n"
        << "static const BD_REAL " << n_.p << "_" << name << "[" << dim << "] = {";
    for (size_t i = 0; i < v.size(); ++i) os_ << (i ? ", " : " ") << named(name, [&] { return lit(n_, v[i]); });
    os_ << " };\n\n";
  }
  void matrix(const std::string& name, const std::string& rows, const std::string& cols,
              const Eigen::MatrixXd& M, const std::string& comment) {
    os_ << "/* " << comment << " */\n"
        << "static const BD_REAL " << n_.p << "_" << name << "[" << rows << "][" << cols << "] = {\n";
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      os_ << "    {";
      for (Eigen::Index j = 0; j < M.cols(); ++j)
        os_ << (j ? ", " : " ") << named(name, [&] { return lit(n_, M(i, j)); });
      os_ << " }" << (i + 1 < M.rows() ? "," : "") << "\n";
    }
    os_ << "};\n\n";
  }

 private:
  // A refused number names the emitted table it belongs to.
  template <class F>
  std::string named(const std::string& name, F&& f) {
    try {
      return f();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("codegen: " + n_.p + "_" + name + ": " + e.what());
    }
  }

  const Names& n_;
  std::ostringstream os_;
};

// One term of an emitted linear combination: coefficient value (to skip exact zeros and
// unit factors), the C expression of the coefficient and of the variable.
struct Term {
  double coef;
  std::string coef_expr;
  std::string var;
};

// "a*x + b*y ..." skipping exact zeros; ±1 coefficients multiply nothing. "zero" when empty.
std::string linear_combination(const std::vector<Term>& terms, const std::string& zero) {
  std::string s;
  for (const Term& t : terms) {
    if (t.coef == 0.0) continue;
    std::string piece;
    bool negative = false;
    if (t.coef == 1.0) {
      piece = t.var;
    } else if (t.coef == -1.0) {
      piece = t.var;
      negative = true;
    } else {
      piece = "(" + t.coef_expr + " * " + t.var + ")";  // explicit precedence (MISRA C:2012 12.1)
    }
    if (s.empty())
      s = negative ? "-" + piece : piece;
    else
      s += (negative ? " - " : " + ") + piece;
  }
  return s.empty() ? zero : s;
}

std::string idx(const std::string& table, Eigen::Index i, Eigen::Index j) {
  return table + "[" + std::to_string(i) + "][" + std::to_string(j) + "]";
}

struct Prepared {
  Names names;
  const ControllerRealization* rz = nullptr;  // what is printed (never recomputed here)
  UniformAxis vin_axis, iload_axis;
  double f_ctrl_Hz = 0.0;
  std::string hash;
  explicit Prepared(const Design& d) : names(d) {}
};

Prepared prepare(const Design& d) {
  Prepared pr(d);
  const ControllerRealization& rz = d.realization;
  pr.rz = &rz;
  if (!(d.config.circuit.vin_V.min > 0.0))
    throw std::invalid_argument("codegen: vin.min must be positive (the surface is scaled by p1 > 0)");
  if (!(rz.period_s > 0.0)) throw std::invalid_argument("codegen: the design has no controller realization");
  check_finite(d.P, "P");
  check_finite(rz.PD, "PD");
  check_finite(rz.estimator.H, "est_H");
  check_finite(rz.sampled.Phi_minus_I, "Phi - I");
  for (int sg = 0; sg < 2; ++sg) {
    check_finite(rz.sampled.E_prev[sg], "E_prev");
    check_finite(rz.sampled.E_curr[sg], "E_curr");
  }
  if (rz.sampled.dcm) {
    check_finite(rz.sampled.Phi_minus_I_dcm, "Phi_dcm - I");
    check_finite(rz.sampled.E_prev_dcm, "E_prev_dcm");
    check_finite(rz.sampled.E_curr_dcm, "E_curr_dcm");
  }
  const HysteresisSchedule& s = rz.schedule;
  if (s.h.size() != s.vin_V.size() * s.iload_A.size() || s.h.empty() || s.vo_offset.size() != s.h.size())
    throw std::invalid_argument("codegen: h schedule size does not match its grid");
  pr.vin_axis = uniform_axis(s.vin_V, "vin");
  pr.iload_axis = uniform_axis(s.iload_A, "iload");
  pr.f_ctrl_Hz = 1.0 / rz.period_s;
  pr.hash = config_hash(d);
  return pr;
}

std::string banner_common(const Design& d, const Prepared& pr, const std::string& file,
                          const std::string& what) {
  std::ostringstream os;
  os << "/*\n"
     << " * " << file << ": " << what << " of the boostdesign design \"" << d.config.name << "\".\n"
     << " * Generated by boostdesign " << BOOSTDESIGN_VERSION << " from the resolved config (design.json),\n"
     << " * config hash " << pr.hash << " (FNV-1a 64 of its sorted JSON). Do not edit:\n"
     << " * regenerate with `boostdesign synth`. Same config and tool version => same bytes.\n"
     << " *\n"
     << " * State x = [iL, vo]: inductor current iL (A), output voltage vo (V).\n"
     << " * Parameters p = [vin, iLoad]: input voltage (V), extra load current (A).\n"
     << " * Switch command sigma: 1 = switch on (inductor shorted to ground), 0 = off.\n"
     << " *\n"
     << (!pr.rz->loss.lossy
             ? " * Contract (docs/firmware.md): C99 and C++11 compatible, header-only, no heap, no libm,\n"
               " * no division at run time (every reciprocal is precomputed here).\n"
             : std::string(" * Contract (docs/firmware.md): C99 and C++11 compatible, header-only, no heap. The lossy\n"
                           " * converter's u(p_hat) takes libm's sqrt and one division per step") +
                   "; every other reciprocal\n * is precomputed here.\n")
     << " * Scalar type BD_REAL: float unless the consumer defines BD_REAL and BD_REAL_IS_FLOAT\n"
     << " * (1 for float, 0 for double) before including; literals are written so that they read\n"
     << " * back exactly as the design's doubles (shortest round-trip text), with an f suffix in\n"
     << " * float builds so that nothing is promoted to double.\n";
  // Only with a measurement section: the banner of a design without one stays as it was.
  if (d.config.measurement.given) {
    const MeasurementSettings& m = d.config.measurement;
    const double Tc = d.config.simulation.controller_period_s;
    auto adc = [](const AdcChannel& a, const char* range, const char* unit) {
      return a.bits == 0 ? std::string("not quantized")
                         : std::to_string(a.bits) + "-bit ADC, mid-tread, range " + range + ", fs = " +
                               format_number(a.full_scale) + " " + unit;
    };
    char periods[32];
    std::snprintf(periods, sizeof periods, "%.6g", m.delay_s / Tc);
    os << " *\n"
       << " * Timing assumed (config \"measurement\", docs/plant.md \"Measurement chain\"): every control\n"
       << " * period T = " << format_number(Tc) << " s, iL and vo are sampled together "
       << format_number(m.sample_phase * Tc) << " s (phase " << format_number(m.sample_phase)
       << ") after the period start;\n"
       << " * step() is called with those samples and the sigma it returns drives the switch\n"
       << " * " << format_number(m.delay_s) << " s (" << periods << " T) after the sample (conversion and computation).\n"
       << " * iL: " << adc(m.iL, "[-fs, fs)", "A") << ".\n"
       << " * vo: " << adc(m.vo, "[0, fs)", "V") << ".\n";
    if (m.comparator_delay_s > 0.0)
      os << " * Continuous comparator: the mode changes " << format_number(m.comparator_delay_s)
         << " s after the crossing (comparator and driver).\n";
    os << " * The design's calibration (h, vo_offset) runs its loop through this chain, as validation does.\n";
  }
  os << " */\n";
  return os.str();
}

std::string scalar_type_block(const Names& n, Precision precision) {
  const bool is_float = precision == Precision::Float;
  std::ostringstream os;
  os << "/* Scalar type (generated default: " << (is_float ? "float" : "double") << "). */\n"
     << "#ifndef BD_REAL\n"
     << "#ifdef BD_REAL_IS_FLOAT\n"
     << "#error \"define BD_REAL (float or double) together with BD_REAL_IS_FLOAT\"\n"
     << "#endif\n"
     << "#define BD_REAL " << (is_float ? "float" : "double") << "\n"
     << "#define BD_REAL_IS_FLOAT " << (is_float ? 1 : 0) << "\n"
     << "#endif\n"
     << "#ifndef BD_REAL_IS_FLOAT\n"
     << "#error \"define BD_REAL_IS_FLOAT (1 for float, 0 for double) together with BD_REAL\"\n"
     << "#endif\n"
     << "/* " << n.lit << "(x): a literal of type BD_REAL. */\n"
     << "#if BD_REAL_IS_FLOAT\n"
     << "#define " << n.lit << "(x) x##f\n"
     << "#else\n"
     << "#define " << n.lit << "(x) x\n"
     << "#endif\n"
     << "/* The estimator update uses compensated summation, which value-changing optimisations\n"
     << " * (-ffast-math, -fassociative-math) would remove. */\n"
     << "#ifdef __FAST_MATH__\n"
     << "#error \"boostdesign controllers need IEEE arithmetic: do not compile with -ffast-math\"\n"
     << "#endif\n\n";
  return os.str();
}

}  // namespace

std::string params_header_name(const Design& design) { return design.config.name + "_params.h"; }
std::string controller_header_name(const Design& design) {
  return design.config.name + "_controller.h";
}

std::string params_header(const Design& d, Precision precision) {
  const Prepared pr = prepare(d);
  const Names& n = pr.names;
  const Circuit& c = d.config.circuit;
  const ControllerRealization& rz = *pr.rz;
  const int m = rz.estimator.m, r = rz.estimator.r;
  const int nxi = m + 2 * r;
  Emitter e(n);
  std::ostringstream& os = e.out();
  const std::string guard = n.P + "_PARAMS_H";

  os << banner_common(d, pr, params_header_name(d), "controller parameters");
  os << "/*\n"
     << " * Switching surface (DESIGN.md section 4): s(x) = (x - x*)' P D x, D = A1 - A0; P in units\n"
     << " * 1/A^2, 1/(A V), 1/V^2, so s and the hysteresis half-width h are in 1/s. The controller\n"
     << " * evaluates s through PD = P D: with y = PD x, s = (iL - iL*) y[0] + (vo - vo*) y[1].\n"
     << " * Equilibrium (DESIGN.md section 2) for the corrected reference v_r = vo_ref + vo_offset(p):\n"
     << " * vo* = v_r, iL* = v_r (v_r inv_Ro + p2) / p1. To avoid the division the controller compares\n"
     << " * v s with +-v h, v = max(p1, p1_floor_V) > 0, so the comparison is the one of s with +-h. The\n"
     << " * floor keeps x*(p_hat) finite while the estimate converges (the same rule as boostdesign's\n"
     << " * reference controller, controller.hpp).\n"
     << " * h schedule (DESIGN.md section 4, calibrated: docs/calibration.md): h_table[i][j] and the\n"
     << " * reference correction vo_offset_table[i][j] at (vin_i, iload_j) on the uniform grid\n"
     << " * vin_i = h_vin0 + i / h_inv_dvin, iload_j = h_iload0 + j / h_inv_diload, bilinear\n"
     << " * interpolation, p clamped to the grid box first (constant extrapolation).\n"
     << " * Start-up/stall rule: after stall_samples control periods without a change of the command\n"
     << " * the band is dropped (sigma = 1 if s <= 0, else 0) until the command changes; the count\n"
     << " * starts full, so the first decision has no band.\n"
     << " * Estimator (DESIGN.md section 5, filtered, r = " << r << "), state\n"
     << " *   xi = [zeta_hat (NZ); eta (2); z_2 .. z_r (2 each)],  NXI = NZ + 2 r = " << nxi << ",\n"
     << " * sampled every T = 1 / f_ctrl along the plant's own motion between two samples\n"
     << " * (docs/estimator.md; exact when sigma is held over the period and p is constant):\n"
     << " *   xi[k] = xi[k-1] + est_Phi_minus_I xi[k-1] + est_E_prev<s> x[k-1] + est_E_curr<s> x[k],\n"
     << " * s the command held over the period, p_hat = est_H xi. Computed offline in double from the\n"
     << " * exponential of the joint plant-estimator system (Taylor series with scaling and squaring\n"
     << " * E <- E^2 + 2E, which keeps the small entries of Phi - I relatively exact).\n"
     << " * First sample: xi = est_init_p p_init + est_init_x x (zeta_hat = C_p^+ p_init, z_1 = 0).\n"
     << " */\n"
     << "#ifndef " << guard << "\n#define " << guard << "\n\n";
  os << scalar_type_block(n, precision);

  os << "/* Dimensions. */\n"
     << "#define " << n.P << "_NX 2        /* state [iL, vo] */\n"
     << "#define " << n.P << "_NP 2        /* parameters [vin, iLoad] */\n"
     << "#define " << n.P << "_NZ " << m << "        /* exo-state zeta (estimator.model) */\n"
     << "#define " << n.P << "_R " << r << "         /* first-order estimator filters */\n"
     << "#define " << n.P << "_NXI " << nxi << "       /* estimator state xi = NZ + 2 R */\n"
     << "#define " << n.P << "_N_VIN " << pr.vin_axis.n << "     /* h grid nodes over vin */\n"
     << "#define " << n.P << "_N_ILOAD " << pr.iload_axis.n << "   /* h grid nodes over iLoad */\n"
     << "#if " << n.P << "_NXI != (" << n.P << "_NZ + (2 * " << n.P << "_R))\n"
     << "#error \"inconsistent estimator dimensions\"\n"
     << "#endif\n\n";

  os << "/* ---- Timing ---- */\n\n";
  e.scalar("f_ctrl_Hz", pr.f_ctrl_Hz, "firmware control rate f_ctrl (Hz): call step() once per 1/f_ctrl");
  e.scalar("T_ctrl_s", rz.period_s, "control period T = 1 / f_ctrl (s), the estimator's discretisation step");
  e.scalar("fs_target_Hz", d.fs_target_Hz, "target switching frequency fs (Hz)");

  os << "/* ---- Circuit and operating box ---- */\n\n";
  e.scalar("vo_ref_V", c.vo_ref_V, "output voltage reference vo* (V)");
  e.scalar("vin_nominal_V", c.vin_V.nominal, "nominal input voltage (V), a sensible init() guess");
  e.scalar("iload_nominal_A", c.iload_A.nominal, "nominal extra load current (A), a sensible init() guess");
  e.scalar("vin_min_V", c.vin_V.min, "operating box: vin lower bound (V)");
  e.scalar("vin_max_V", c.vin_V.max, "operating box: vin upper bound (V)");
  e.scalar("iload_min_A", c.iload_A.min, "operating box: iLoad lower bound (A)");
  e.scalar("iload_max_A", c.iload_A.max, "operating box: iLoad upper bound (A)");

  os << "/* ---- Switching surface ---- */\n\n";
  e.matrix("P", n.P + "_NX", n.P + "_NX", d.P,
           "Lyapunov matrix P, 2x2 symmetric, physical units (1/A^2, 1/(A V), 1/V^2), certified by the LMI");
  e.matrix("PD", n.P + "_NX", n.P + "_NX", rz.PD,
           "P D, 2x2: s(x) = (x - x*)' PD x (rows: PD[0] in 1/(A s), PD[1] in 1/(V s))");
  e.scalar("inv_Ro", rz.inv_Ro_per_ohm, "1 / Ro (1/Ohm): iL* = v_r (v_r inv_Ro + p2) / p1");
  e.scalar("p1_floor_V", rz.p1_floor_V,
           "lower bound on p_hat[0] in x*(p_hat) (V): 0.01 vin_min, keeps iL* finite and v > 0");
  if (rz.loss.lossy) {
    os << "/* The lossy converter (docs/plant.md section 2): v = max(u, p1_floor_V) with u = v_r d', d' the\n"
       << " * larger root of a d'^2 - b d' + c = 0, a = v_rect + rho (v_r - r_C p2), b = p1 - r_off Io,\n"
       << " * c = r_on_path Io, Io = v_r inv_Ro + p2 (the duty of the lossy averaged model). */\n";
    e.scalar("loss_v_rect_V", rz.loss.v_rect_V, "rectifier forward voltage in the off mode (V)");
    e.scalar("loss_rho", rz.loss.rho, "Ro / (Ro + r_C)");
    e.scalar("loss_r_C", rz.loss.r_C_ohm, "capacitor ESR (Ohm)");
    e.scalar("loss_r_off", rz.loss.r_off_ohm, "r_rect - r_on + rho r_C (Ohm)");
    const bool dead = rz.loss.dead_fraction != 0.0;
    e.scalar("loss_r_on_path", rz.loss.r_on_path_ohm,
             dead ? "r_L + r_on + 2 t_dead fs (r_d - r_on) (Ohm)" : "r_L + r_on (Ohm)");
    if (dead) {
      e.scalar("loss_v_dead_V", rz.loss.v_dead_V, "2 t_dead fs v_f: the body diodes' mean drop, b = p1 - r_off Io - v_dead (V)");
      e.scalar("loss_dead_fraction", rz.loss.dead_fraction,
               "t_dead fs: the dead time's map p = p_est + [dead_fraction vo + v_dead + r_dead iL, dead_fraction iL]");
      e.scalar("loss_r_dead", rz.loss.r_dead_ohm, "2 t_dead fs (r_d - r_on) (Ohm)");
    }
    e.scalar("loss_inv_rho", 1.0 / rz.loss.rho, "(Ro + r_C) / Ro: the measurement map (docs/plant.md section 3)");
    e.scalar("loss_iload_shift_A", rz.loss.v_rect_V * rz.inv_Ro_per_ohm,
             "v_f / Ro (A): the estimator estimates iLoad - v_f / Ro");
  }
  os << "/* start-up/stall rule: control periods without a command change before the band is dropped */\n"
     << "#define " << n.P << "_STALL_SAMPLES " << rz.stall_samples << "L\n"
     << "/* threshold dither (docs/calibration.md): xorshift32 state at init */\n"
     << "#define " << n.P << "_DITHER_SEED " << controller_defaults::kDitherSeed << "UL\n\n";
  e.scalar("dither_rel", rz.dither_rel,
           "threshold dither amplitude a: each decision compares with h (1 + a (u - 1/2)), u = dither / 2^32");

  os << "/* ---- Hysteresis ---- */\n\n";
  e.scalar("h_nominal", rz.h_nominal, "hysteresis half-width h at the nominal p (1/s)");
  e.scalar("vo_offset_nominal_V", rz.vo_offset_nominal_V, "reference correction at the nominal p (V)");
  {
    Eigen::MatrixXd T(pr.vin_axis.n, pr.iload_axis.n), O(pr.vin_axis.n, pr.iload_axis.n);
    for (int i = 0; i < pr.vin_axis.n; ++i)
      for (int j = 0; j < pr.iload_axis.n; ++j) {
        T(i, j) = rz.schedule.h[static_cast<size_t>(i * pr.iload_axis.n + j)];
        O(i, j) = rz.schedule.vo_offset[static_cast<size_t>(i * pr.iload_axis.n + j)];
      }
    check_finite(T, "h schedule");
    check_finite(O, "vo_offset schedule");
    e.matrix("h_table", n.P + "_N_VIN", n.P + "_N_ILOAD", T,
             "h schedule (1/s): h_table[i][j] = h(vin_i, iload_j), giving fs_target at every node");
    e.matrix("vo_offset_table", n.P + "_N_VIN", n.P + "_N_ILOAD", O,
             "reference correction (V): v_r = vo_ref + vo_offset, giving mean vo = vo_ref at every node");
  }
  e.scalar("h_vin0_V", pr.vin_axis.first, "first vin node of the h grid (V)");
  e.scalar("h_inv_dvin_per_V", pr.vin_axis.inv_step, "reciprocal vin node spacing (1/V; 0 for one node)");
  e.scalar("h_iload0_A", pr.iload_axis.first, "first iLoad node of the h grid (A)");
  e.scalar("h_inv_diload_per_A", pr.iload_axis.inv_step,
           "reciprocal iLoad node spacing (1/A; 0 for one node)");

  os << "/* ---- Estimator (DESIGN.md section 5) ---- */\n\n";
  e.matrix("exo_A_p", n.P + "_NZ", n.P + "_NZ", d.exo.A_p, "exo-system A_p (1/s): zeta' = A_p zeta");
  e.matrix("exo_C_p", n.P + "_NP", n.P + "_NZ", d.exo.C_p, "exo-system output C_p: p = C_p zeta");
  e.matrix("kappa", n.P + "_NZ", n.P + "_NX", d.kappa,
           "estimator gain kappa (NZ x 2): eigenvalues of A_p - kappa G C_p all at -lambda");
  e.matrix("theta", n.P + "_NX", n.P + "_NX", d.theta, "filter gain theta = gamma lambda I2 (1/s)");
  e.matrix("est_Phi_minus_I", n.P + "_NXI", n.P + "_NXI", rz.sampled.Phi_minus_I,
           "expm(F T) - I (NXI x NXI)");
  for (int sg = 0; sg < 2; ++sg) {
    const std::string mode = sg ? "switch on" : "switch off";
    e.matrix("est_E_prev" + std::to_string(sg), n.P + "_NXI", n.P + "_NX", rz.sampled.E_prev[sg],
             "weight of the previous sample x[k-1] (NXI x 2), " + mode + " over the period");
    e.matrix("est_E_curr" + std::to_string(sg), n.P + "_NXI", n.P + "_NX", rz.sampled.E_curr[sg],
             "weight of the new sample x[k] (NXI x 2), " + mode + " over the period");
  }
  if (rz.sampled.dcm) {
    const SampledEstimator& sd = rz.sampled;
    os << "/* Discontinuous conduction (diode rectifier, docs/plant.md section 3): a period held off in which\n"
       << " * iL may reach 0, iL[k-1] < max(fall, 0) + dcm_iL_threshold_A with fall = -(dcm_ramp_iL iL +\n"
       << " * dcm_ramp_z z + dcm_ramp_p1 p_hat[0]) the off-mode fall of iL over one period, is updated with\n"
       << " * the _dcm tables: p1 does not act on the plant while iL = 0, p2 comes from the vC row alone,\n"
       << " * and a change of the sampled iL over the period is not read as a residual. */\n";
    e.matrix("est_Phi_minus_I_dcm", n.P + "_NXI", n.P + "_NXI", sd.Phi_minus_I_dcm,
             "expm(F_dcm T) - I (NXI x NXI), a period with iL = 0");
    e.matrix("est_E_prev_dcm", n.P + "_NXI", n.P + "_NX", sd.E_prev_dcm,
             "weight of the previous sample x[k-1] (NXI x 2), a period with iL = 0");
    e.matrix("est_E_curr_dcm", n.P + "_NXI", n.P + "_NX", sd.E_curr_dcm,
             "weight of the new sample x[k] (NXI x 2), a period with iL = 0");
    e.scalar("dcm_ramp_iL", sd.ramp_iL, "T A_off[0][0]: the off-mode iL change per period per A of iL");
    e.scalar("dcm_ramp_z", sd.ramp_z, "T A_off[0][1] (A/V): per V of z");
    e.scalar("dcm_ramp_p1", sd.ramp_p1, "T / L (A/V): per V of p_hat[0]");
    e.scalar("dcm_iL_threshold_A", sd.dcm_iL_threshold_A, "an iL at or below this counts as 0 (A): 3 sigma of the noise, one ADC step");
  }
  e.matrix("est_H", n.P + "_NP", n.P + "_NXI", rz.estimator.H, "output map: p_hat = est_H xi");
  e.matrix("est_init_p", n.P + "_NXI", n.P + "_NP", rz.estimator.init_p,
           "first-sample state from the guess: xi = est_init_p p_init + est_init_x x");
  e.matrix("est_init_x", n.P + "_NXI", n.P + "_NX", rz.estimator.init_x,
           "first-sample state from the first measurement (eta = -theta x, so z_1 = 0)");

  const SlowPath& sp = rz.slow;
  os << "/* ---- Multi-rate controller (docs/firmware.md \"Multi-rate controller\") ----\n"
     << " * step_fast() every 1/f_ctrl accumulates per block of SLOW_DIVIDER samples j = 1..N (x_0 the\n"
     << " * last sample of the previous block) S_s = sum of x_j over the periods held in mode s and the\n"
     << " * on-time rise R; step_slow() then advances the estimator over the whole block:\n"
     << " *   xi += est_slow_PhiN_minus_I xi + W_all (S_0 + S_1) + W_ends (x_0 - x_N)\n"
     << " *         + W_prev1 (S_1 - R) + W_curr1 S_1,\n"
     << " * with W = mean of Phi^i (i < N) applied to the fast tables: exact for a constant input and at\n"
     << " * a fixed point, Phi^N exact for any N. */\n\n"
     << "#define " << n.P << "_SLOW_DIVIDER " << sp.divider << "L /* fast samples per slow period */\n"
     << "#define " << n.P << "_STALL_BLOCKS " << sp.stall_blocks
     << "L /* slow periods without a switch before the band is dropped */\n\n";
  e.scalar("f_slow_Hz", pr.f_ctrl_Hz / sp.divider, "slow-path rate f_ctrl / SLOW_DIVIDER (Hz)");
  e.matrix("est_slow_PhiN_minus_I", n.P + "_NXI", n.P + "_NXI", sp.PhiN_minus_I, "expm(F N T) - I (NXI x NXI)");
  e.matrix("est_slow_W_all", n.P + "_NXI", n.P + "_NX", sp.W_all, "weight of S_0 + S_1 (NXI x 2)");
  e.matrix("est_slow_W_ends", n.P + "_NXI", n.P + "_NX", sp.W_ends, "weight of x_0 - x_N (NXI x 2)");
  e.matrix("est_slow_W_prev1", n.P + "_NXI", n.P + "_NX", sp.W_prev1, "weight of S_1 - R (NXI x 2)");
  e.matrix("est_slow_W_curr1", n.P + "_NXI", n.P + "_NX", sp.W_curr1, "weight of S_1 (NXI x 2)");

  os << "#endif /* " << guard << " */\n";
  return e.str();
}

std::string controller_header(const Design& d, Precision precision) {
  const Prepared pr = prepare(d);
  const Names& n = pr.names;
  const ControllerRealization& rz = *pr.rz;
  const std::string& p = n.p;
  const std::string R = n.lit;
  const int nxi = static_cast<int>(rz.estimator.F.rows());
  const std::string guard = n.P + "_CONTROLLER_H";
  const bool scheduled = rz.h_scheduled;
  const bool shaping = rz.dither_rel > 0.0;  // timing-error shaping of the sampled comparator
  // The decision delay in whole periods (docs/plant.md "Measurement chain"): the plant's sigma at a
  // sample is the command decided delay samples before the latest, st->applied; without a delay
  // st->sigma itself, and nothing of the delay line is emitted.
  const int delay = decision_delay_periods(d.config);
  const std::string held = delay > 0 ? "st->applied" : "st->sigma";
  const std::string delay_line =
      delay > 0 ? "    /* the decision delay line: the plant takes a command " + std::to_string(delay) +
                      " period(s) after it is decided */\n"
                      "    st->decisions = ((st->decisions << 1) | (unsigned int)st->sigma) & 0x1FFU;\n"
                      "    st->applied = (int)((st->decisions >> " + std::to_string(delay) + ") & 1U);\n"
                : std::string();
  std::ostringstream os;
  (void)precision;  // the scalar type is chosen by the params header this one includes
  // v = max(u, p1_floor_V), u = p_hat[0] for the ideal converter, the lossy u otherwise.
  auto v_expr = [&](const std::string& vin, const std::string& iload, const std::string& v_r,
                    const std::string& target) {
    const std::string floor = p + "_p1_floor_V";
    if (!rz.loss.lossy) return "    " + target + " = (" + vin + " > " + floor + ") ? " + vin + " : " + floor + ";\n";
    return "    " + target + " = " + p + "_equivalent_vin(" + vin + ", " + iload + ", " + v_r + ");\n    " + target +
           " = (" + target + " > " + floor + ") ? " + target + " : " + floor + ";\n";
  };

  os << banner_common(d, pr, controller_header_name(d), "switching controller");
  os << "/*\n"
     << " * API (all functions static inline; the state lives in caller-owned memory):\n"
     << " *   " << p << "_state st;\n"
     << " *   " << p << "_init(&st, vin0, iload0);   guess of p = [vin (V), iLoad (A)]\n"
     << " *   every control period T = 1/f_ctrl (" << p << "_f_ctrl_Hz), with the sampled iL (A), vo (V):\n"
     << " *     sigma = " << p << "_step(&st, iL, vo);   apply sigma (0 or 1) until the next call\n"
     << " *   " << p << "_estimate(&st, &vin_hat, &iload_hat);   the estimate used by the last step\n"
     << " * Timing: the sample is taken at the start of the period and sigma applied at once; the\n"
     << " * estimator assumes sigma is held over the whole period (docs/firmware.md).\n"
     << (delay > 0 ? " * With the decision delay of the banner (" + std::to_string(delay) +
                         " period(s)), sigma reaches the switch that much later: the\n"
                         " * estimator and the measurement map use the command the switch holds, st->applied.\n"
                   : std::string())
     << " * step(), per call (DESIGN.md sections 2, 4, 5):\n"
     << " *   1. complete the estimator update over the period just ended with the new sample:\n"
     << " *      xi += est_E_curr<sigma> x (sigma the command held over that period);\n"
     << " *   2. p_hat = est_H xi (the estimate of p from the samples so far);\n"
     << (scheduled ? " *   3. h and the reference correction vo_offset from h_table and vo_offset_table, bilinear,\n"
                     " *      p_hat clamped to the grid box; v_r = vo_ref + vo_offset;\n"
                   : " *   3. h = h_nominal, v_r = vo_ref + vo_offset_nominal (simulation.h_scheduled = false);\n")
     << " *   4. v = max(p_hat[0], p1_floor_V) > 0; the scaled surface\n"
     << " *      v s(x) = (v iL - v_r (v_r inv_Ro + p_hat[1])) (PD x)[0] + v (vo - v_r) (PD x)[1],\n"
     << " *      i.e. s(x) = (x - x*(p_hat))' P D x without dividing by p_hat[0];\n"
     << " *   5. hysteresis: sigma = 1 if v s <= -v h, sigma = 0 if v s >= +v h, else sigma held; after\n"
     << " *      STALL_SAMPLES periods without a change h = 0 (start-up/stall rule);\n"
     << " *   6. the estimator update's part known now: xi += est_Phi_minus_I xi + est_E_prev<sigma> x.\n"
     << " * Both updates are compensated (Kahan: xi_c keeps the low-order part an increment far below\n"
     << " * the resolution of xi would lose). The first step primes xi from the init() guess and that\n"
     << " * first measurement (xi = est_init_p p_init + est_init_x x). init() sets sigma = 0.\n"
     << " * Multi-rate (docs/firmware.md \"Multi-rate controller\"; SLOW_DIVIDER = " << rz.slow.divider << "):\n"
     << " *   sigma = " << p << "_step_fast(&st, iL, vo);  every 1/f_ctrl, in the ADC interrupt: the decision on\n"
     << " *      v s(x) = x' A x - b' x against +-h with the coefficients of the last slow period, and the\n"
     << " *      block's sums (per mode, and the on-time rise at switches);\n"
     << " *   " << p << "_step_slow(&st);  in a lower-priority task, at least once per slow period: the\n"
     << " *      estimator over the completed block, p_hat, x*(p_hat), h(p_hat) into st->next.\n"
     << " *   No torn update: step_fast takes st->next into use only at a block end, after step_slow set\n"
     << " *   st->published (a compiler barrier orders the tables before the flag), and hands a block over\n"
     << " *   only when step_slow has cleared st->slow_pending; a missed deadline drops a block\n"
     << " *   (st->overruns). step() is " << (rz.slow.divider > 1 ? "step_fast then step_slow" : "the single-rate step above")
     << ", as the simulator validated it.\n"
     << " *   Use either step() or the pair, not both.\n"
     << " * One state per converter; the functions are reentrant across different states.\n"
     << " */\n"
     << "#ifndef " << guard << "\n#define " << guard << "\n\n"
     << "#include <stdint.h>\n"
     << "#include \"" << params_header_name(d) << "\"\n\n"
     << "/* Multi-rate hand-over (docs/firmware.md): a compiler barrier orders the tables before their\n"
     << " * flag (step_fast preempts step_slow on one core, so no hardware barrier is needed). Other\n"
     << " * compilers: define " << n.P << "_BARRIER() before the include. Rarely run parts of step_fast\n"
     << " * are kept out of line so that its common path stays short. */\n"
     << "#ifndef " << n.P << "_BARRIER\n"
     << "#if defined(__GNUC__)\n"
     << "#define " << n.P << "_BARRIER() __asm__ __volatile__(\"\" : : : \"memory\")\n"
     << "#else\n"
     << "#error \"define " << n.P << "_BARRIER() (a compiler memory barrier) for this compiler\"\n"
     << "#endif\n"
     << "#endif\n"
     << "#if defined(__GNUC__)\n"
     << "#define " << n.P << "_RARE static __attribute__((noinline, unused))\n"
     << "#else\n"
     << "#define " << n.P << "_RARE static inline\n"
     << "#endif\n\n";

  os << "/* The fast path's coefficients: v s(x) = x' A x - b' x with A = v sym(PD) and\n"
     << " * b = PD' (v_r (v_r inv_Ro + p_hat[1]), v v_r), compared with +-h (all V/s). */\n"
     << "typedef struct " << p << "_coef {\n"
     << "    BD_REAL a_iL2;   /* v PD[0][0] */\n"
     << "    BD_REAL a_iLvo;  /* v (PD[0][1] + PD[1][0]) */\n"
     << "    BD_REAL a_vo2;   /* v PD[1][1] */\n"
     << "    BD_REAL b_iL;    /* (b)[0] */\n"
     << "    BD_REAL b_vo;    /* (b)[1] */\n"
     << "    BD_REAL h;       /* threshold in use: h_band, 0 while stalled */\n"
     << "    BD_REAL h_band;  /* v h(p_hat) (1 + dither) */\n"
     << "    BD_REAL h_v;     /* v h(p_hat), undithered: the timing-error shaping's reference */\n"
     << "} " << p << "_coef;\n\n"
     << "/* What step_fast accumulates over one block for step_slow (" << params_header_name(d) << "). */\n"
     << "typedef struct " << p << "_block {\n"
     << "    BD_REAL sum[2][" << n.P << "_NX]; /* sum[s]: x at the samples ending a period held in mode s */\n"
     << "    BD_REAL rise[" << n.P << "_NX];   /* -x at each switch on, +x at each switch off */\n"
     << "    BD_REAL x_end[" << n.P << "_NX];  /* the block's last sample */\n"
     << (delay > 0 ? "    int sigma_end;            /* the switch's sigma after x_end */\n"
                   : "    int sigma_end;            /* the command decided at x_end */\n")
     << "    int switched;             /* 1: a switch inside the block */\n"
     << "} " << p << "_block;\n\n";
  os << "/* Controller state. Initialise with " << p << "_init() before the first " << p << "_step(). */\n"
     << "typedef struct " << p << "_state {\n"
     << "    BD_REAL xi[" << n.P << "_NXI];      /* estimator state [zeta_hat; eta; z_2..z_r] (see " << params_header_name(d) << ") */\n"
     << "    BD_REAL xi_c[" << n.P << "_NXI];    /* compensation of xi (Kahan): minus the low-order part lost */\n"
     << "    BD_REAL p_hat[" << n.P << "_NP];    /* estimate used by the last step: [vin (V), iLoad (A)] */\n"
     << "    BD_REAL p_init[" << n.P << "_NP];   /* init() guess [vin (V), iLoad (A)], primes xi at the first step */\n"
     << "    BD_REAL vin_used;          /* max(p_hat[0], p1_floor_V) at the last step (V) */\n"
     << "    BD_REAL s_scaled;          /* vin_used * s(x) at the last step (V/s) */\n"
     << "    BD_REAL h;                 /* hysteresis half-width h(p_hat) at the last step (1/s) */\n"
     << "    BD_REAL h_scaled;          /* the threshold of the last decision, v h (1 + dither), 0 when stalled (V/s) */\n"
     << "    long since_switch;         /* control periods since the command last changed (saturates) */\n"
     << "    uint32_t dither;           /* xorshift32 state of the threshold dither */\n"
     << "    BD_REAL center;            /* band centre c of the timing-error shaping (V/s) */\n"
     << "    BD_REAL mean_error_up;     /* half the last off-switch's overshoot past c + v h (V/s) */\n"
     << "    BD_REAL mean_error_down;   /* half the last on-switch's overshoot past c - v h (V/s) */\n"
     << "    int sigma;                 /* switch command held by the hysteresis: 1 on, 0 off */\n"
     << (delay > 0 ? "    unsigned int decisions;    /* bit i: the command decided i samples ago */\n"
                     "    int applied;               /* the switch's sigma over the coming period */\n"
                   : "")
     << "    int primed;                /* 0 until the first step has initialised xi */\n"
     << (rz.sampled.dcm ? "    int dcm;                   /* 1: the period in progress counts as DCM (iL = 0) */\n" : "")
     << "    /* multi-rate controller (step_fast / step_slow) */\n"
     << "    " << p << "_coef live;          /* read by step_fast */\n"
     << "    " << p << "_coef next;          /* written by step_slow, taken into use at the next block end */\n"
     << "    " << p << "_block acc;          /* accumulated by step_fast */\n"
     << "    " << p << "_block done;         /* the completed block step_slow reads */\n"
     << "    BD_REAL x_first[" << n.P << "_NX];  /* the last sample of the block before done */\n"
     << "    long count;                /* fast samples left in the open block */\n"
     << "    long idle_blocks;          /* slow periods without a switch (saturates at STALL_BLOCKS) */\n"
     << "    unsigned long overruns;    /* blocks dropped because step_slow had not finished the last */\n"
     << "    uint32_t dither_slow;      /* xorshift32 state of the slow path's threshold dither */\n"
     << "    BD_REAL thr_lo;            /* switch on at s_scaled <= thr_lo = center - live.h (V/s) */\n"
     << "    BD_REAL thr_hi;            /* switch off at s_scaled >= thr_hi = center + live.h (V/s) */\n"
     << "    int sigma_first;           /* the command decided at x_first */\n"
     << "    volatile int slow_pending; /* set by step_fast at a block end, cleared by step_slow when done */\n"
     << "    volatile int published;    /* set by step_slow, cleared when step_fast takes next into use */\n"
     << "} " << p << "_state;\n\n";

  os << "static inline BD_REAL " << p << "_clamp(BD_REAL v, BD_REAL lo, BD_REAL hi)\n"
     << "{\n"
     << "    return (v < lo) ? lo : ((v > hi) ? hi : v);\n"
     << "}\n\n";
  if (rz.loss.lossy)
    os << "#include <math.h>\n#if BD_REAL_IS_FLOAT\n#define " << n.P << "_SQRT sqrtf\n#else\n#define " << n.P
       << "_SQRT sqrt\n#endif\n"
       << "/* u(p_hat, v_r): the equivalent input voltage of the lossy converter (params header). Beyond\n"
       << " * the maximum gain (no real root) the duty of the maximum gain, d' = b / (2 a). */\n"
       << "static inline BD_REAL " << p << "_equivalent_vin(BD_REAL vin_hat, BD_REAL iload_hat, BD_REAL v_r)\n"
       << "{\n"
       << "    BD_REAL io = (v_r * " << p << "_inv_Ro) + iload_hat;\n"
       << "    BD_REAL a = " << p << "_loss_v_rect_V + (" << p << "_loss_rho * (v_r - (" << p << "_loss_r_C * iload_hat)));\n"
       << "    BD_REAL b = vin_hat - (" << p << "_loss_r_off * io)"
       << (rz.loss.dead_fraction != 0.0 ? " - " + p + "_loss_v_dead_V" : std::string()) << ";\n"
       << "    BD_REAL disc = (b * b) - ((" << R << "(4.0) * a) * (" << p << "_loss_r_on_path * io));\n"
       << "    if (!(a > " << R << "(0.0))) return vin_hat;\n"
       << "    return (v_r * (b + ((disc > " << R << "(0.0)) ? " << n.P << "_SQRT" << "(disc) : " << R << "(0.0)))) / (" << R << "(2.0) * a);\n"
       << "}\n\n";

  // h and vo_offset lookup, specialised at generation time to the grid shape (one node on an
  // axis: no interpolation along it).
  os << "/* h(p) from " << p << "_h_table and the reference correction from " << p << "_vo_offset_table:\n"
     << " * bilinear on the uniform grid, p clamped to the grid box. */\n"
     << "static inline BD_REAL " << p << "_h_lookup(BD_REAL vin, BD_REAL iload, BD_REAL *vo_offset)\n"
     << "{\n";
  const bool interp_vin = pr.vin_axis.n > 1, interp_iload = pr.iload_axis.n > 1;
  // Declarations first, then the cell location per axis: u = (clamp(v) - v0) / dv as a
  // product with the precomputed reciprocal, clamped to [0, n-1], cell i = (int)u ≤ n-2.
  if (interp_vin) os << "    BD_REAL t;\n    int i;\n";
  if (interp_iload) os << "    BD_REAL w;\n    int j;\n";
  if (interp_vin && interp_iload) os << "    BD_REAL a0;\n    BD_REAL a1;\n";
  auto axis_code = [&](const std::string& var, const std::string& lo, const std::string& hi,
                       const std::string& first, const std::string& inv, const std::string& count,
                       int n_nodes, const std::string& u, const std::string& i) {
    os << "    " << u << " = (" << p << "_clamp(" << var << ", " << p << "_" << lo << ", " << p << "_" << hi
       << ") - " << p << "_" << first << ") * " << p << "_" << inv << ";\n"
       << "    " << u << " = " << p << "_clamp(" << u << ", " << R << "(0.0), " << lit(n, n_nodes - 1.0)
       << "); /* [0, " << count << " - 1] */\n"
       << "    " << i << " = (int)" << u << ";\n"
       << "    if (" << i << " > (" << count << " - 2)) {\n"
       << "        " << i << " = " << count << " - 2;\n"
       << "    }\n"
       << "    " << u << " -= (BD_REAL)" << i << ";\n";
  };
  if (interp_vin)
    axis_code("vin", "vin_min_V", "vin_max_V", "h_vin0_V", "h_inv_dvin_per_V", n.P + "_N_VIN", pr.vin_axis.n, "t", "i");
  else
    os << "    (void)vin;\n";
  if (interp_iload)
    axis_code("iload", "iload_min_A", "iload_max_A", "h_iload0_A", "h_inv_diload_per_A", n.P + "_N_ILOAD",
              pr.iload_axis.n, "w", "j");
  else
    os << "    (void)iload;\n";
  auto interpolate = [&](const std::string& tab) {
    if (interp_vin && interp_iload)
      return "a0 = " + tab + "[i][j] + (w * (" + tab + "[i][j + 1] - " + tab + "[i][j]));\n" +
             "    a1 = " + tab + "[i + 1][j] + (w * (" + tab + "[i + 1][j + 1] - " + tab + "[i + 1][j]));\n" +
             "    RESULT a0 + (t * (a1 - a0));\n";
    if (interp_vin) return "RESULT " + tab + "[i][0] + (t * (" + tab + "[i + 1][0] - " + tab + "[i][0]));\n";
    if (interp_iload) return "RESULT " + tab + "[0][j] + (w * (" + tab + "[0][j + 1] - " + tab + "[0][j]));\n";
    return "RESULT " + tab + "[0][0];\n";
  };
  auto with_result = [](std::string code, const std::string& result) {
    const std::string key = "RESULT ";
    const size_t at = code.find(key);
    return code.replace(at, key.size(), result);
  };
  os << "    " << with_result(interpolate(p + "_vo_offset_table"), "*vo_offset = ")
     << "    " << with_result(interpolate(p + "_h_table"), "return ");
  os << "}\n\n";

  auto h_expr = [&](const std::string& vin, const std::string& iload, const std::string& offset) {
    return scheduled ? p + "_h_lookup(" + vin + ", " + iload + ", " + offset + ")" : p + "_h_nominal";
  };
  const std::string C = "st->next.";
  os << "/* Multi-rate controller (docs/firmware.md \"Multi-rate controller\"): x*(p_hat), h(p_hat), the\n"
     << " * threshold dither and the stall rule as the fast path's coefficients, into st->next. */\n"
     << "static inline void " << p << "_publish(" << p << "_state *st, BD_REAL vin_hat, BD_REAL iload_hat)\n"
     << "{\n"
     << "    BD_REAL vo_offset = " << p << "_vo_offset_nominal_V;\n"
     << "    BD_REAL h;      /* h(p_hat) (1/s) */\n"
     << "    BD_REAL v_r;    /* corrected reference (V) */\n"
     << "    BD_REAL v;      /* max(p_hat[0], p1_floor_V) (V) */\n"
     << "    BD_REAL iL_num; /* v iL* (V A) */\n"
     << "    BD_REAL vrp;    /* v v_r (V^2) */\n"
     << "    BD_REAL h_band; /* v h (1 + dither) (V/s) */\n"
     << "    h = " << h_expr("vin_hat", "iload_hat", "&vo_offset") << ";\n"
     << "    v_r = " << p << "_vo_ref_V + vo_offset;\n"
     << v_expr("vin_hat", "iload_hat", "v_r", "v")
     << "    iL_num = v_r * ((v_r * " << p << "_inv_Ro) + iload_hat);\n"
     << "    vrp = v_r * v;\n"
     << "    st->dither_slow ^= st->dither_slow << 13; /* xorshift32, one word per slow period */\n"
     << "    st->dither_slow ^= st->dither_slow >> 17;\n"
     << "    st->dither_slow ^= st->dither_slow << 5;\n"
     << "    h_band = (h * (" << R << "(1.0) + (" << p << "_dither_rel * (((BD_REAL)st->dither_slow * "
     << lit(n, 0x1p-32) << ") - " << R << "(0.5))))) * v;\n"
     << "    " << C << "a_iL2 = v * " << p << "_PD[0][0];\n"
     << "    " << C << "a_iLvo = v * (" << p << "_PD[0][1] + " << p << "_PD[1][0]);\n"
     << "    " << C << "a_vo2 = v * " << p << "_PD[1][1];\n"
     << "    " << C << "b_iL = (iL_num * " << p << "_PD[0][0]) + (vrp * " << p << "_PD[1][0]);\n"
     << "    " << C << "b_vo = (iL_num * " << p << "_PD[0][1]) + (vrp * " << p << "_PD[1][1]);\n"
     << "    " << C << "h_band = h_band;\n"
     << "    " << C << "h_v = h * v;\n"
     << "    " << C << "h = (st->idle_blocks >= " << n.P << "_STALL_BLOCKS) ? " << R << "(0.0) : h_band;\n"
     << "    st->p_hat[0] = vin_hat;\n"
     << "    st->p_hat[1] = iload_hat;\n"
     << "    st->vin_used = v;\n"
     << "    st->h = h;\n"
     << "}\n\n";
  os << "/* An empty block. */\n"
     << "static inline void " << p << "_block_clear(" << p << "_block *b)\n"
     << "{\n"
     << "    int j;\n"
     << "    for (j = 0; j < " << n.P << "_NX; ++j) {\n"
     << "        b->sum[0][j] = " << R << "(0.0);\n"
     << "        b->sum[1][j] = " << R << "(0.0);\n"
     << "        b->rise[j] = " << R << "(0.0);\n"
     << "        b->x_end[j] = " << R << "(0.0);\n"
     << "    }\n"
     << "    b->sigma_end = 0;\n"
     << "    b->switched = 0;\n"
     << "}\n\n";
  os << "/* step_fast at a switch (two a switching period: out of the common path): the on-time rise\n"
     << " * of the block and the band back at once (start-up/stall rule). */\n"
     << n.P << "_RARE void " << p << "_on_switch(" << p << "_state *st, BD_REAL iL_meas, BD_REAL vo_meas, BD_REAL s_scaled)\n"
     << "{\n";
  // The on-time rise follows the switch's sigma: here without a delay, in step_fast with one.
  auto rise_code = [&](const std::string& in, const std::string& vo) {
    return in + "if (" + held + " != 0) {\n" + in + "    st->acc.rise[0] -= iL_meas;\n" + in + "    st->acc.rise[1] -= " +
           vo + ";\n" + in + "} else {\n" + in + "    st->acc.rise[0] += iL_meas;\n" + in + "    st->acc.rise[1] += " + vo +
           ";\n" + in + "}\n";
  };
  if (delay == 0) os << rise_code("    ", "vo_meas");
  else os << "    (void)iL_meas;\n    (void)vo_meas;\n";
  os << "    st->acc.switched = 1;\n"
     << "    st->live.h = st->live.h_band;\n";
  if (!shaping) os << "    (void)s_scaled;\n";
  if (shaping)
    os << "    /* timing-error shaping (docs/calibration.md section 5), on the undithered threshold */\n"
       << "    if (st->sigma == 0) {\n"
       << "        st->mean_error_up = " << R << "(0.5) * (s_scaled - (st->center + st->live.h_v));\n"
       << "    } else {\n"
       << "        st->mean_error_down = " << R << "(0.5) * (s_scaled - (st->center - st->live.h_v));\n"
       << "    }\n"
       << "    st->center = -(st->mean_error_up + st->mean_error_down);\n";
  os << "    st->thr_lo = st->center - st->live.h;\n"
     << "    st->thr_hi = st->center + st->live.h;\n"
     << "}\n\n";
  os << "/* step_fast at a block end (once every SLOW_DIVIDER samples): takes the slow path's last result\n"
     << " * into use and hands the block over to it. If step_slow has not finished the previous block\n"
     << " * (a missed deadline) this block is dropped and counted in st->overruns. */\n"
     << n.P << "_RARE void " << p << "_block_end(" << p << "_state *st, BD_REAL iL_meas, BD_REAL vo_meas)\n"
     << "{\n"
     << "    st->count = " << n.P << "_SLOW_DIVIDER;\n"
     << "    if (st->slow_pending != 0) {\n"
     << "        st->overruns += 1UL;\n"
     << "    } else {\n"
     << "        if (st->published != 0) {\n"
     << "            " << n.P << "_BARRIER(); /* next is complete before it is read */\n"
     << "            st->live = st->next;\n"
     << "            if (st->acc.switched != 0) {\n"
     << "                st->live.h = st->live.h_band; /* the loop is running: no stall on old news */\n"
     << "            }\n"
     << "            st->thr_lo = st->center - st->live.h;\n"
     << "            st->thr_hi = st->center + st->live.h;\n"
     << "            st->published = 0;\n"
     << "        }\n"
     << "        st->done = st->acc;\n"
     << "        st->done.x_end[0] = iL_meas;\n"
     << "        st->done.x_end[1] = vo_meas;\n"
     << "        st->done.sigma_end = " << held << ";\n"
     << "        " << n.P << "_BARRIER(); /* done is complete before the slow path may read it */\n"
     << "        st->slow_pending = 1;\n"
     << "    }\n"
     << "    " << p << "_block_clear(&st->acc);\n"
     << "}\n\n";
  os << "/* Starts the controller from a guess of p = [vin0 (V), iload0 (A)], switch off. */\n"
     << "static inline void " << p << "_init(" << p << "_state *st, BD_REAL vin0, BD_REAL iload0)\n"
     << "{\n"
     << "    int k;\n"
     << "    BD_REAL vo_offset = " << p << "_vo_offset_nominal_V;\n"
     << "    for (k = 0; k < " << n.P << "_NXI; ++k) {\n"
     << "        st->xi[k] = " << R << "(0.0);\n"
     << "        st->xi_c[k] = " << R << "(0.0);\n"
     << "    }\n"
     << "    st->p_init[0] = vin0;\n"
     << "    st->p_init[1] = iload0;\n"
     << "    st->p_hat[0] = vin0;\n"
     << "    st->p_hat[1] = iload0;\n"
     << (rz.loss.lossy ? "" : "    st->vin_used = (vin0 > " + p + "_p1_floor_V) ? vin0 : " + p + "_p1_floor_V;\n")
     << "    st->s_scaled = " << R << "(0.0);\n"
     << "    st->h = " << h_expr("vin0", "iload0", "&vo_offset") << ";\n"
     << (rz.loss.lossy ? v_expr("vin0", "iload0", "(" + p + "_vo_ref_V + vo_offset)", "st->vin_used") : "")
     << "    st->h_scaled = st->h * st->vin_used;\n"
     << "    (void)vo_offset;\n"
     << "    st->since_switch = " << n.P << "_STALL_SAMPLES;\n"
     << "    st->dither = " << n.P << "_DITHER_SEED;\n"
     << "    st->center = " << R << "(0.0);\n"
     << "    st->mean_error_up = " << R << "(0.0);\n"
     << "    st->mean_error_down = " << R << "(0.0);\n"
     << "    st->sigma = 0;\n"
     << (delay > 0 ? "    st->decisions = 0U;\n    st->applied = 0;\n" : "")
     << "    st->primed = 0;\n"
     << (rz.sampled.dcm ? "    st->dcm = 0;\n" : "")
     << "    /* multi-rate: the first sample ends a block of its own and primes xi */\n"
     << "    " << p << "_block_clear(&st->acc);\n"
     << "    " << p << "_block_clear(&st->done);\n"
     << "    st->x_first[0] = " << R << "(0.0);\n"
     << "    st->x_first[1] = " << R << "(0.0);\n"
     << "    st->count = 1L;\n"
     << "    st->idle_blocks = " << n.P << "_STALL_BLOCKS; /* full: no band until the first switch */\n"
     << "    st->overruns = 0UL;\n"
     << "    st->dither_slow = " << n.P << "_DITHER_SEED;\n"
     << "    st->sigma_first = 0;\n"
     << "    st->slow_pending = 0;\n"
     << "    " << p << "_publish(st, vin0, iload0);\n"
     << "    st->live = st->next;\n"
     << "    st->thr_lo = -st->live.h;\n"
     << "    st->thr_hi = st->live.h;\n"
     << "    st->published = 0;\n"
     << "}\n\n";

  // The measurement map (docs/plant.md section 3, as SwitchingController::step): the comparator on
  // vC, the estimator on z = (vo + v_f)/rho - r_C iD, p_hat[1] shifted back by v_f / Ro.
  const bool esr = rz.loss.r_C_ohm != 0.0;
  const bool load_shift = rz.loss.v_rect_V != 0.0;
  const bool measurement_map = esr || load_shift;
  // The dead time's map (docs/plant.md §3), after the estimate as the controller's correct_dead_time.
  const bool dead_map = rz.loss.lossy && rz.loss.dead_fraction != 0.0;
  auto dead_map_text = [&](const std::string& indent, const std::string& iL, const std::string& vo) {
    return indent + "vin_hat = vin_hat + (((" + p + "_loss_dead_fraction * " + vo + ") + " + p + "_loss_v_dead_V) + (" +
           p + "_loss_r_dead * " + iL + "));\n" + indent + "iload_hat = iload_hat + (" + p +
           "_loss_dead_fraction * " + iL + ");\n";
  };
  const std::vector<std::string> x_vars = {"iL_meas", measurement_map ? "vo_est" : "vo_meas"};
  const std::vector<std::string> pinit_vars = {
      "st->p_init[0]", load_shift ? "(st->p_init[1] - " + p + "_loss_iload_shift_A)" : "st->p_init[1]"};
  auto map_measurement = [&](const std::string& indent) {
    if (!measurement_map) return std::string();
    const std::string iD = "((" + held + " == 0) ? iL_meas : " + R + "(0.0))";
    std::string out = indent + "/* 0. measurement map: the estimator's z, the capacitor voltage behind vo (ESR) */\n" +
                      indent + "vo_est = ((vo_meas + " + p + "_loss_v_rect_V) * " + p + "_loss_inv_rho) - (" + p +
                      "_loss_r_C * " + iD + ");\n";
    if (esr)
      out += indent + "vo_meas = (vo_meas * " + p + "_loss_inv_rho) - (" + p + "_loss_r_C * (" + iD +
             " - st->p_hat[1]));\n";
    return out;
  };
  auto xi_var = [](Eigen::Index k) { return "st->xi[" + std::to_string(k) + "]"; };
  const SampledEstimator& sd = rz.sampled;
  const EstimatorRealization& est = rz.estimator;

  // The compensated addition xi += d (Kahan): at firmware rates an increment is ~λT ≈ 2e-4 of the
  // estimation error, far below the float resolution of ζ̂ (~350 V: ulp 3e-5 V), so plain xi += d
  // would drop it and leave a dead zone of tenths of a volt. The compensation keeps the lost
  // low-order part and feeds it into the next increment (needs IEEE arithmetic: the params header
  // refuses -ffast-math).
  auto compensated_add = [&](const std::string& indent) {
    for (int k = 0; k < nxi; ++k) {
      const std::string x = xi_var(k), c = "st->xi_c[" + std::to_string(k) + "]";
      os << indent << "y = d" << k << " - " << c << ";\n"
         << indent << "sum = " << x << " + y;\n"
         << indent << c << " = (sum - " << x << ") - y;\n"
         << indent << x << " = sum;\n";
    }
  };
  // d_k = Σ_j E<σ>[k][j] x_j with E selected at run time: keep a term if either mode has it.
  auto mode_terms = [&](int k, const Eigen::MatrixXd (&E)[2], std::vector<Term>& t) {
    for (int j = 0; j < 2; ++j) {
      const bool any = E[0](k, j) != 0.0 || E[1](k, j) != 0.0;
      t.push_back({any ? 2.0 : 0.0, "e[" + std::to_string(k) + "][" + std::to_string(j) + "]",
                   x_vars[static_cast<size_t>(j)]});
    }
  };

  const std::streampos single_rate_begin = os.tellp();
  if (sd.dcm) {
    os << "/* 1 if the coming period, held off from sample (iL, z) with p_hat[0] = vin_hat, counts as DCM\n"
       << " * (params header, \"Discontinuous conduction\"): iL may reach 0 within it. */\n"
       << "static inline int " << p << "_dcm_period(BD_REAL iL, BD_REAL z, BD_REAL vin_hat)\n"
       << "{\n"
       << "    BD_REAL fall = -(((" << p << "_dcm_ramp_iL * iL) + (" << p << "_dcm_ramp_z * z)) + (" << p
       << "_dcm_ramp_p1 * vin_hat)); /* the off-mode fall of iL over one period (A) */\n"
       << "    fall = (fall > " << R << "(0.0)) ? fall : " << R << "(0.0);\n"
       << "    return (iL < (fall + " << p << "_dcm_iL_threshold_A)) ? 1 : 0;\n"
       << "}\n\n"
       << "/* The estimator update of a DCM period with the _dcm tables (out of the common path): prev = 1\n"
       << " * the part known at the period start (with xi), prev = 0 the part of the new sample.\n"
       << " * Compensated as in step(). */\n"
       << n.P << "_RARE void " << p << "_dcm_update(" << p << "_state *st, BD_REAL x0, BD_REAL x1, int prev)\n"
       << "{\n"
       << "    BD_REAL d[" << n.P << "_NXI];\n"
       << "    BD_REAL y;\n"
       << "    BD_REAL sum;\n"
       << "    int k;\n"
       << "    int l;\n"
       << "    for (k = 0; k < " << n.P << "_NXI; ++k) {\n"
       << "        if (prev != 0) {\n"
       << "            d[k] = (" << p << "_est_E_prev_dcm[k][0] * x0) + (" << p << "_est_E_prev_dcm[k][1] * x1);\n"
       << "            for (l = 0; l < " << n.P << "_NXI; ++l) {\n"
       << "                d[k] += " << p << "_est_Phi_minus_I_dcm[k][l] * st->xi[l];\n"
       << "            }\n"
       << "        } else {\n"
       << "            d[k] = (" << p << "_est_E_curr_dcm[k][0] * x0) + (" << p << "_est_E_curr_dcm[k][1] * x1);\n"
       << "        }\n"
       << "    }\n"
       << "    for (k = 0; k < " << n.P << "_NXI; ++k) {\n"
       << "        y = d[k] - st->xi_c[k];\n"
       << "        sum = st->xi[k] + y;\n"
       << "        st->xi_c[k] = (sum - st->xi[k]) - y;\n"
       << "        st->xi[k] = sum;\n"
       << "    }\n"
       << "}\n\n";
  }
  os << "/* One control period: returns the switch command sigma (0 or 1) for the coming period. */\n"
     << "static inline int " << p << "_step(" << p << "_state *st, BD_REAL iL_meas, BD_REAL vo_meas)\n"
     << "{\n"
     << "    BD_REAL vin_hat;   /* p_hat[0] (V) */\n"
     << "    BD_REAL iload_hat; /* p_hat[1] (A) */\n"
     << "    BD_REAL vo_offset; /* reference correction (V) */\n"
     << "    BD_REAL v_r;       /* corrected reference vo_ref + vo_offset (V) */\n"
     << "    BD_REAL v;         /* max(p_hat[0], p1_floor_V) (V) */\n"
     << "    BD_REAL y0;        /* (PD x)[0] (1/s) */\n"
     << "    BD_REAL y1;        /* (PD x)[1] (1/s) */\n"
     << "    BD_REAL s_scaled;  /* v s(x) (V/s) */\n"
     << "    BD_REAL h;         /* h(p_hat) (1/s) */\n"
     << "    BD_REAL h_scaled;  /* v h (V/s) */\n";
  for (int k = 0; k < nxi; ++k) os << "    BD_REAL d" << k << ";        /* increment of xi[" << k << "] */\n";
  os << "    BD_REAL y;         /* compensated increment */\n"
     << "    BD_REAL sum;       /* xi + y, rounded */\n"
     << "    int before;        /* the command held over the period just ended */\n"
     << (measurement_map ? "    BD_REAL vo_est;    /* the estimator's voltage z (V) */\n" : "")
     << "    const BD_REAL (*e)[" << n.P << "_NX];\n"
     << map_measurement("    ")
     << "    if (st->primed == 0) {\n";
  for (int k = 0; k < nxi; ++k) {
    std::vector<Term> t;
    for (int j = 0; j < 2; ++j) t.push_back({est.init_p(k, j), idx(p + "_est_init_p", k, j), pinit_vars[static_cast<size_t>(j)]});
    for (int j = 0; j < 2; ++j) t.push_back({est.init_x(k, j), idx(p + "_est_init_x", k, j), x_vars[static_cast<size_t>(j)]});
    os << "        " << xi_var(k) << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  os << "        st->primed = 1;\n"
     << "    } else {\n"
     << "        /* 1. the estimator update over the period just ended, completed with the new sample */\n";
  const std::string in1 = sd.dcm ? "            " : "        ";
  if (sd.dcm)
    os << "        if (st->dcm != 0) {\n"
       << "            " << p << "_dcm_update(st, iL_meas, " << x_vars[1] << ", 0);\n"
       << "        } else {\n";
  os << in1 << "e = (" << held << " != 0) ? " << p << "_est_E_curr1 : " << p << "_est_E_curr0;\n";
  for (int k = 0; k < nxi; ++k) {
    std::vector<Term> t;
    mode_terms(k, sd.E_curr, t);
    os << in1 << "d" << k << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  compensated_add(in1);
  if (sd.dcm) os << "        }\n";
  os << "    }\n"
     << "    /* 2. estimate (DESIGN.md section 5) */\n";
  const char* p_hat_vars[2] = {"vin_hat", "iload_hat"};
  for (int i = 0; i < 2; ++i) {
    std::vector<Term> t;
    for (int k = 0; k < nxi; ++k) t.push_back({est.H(i, k), idx(p + "_est_H", i, k), xi_var(k)});
    for (int j = 0; j < 2; ++j) t.push_back({est.J(i, j), "", x_vars[static_cast<size_t>(j)]});
    os << "    " << p_hat_vars[i] << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  if (load_shift) os << "    iload_hat = iload_hat + " << p << "_loss_iload_shift_A;\n";
  if (dead_map) os << dead_map_text("    ", x_vars[0], x_vars[1]);
  os << (scheduled ? "    /* 3. hysteresis width and reference correction from the schedule */\n"
                   : "    /* 3. fixed hysteresis width and correction (simulation.h_scheduled = false) */\n")
     << "    vo_offset = " << p << "_vo_offset_nominal_V;\n"
     << "    h = " << h_expr("vin_hat", "iload_hat", "&vo_offset") << ";\n"
     << "    v_r = " << p << "_vo_ref_V + vo_offset;\n"
     << "    /* 4. surface times v = max(p_hat[0], p1_floor) > 0 (DESIGN.md sections 2 and 4) */\n"
     << v_expr("vin_hat", "iload_hat", "v_r", "v")
     << "    y0 = (" << p << "_PD[0][0] * iL_meas) + (" << p << "_PD[0][1] * vo_meas);\n"
     << "    y1 = (" << p << "_PD[1][0] * iL_meas) + (" << p << "_PD[1][1] * vo_meas);\n"
     << "    s_scaled = (((v * iL_meas) - (v_r * ((v_r * " << p << "_inv_Ro) + iload_hat))) * y0)\n"
     << "             + ((v * (vo_meas - v_r)) * y1);\n"
     << "    /* 5. hysteresis decision: switch on at s <= c - h, off at s >= c + h, else hold (c: band\n"
     << "     *    centre of the timing-error shaping, 0 without it); no band after\n"
     << "     *    STALL_SAMPLES periods without a change (start-up/stall rule) */\n"
     << "    if (st->since_switch <= " << n.P << "_STALL_SAMPLES) {\n"
     << "        st->since_switch += 1;\n"
     << "    }\n"
     << "    st->dither ^= st->dither << 13; /* xorshift32 (Marsaglia 2003), the reference's sequence */\n"
     << "    st->dither ^= st->dither >> 17;\n"
     << "    st->dither ^= st->dither << 5;\n"
     << "    h_scaled = (h * (" << R << "(1.0) + (" << p << "_dither_rel * (((BD_REAL)st->dither * "
     << lit(n, 0x1p-32) << ") - " << R << "(0.5))))) * v;\n"
     << "    if (st->since_switch > " << n.P << "_STALL_SAMPLES) {\n"
     << "        h_scaled = " << R << "(0.0);\n"
     << "    }\n"
     << "    before = st->sigma;\n";
  if (shaping) {
    os << "    if (s_scaled <= (st->center - h_scaled)) {\n"
       << "        st->sigma = 1;\n"
       << "    } else if (s_scaled >= (st->center + h_scaled)) {\n"
       << "        st->sigma = 0;\n"
       << "    } else {\n"
       << "        /* inside the band: keep the previous command */\n"
       << "    }\n"
       << "    if (st->sigma != before) {\n"
       << "        st->since_switch = 0;\n"
       << "        /* timing-error shaping (docs/calibration.md section 5): half the overshoot past the\n"
       << "         * undithered threshold moves the cycle's mean s; the next band is centred to cancel it */\n"
       << "        if (st->sigma == 0) {\n"
       << "            st->mean_error_up = " << R << "(0.5) * (s_scaled - (st->center + (h * v)));\n"
       << "        } else {\n"
       << "            st->mean_error_down = " << R << "(0.5) * (s_scaled - (st->center - (h * v)));\n"
       << "        }\n"
       << "        st->center = -(st->mean_error_up + st->mean_error_down);\n"
       << "    }\n";
  } else {
    os << "    if (s_scaled <= -h_scaled) {\n"
       << "        st->sigma = 1;\n"
       << "    } else if (s_scaled >= h_scaled) {\n"
       << "        st->sigma = 0;\n"
       << "    } else {\n"
       << "        /* inside the band: keep the previous command */\n"
       << "    }\n"
       << "    if (st->sigma != before) {\n"
       << "        st->since_switch = 0;\n"
       << "    }\n";
  }
  os << delay_line
     << "    st->p_hat[0] = vin_hat;\n"
     << "    st->p_hat[1] = iload_hat;\n"
     << "    st->vin_used = v;\n"
     << "    st->s_scaled = s_scaled;\n"
     << "    st->h = h;\n"
     << "    st->h_scaled = h_scaled;\n"
     << "    /* 6. the part of the next update known now (sigma held over the coming period) */\n";
  const std::string in6 = sd.dcm ? "        " : "    ";
  if (sd.dcm)
    os << "    st->dcm = (" << held << " == 0) ? " << p << "_dcm_period(iL_meas, " << x_vars[1] << ", vin_hat) : 0;\n"
       << "    if (st->dcm != 0) {\n"
       << "        " << p << "_dcm_update(st, iL_meas, " << x_vars[1] << ", 1);\n"
       << "    } else {\n";
  os << in6 << "e = (" << held << " != 0) ? " << p << "_est_E_prev1 : " << p << "_est_E_prev0;\n";
  for (int k = 0; k < nxi; ++k) {
    std::vector<Term> t;
    for (int l = 0; l < nxi; ++l)
      t.push_back({sd.Phi_minus_I(k, l), idx(p + "_est_Phi_minus_I", k, l), xi_var(l)});
    mode_terms(k, sd.E_prev, t);
    os << in6 << "d" << k << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  compensated_add(in6);
  if (sd.dcm) os << "    }\n";
  os << "    return st->sigma;\n"
     << "}\n\n";
  const std::streampos single_rate_end = os.tellp();

  const SlowPath& sp = rz.slow;
  os << "/* Fast path, every 1/f_ctrl (the ADC interrupt): the hysteresis decision on the coefficients\n"
     << " * of the last slow period and the block's sums. Returns sigma for the coming period. */\n"
     << "static inline int " << p << "_step_fast(" << p << "_state *st, BD_REAL iL_meas, BD_REAL vo_meas)\n"
     << "{\n"
     << "    const int before = st->sigma; /* the command held over the period just ended */\n"
     << (delay > 0 ? "    const int held = st->applied; /* the switch's sigma over the period just ended */\n" : "")
     << (measurement_map ? "    BD_REAL vo_est; /* the estimator's voltage z (V) */\n    BD_REAL s_scaled;\n" : "")
     << map_measurement("    ")
     << (measurement_map ? "    s_scaled" : "    const BD_REAL s_scaled") << " = (iL_meas * (((st->live.a_iL2 * iL_meas) + (st->live.a_iLvo * vo_meas)) - st->live.b_iL))\n"
     << "                           + (vo_meas * ((st->live.a_vo2 * vo_meas) - st->live.b_vo));\n"
     << "    st->acc.sum[" << (delay > 0 ? "held" : "before") << "][0] += iL_meas;\n"
     << "    st->acc.sum[" << (delay > 0 ? "held" : "before") << "][1] += " << x_vars[1] << ";\n"
     << "    if (s_scaled <= st->thr_lo) {\n"
     << "        st->sigma = 1;\n"
     << "    } else if (s_scaled >= st->thr_hi) {\n"
     << "        st->sigma = 0;\n"
     << "    } else {\n"
     << "        /* inside the band: keep the previous command */\n"
     << "    }\n"
     << "    if (st->sigma != before) {\n"
     << "        " << p << "_on_switch(st, iL_meas, " << x_vars[1] << ", s_scaled);\n"
     << "    }\n";
  if (delay > 0)
    os << delay_line << "    if (st->applied != held) { /* the switch's change: the block's on-time rise */\n"
       << rise_code("        ", x_vars[1]) << "    }\n";
  os << "    st->count -= 1L;\n"
     << "    if (st->count == 0L) {\n"
     << "        " << p << "_block_end(st, iL_meas, " << x_vars[1] << ");\n"
     << "    }\n"
     << "    return st->sigma;\n"
     << "}\n\n";

  const std::vector<std::string> end_vars = {"st->done.x_end[0]", "st->done.x_end[1]"};
  os << "/* Slow path, at f_slow = f_ctrl / SLOW_DIVIDER (a lower-priority task, deadline one slow period):\n"
     << " * the estimator over the block step_fast completed, p_hat, x*(p_hat) and h(p_hat) into st->next.\n"
     << " * Returns 1 if there was a block to process, 0 if not (call it again later). */\n"
     << "static inline int " << p << "_step_slow(" << p << "_state *st)\n"
     << "{\n"
     << "    int ran = 0;\n"
     << "    if (st->slow_pending != 0) {\n"
     << "        BD_REAL vin_hat;\n"
     << "        BD_REAL iload_hat;\n"
     << "        " << n.P << "_BARRIER(); /* done is read after the flag */\n"
     << "        if (st->primed == 0) {\n";
  for (int k = 0; k < nxi; ++k) {
    std::vector<Term> t;
    for (int j = 0; j < 2; ++j) t.push_back({est.init_p(k, j), idx(p + "_est_init_p", k, j), pinit_vars[static_cast<size_t>(j)]});
    for (int j = 0; j < 2; ++j) t.push_back({est.init_x(k, j), idx(p + "_est_init_x", k, j), end_vars[static_cast<size_t>(j)]});
    os << "            " << xi_var(k) << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  os << "            st->primed = 1;\n"
     << "        } else {\n"
     << "            BD_REAL s_all[" << n.P << "_NX]; /* S_0 + S_1 */\n"
     << "            BD_REAL ends[" << n.P << "_NX];  /* x_0 - x_N */\n"
     << "            BD_REAL prev1[" << n.P << "_NX]; /* S_1 - R */\n"
     << "            BD_REAL curr1[" << n.P << "_NX]; /* S_1 */\n";
  for (int k = 0; k < nxi; ++k) os << "            BD_REAL d" << k << ";\n";
  os << "            BD_REAL y;\n"
     << "            BD_REAL sum;\n"
     << "            int j;\n"
     << "            for (j = 0; j < " << n.P << "_NX; ++j) {\n"
     << "                const BD_REAL rise = (st->done.rise[j] + ((st->done.sigma_end != 0) ? st->done.x_end[j] : " << R << "(0.0)))\n"
     << "                                     - ((st->sigma_first != 0) ? st->x_first[j] : " << R << "(0.0));\n"
     << "                s_all[j] = st->done.sum[0][j] + st->done.sum[1][j];\n"
     << "                ends[j] = st->x_first[j] - st->done.x_end[j];\n"
     << "                curr1[j] = st->done.sum[1][j];\n"
     << "                prev1[j] = curr1[j] - rise;\n"
     << "            }\n";
  const char* sums[4] = {"s_all", "ends", "prev1", "curr1"};
  const Eigen::MatrixXd* weights[4] = {&sp.W_all, &sp.W_ends, &sp.W_prev1, &sp.W_curr1};
  const char* weight_names[4] = {"_est_slow_W_all", "_est_slow_W_ends", "_est_slow_W_prev1", "_est_slow_W_curr1"};
  for (int k = 0; k < nxi; ++k) {
    std::vector<Term> t;
    for (int l = 0; l < nxi; ++l) t.push_back({sp.PhiN_minus_I(k, l), idx(p + "_est_slow_PhiN_minus_I", k, l), xi_var(l)});
    for (int w = 0; w < 4; ++w)
      for (int j = 0; j < 2; ++j)
        t.push_back({(*weights[w])(k, j), idx(p + weight_names[w], k, j), std::string(sums[w]) + "[" + std::to_string(j) + "]"});
    os << "            d" << k << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  compensated_add("            ");
  os << "        }\n"
     << "        st->x_first[0] = st->done.x_end[0];\n"
     << "        st->x_first[1] = st->done.x_end[1];\n"
     << "        st->sigma_first = st->done.sigma_end;\n";
  for (int i = 0; i < 2; ++i) {
    std::vector<Term> t;
    for (int k = 0; k < nxi; ++k) t.push_back({est.H(i, k), idx(p + "_est_H", i, k), xi_var(k)});
    for (int j = 0; j < 2; ++j) t.push_back({est.J(i, j), "", end_vars[static_cast<size_t>(j)]});
    os << "        " << p_hat_vars[i] << " = " << linear_combination(t, R + "(0.0)") << ";\n";
  }
  if (load_shift) os << "        iload_hat = iload_hat + " << p << "_loss_iload_shift_A;\n";
  if (dead_map) os << dead_map_text("        ", end_vars[0], end_vars[1]);
  os << "        if (st->done.switched != 0) {\n"
     << "            st->idle_blocks = 0L;\n"
     << "        } else if (st->idle_blocks < " << n.P << "_STALL_BLOCKS) {\n"
     << "            st->idle_blocks += 1L;\n"
     << "        } else {\n"
     << "            /* saturated */\n"
     << "        }\n"
     << "        " << p << "_publish(st, vin_hat, iload_hat);\n"
     << "        " << n.P << "_BARRIER(); /* next is complete before the flag */\n"
     << "        st->published = 1;\n"
     << "        st->slow_pending = 0;\n"
     << "        ran = 1;\n"
     << "    }\n"
     << "    return ran;\n"
     << "}\n\n";
  if (sp.divider > 1) {
    os << "/* Both paths in one call, the slow one at once after a block end (as the simulator runs them). */\n"
       << "static inline int " << p << "_step(" << p << "_state *st, BD_REAL iL_meas, BD_REAL vo_meas)\n"
       << "{\n"
       << "    const int sigma = " << p << "_step_fast(st, iL_meas, vo_meas);\n"
       << "    (void)" << p << "_step_slow(st);\n"
       << "    return sigma;\n"
       << "}\n\n";
  }

  os << "/* The estimate [vin (V), iLoad (A)] used by the last step (the init() guess before it). */\n"
     << "static inline void " << p << "_estimate(const " << p << "_state *st, BD_REAL *vin_hat, BD_REAL *iload_hat)\n"
     << "{\n"
     << "    *vin_hat = st->p_hat[0];\n"
     << "    *iload_hat = st->p_hat[1];\n"
     << "}\n\n"
     << "#endif /* " << guard << " */\n";
  std::string text = os.str();
  // slow_divider > 1: step() is the split, so the single-rate step is not emitted.
  if (sp.divider > 1)
    text.erase(static_cast<size_t>(single_rate_begin), static_cast<size_t>(single_rate_end - single_rate_begin));
  return text;
}

std::string example_main(const Design& d) {
  const Names n(d);
  const std::string& p = n.p;
  std::ostringstream os;
  const bool split = d.realization.slow.divider > 1;
  os << "/*\n"
     << " * example_main.c: how firmware calls the boostdesign controller \"" << d.config.name << "\".\n"
     << " * Generated by boostdesign " << BOOSTDESIGN_VERSION << ". The board functions below are\n"
     << " * placeholders to be provided by the firmware (ADC in SI units, one gate output).\n"
     << " * Run " << p << "_control_isr() from a timer interrupt at " << p << "_f_ctrl_Hz.\n"
     << " */\n"
     << "#include \"" << controller_header_name(d) << "\"\n\n"
     << "/* Board support, provided elsewhere. */\n"
     << "extern BD_REAL board_read_inductor_current_A(void);\n"
     << "extern BD_REAL board_read_output_voltage_V(void);\n"
     << "extern void board_write_switch(int on);\n"
     << "extern void board_start_control_timer(BD_REAL rate_Hz);\n\n"
     << "void " << p << "_control_isr(void);\n\n"
     << "static " << p << "_state controller;\n\n"
     << "/* Control interrupt: sample, decide, drive the gate. Nothing else belongs here. */\n"
     << "void " << p << "_control_isr(void)\n"
     << "{\n"
     << "    const BD_REAL iL = board_read_inductor_current_A();\n"
     << "    const BD_REAL vo = board_read_output_voltage_V();\n"
     << (split ? "    board_write_switch(" + p + "_step_fast(&controller, iL, vo));\n"
               : "    board_write_switch(" + p + "_step(&controller, iL, vo));\n")
     << "}\n\n"
     << "int main(void)\n"
     << "{\n"
     << "    /* Start from the nominal parameters: the estimator corrects the guess. */\n"
     << "    " << p << "_init(&controller, " << p << "_vin_nominal_V, " << p << "_iload_nominal_A);\n"
     << "    board_write_switch(0);\n"
     << "    board_start_control_timer(" << p << "_f_ctrl_Hz);\n"
     << "    for (;;) {\n"
     << (split ? "        /* The slow path at the lowest priority: it has one slow period (" + n.P +
                     "_SLOW_DIVIDER control\n         * periods) to finish a block; its result is taken into use at the next block end. */\n"
                     "        (void)" + p + "_step_slow(&controller);\n"
               : std::string())
     << "        /* Background work. The estimate can be read at any time (mask the control\n"
     << "         * interrupt around the read if a torn pair of values matters). */\n"
     << "        BD_REAL vin_hat;\n"
     << "        BD_REAL iload_hat;\n"
     << "        " << p << "_estimate(&controller, &vin_hat, &iload_hat);\n"
     << "        (void)vin_hat;\n"
     << "        (void)iload_hat;\n"
     << "    }\n"
     << "}\n";
  return os.str();
}

}  // namespace boostdesign
