// Switched affine model of the DC-DC boost converter (DESIGN.md §1–§2).
// State x = [iL (A), vo (V)]', parameters p = [vin (V), iLoad (A)]', switch σ ∈ {0,1}.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <optional>
#include <vector>

namespace boostdesign {

using Matrix2 = Eigen::Matrix2d;
using Vector2 = Eigen::Vector2d;

// A closed interval with a nominal value inside it (same unit for all three).
struct Range {
  double nominal = 0.0;
  double min = 0.0;
  double max = 0.0;
};

// Rectifier of the off-state current path (issue 10, docs/plant.md).
enum class Rectifier {
  Synchronous,  // a second switch: iL may go negative (the paper's ideal bidirectional switch)
  Diode,        // iL is clamped at 0: discontinuous conduction at light load
};

// Parasitics of the converter as built (config circuit.parasitics, docs/plant.md). Every
// field 0 (and a synchronous rectifier) is the paper's ideal converter.
struct Parasitics {
  double r_L_ohm = 0.0;   // inductor DCR, Ω
  double r_C_ohm = 0.0;   // capacitor ESR, Ω (the measured vo = vC + r_C iC)
  double r_on_ohm = 0.0;  // switch on-resistance, Ω (the synchronous rectifier's too)
  Rectifier rectifier = Rectifier::Synchronous;
  double v_f_V = 0.0;     // forward voltage of the diode (or of the body diode during t_dead), V
  double r_d_ohm = 0.0;   // diode resistance, Ω
  double t_dead_s = 0.0;  // dead time of the synchronous rectifier, s (a body diode conducts, v_f and r_d)
  // The switching frequency at which the averaged model counts the dead time, Hz: controller.fs
  // (set by the config reader; 2 t_dead of body-diode conduction per period, docs/plant.md §2).
  double t_dead_fs_Hz = 0.0;
  bool ideal() const {
    return r_L_ohm == 0.0 && r_C_ohm == 0.0 && r_on_ohm == 0.0 && rectifier == Rectifier::Synchronous &&
           v_f_V == 0.0 && r_d_ohm == 0.0 && t_dead_s == 0.0;
  }
};

// The parasitics given as ranges (config: {nominal, min, max} like Ro, docs/plant.md
// "Parasitics given as ranges"). The nominal of each is the Parasitics field itself, which the
// controller, the calibration and the generated C use; the duty bounds, the LMI vertices and the
// reachability check take the range ends, and validation runs the plant at them.
struct ParasiticRanges {
  std::optional<Range> r_L_ohm, r_C_ohm, r_on_ohm, v_f_V, r_d_ohm;
  bool any() const {  // some parasitic was given in the range form (the resolved config keeps it)
    return r_L_ohm || r_C_ohm || r_on_ohm || v_f_V || r_d_ohm;
  }
};

// Component ratings (config circuit.ratings): validation checks every run against them.
struct Ratings {
  double vo_max_V = 0.0;  // capacitor and switch voltage, V (0: not rated)
  double iL_max_A = 0.0;  // inductor saturation and switch current, A (0: not rated)
};

// Electrical bounds of one converter. All SI.
struct Circuit {
  double L_H = 0.0;     // inductance, H
  double C_F = 0.0;     // output capacitance, F
  Range Ro_ohm;         // load resistance, Ω (min == max when the load is known)
  Range vin_V;          // input voltage p1, V
  Range iload_A;        // extra load current p2, A
  double vo_ref_V = 0.0;  // output voltage reference vo*, V
  Parasitics parasitics;  // default: the ideal converter
  ParasiticRanges parasitic_ranges;  // default: every parasitic a single value
  Ratings ratings;        // default: not rated
};

// The plant variants the ranges span: every combination of the range ends of the ranged
// parasitics that enter the model (v_f and r_d with a diode only; min == max counts once), the
// others at their values. {c.parasitics} alone when nothing is spread.
std::vector<Parasitics> parasitic_corners(const Circuit& c);
// Some range that enters the model has min < max (then parasitic_corners has more than one).
bool parasitics_spread(const Circuit& c);
// Every ranged parasitic at its min (high = false) or at its max (high = true), the others at
// their values: the least and the most lossy plant (losses raise σ*, docs/plant.md).
Parasitics parasitic_extreme(const Circuit& c, bool high);
// c with parasitics q and no ranges: the plant of one corner.
Circuit with_parasitics(const Circuit& c, const Parasitics& q);
// The ranged parasitics of q by config key, unit and value (for names and messages).
struct ParasiticValue {
  const char* key;   // "r_L", "r_C", "r_on", "v_f", "r_d"
  const char* unit;  // "ohm" or "V"
  double value;
};
std::vector<ParasiticValue> ranged_parasitic_values(const Circuit& c, const Parasitics& q);

// The modes of the plant (docs/plant.md): 0 = off (the rectifier conducts iL), 1 = on (the
// switch conducts iL), 2 = discontinuous conduction (iL = 0, the capacitor feeds the load alone:
// a blocking diode rectifier, or both body diodes during a dead time). The controller's σ selects
// 0 or 1. During a dead time (synchronous rectifier, t_dead > 0) both switches are off and a body
// diode conducts: 3 = the rectifier's (iL > 0, "off" with v_f and r_d), 4 = the switch's (iL < 0,
// the switch node at -v_f - r_d |iL|: "on" with r_d and a +v_f drive).
inline constexpr int kModeOff = 0, kModeOn = 1, kModeDcm = 2, kModeBodyHigh = 3, kModeBodyLow = 4;
// Dead time as a fraction of the switching period at controller.fs: t_dead fs (0 without).
inline double dead_fraction(const Parasitics& q) { return q.t_dead_s * q.t_dead_fs_Hz; }

// State x = [iL, vC] (vC the capacitor voltage: vo itself when r_C = 0), p = [vin, iLoad].
// Mode m is affine, x' = A_m x + G_m p + f_m (docs/plant.md §1, with ρ = Ro/(Ro + r_C)):
//   on:  L iL' = vin - (r_L + r_on) iL,                      C vC' = -(vC + Ro iLoad)/(Ro + r_C)
//   off: L iL' = vin - (r_L + r_rect) iL - v_rect - vo,       C vC' = (Ro(iL - iLoad) - vC)/(Ro + r_C)
//   dcm: iL' = 0,                                            C vC' as in "on"
//   body_high: "off" with r_rect = r_d, v_rect = v_f;  body_low: "on" with r_d for r_on and L iL' += v_f
// with the measured output vo = ρ (vC + r_C (iD - iLoad)), iD = iL in "off", else 0;
// r_rect = r_on (synchronous) or r_d (diode), v_rect = 0 (synchronous) or v_f (diode).
// A_σ for a given load resistance (DESIGN.md §1 when every parasitic is 0).
Matrix2 mode_matrix(const Circuit& c, int mode, double Ro_ohm);
// G = [[1/L, 0], [0, -1/C]], the parameter input matrix (DESIGN.md §1) in the estimator's
// coordinates: with z = vC - r_C iLoad + v_f/ρ = (vo + v_f)/ρ - r_C iD and p̃ = [vin, iLoad - v_f/Ro]
// every mode is x' = A_m x + G p̃ exactly (docs/plant.md §3), whatever the parasitics.
Matrix2 input_matrix(const Circuit& c);
// G_m of the plant mode m at a load resistance, exact.
Matrix2 mode_input_matrix(const Circuit& c, int mode, double Ro_ohm);
// f_m: the constant drive of mode m (the diode's forward voltage in "off"), 1/s units of x'.
Vector2 mode_offset(const Circuit& c, int mode);
// D = A1 - A0 at the nominal Ro.
Matrix2 switch_difference(const Circuit& c);
// Averaged model A(σ̄) = σ̄ A1 + (1-σ̄) A0.
Matrix2 averaged_matrix(const Circuit& c, double sigma_bar, double Ro_ohm);
// Measured output voltage vo of state x in mode m (docs/plant.md §1): x(1) when r_C = 0.
double output_voltage(const Circuit& c, double Ro_ohm, int mode, double iL_A, double vC_V, double iload_A);

// Steady-state duty σ* = 1 - vin/vo* of the ideal converter (DESIGN.md §2; needs vin < vo*).
double sigma_star(const Circuit& c, double vin_V);
// σ* of the lossy averaged model at p and Ro (docs/plant.md §2): the larger root d' = 1 - σ* of
// (vo* + v_rect) d'² - (vin - (r_rect - r_on) Io) d' + (r_L + r_on) Io = 0, Io = vo*/Ro + iLoad;
// with a dead time σ* = 1 - d' + δ and the coefficients of `duty_quadratic`. NaN when vo* is
// beyond the converter's maximum gain at p. The ideal formula when lossless.
double sigma_star(const Circuit& c, const Vector2& p, double Ro_ohm);
// The largest averaged vo the lossy converter reaches at p and Ro (V), over every duty; +inf
// when lossless.
double max_output_voltage(const Circuit& c, const Vector2& p, double Ro_ohm);

struct DutyBounds {
  double sigma_star_min = 0.0;  // 1 - vin+/vo* (lossless); the smallest σ* over the box otherwise
  double sigma_star_max = 0.0;  // 1 - vin-/vo* (lossless); the largest σ* over the box otherwise
  double sigma_star_nominal = 0.0;
};
// Over the corners of vin × iLoad × Ro and, with parasitic ranges, over every parasitic corner
// (σ* rises with each loss, so its extremes over the ranges are at their ends: docs/plant.md).
DutyBounds duty_bounds(const Circuit& c);
// The corner of vin × iLoad × Ro (× the parasitic corners) where vo* is furthest beyond reach, if
// it is anywhere.
struct ReachCheck {
  bool reachable = true;
  double vin_V = 0.0, iload_A = 0.0, Ro_ohm = 0.0;  // the corner of the lowest max_output_voltage
  double vo_max_V = 0.0;                             // its largest reachable vo
  Parasitics parasitics;                             // its parasitics (a corner of their ranges)
};
ReachCheck check_reachable(const Circuit& c);

// The controller's x*(p) = [v_r Io / u, v_r], Io = v_r/Ro + p2 (DESIGN.md §2 in the controller's
// form): u is the "equivalent input voltage", p1 for the ideal converter and u = v_r d' with d' =
// 1 - σ* of the lossy averaged model otherwise (docs/plant.md §2), at the nominal Ro.
struct LossCoefficients {
  bool lossy = false;
  double v_rect_V = 0.0;      // rectifier drop in "off"
  double rho = 1.0;           // Ro/(Ro + r_C)
  double r_C_ohm = 0.0;
  double r_off_ohm = 0.0;     // r_rect - r_on + ρ r_C: the Io coefficient of b
  double r_on_path_ohm = 0.0; // r_L + r_on (+ 2 δ (r_d - r_on), δ = t_dead fs): the Io coefficient of c0
  double v_dead_V = 0.0;      // 2 δ v_f: the body diodes' mean drop, subtracted from b (0 without dead time)
  double dead_fraction = 0.0; // δ = t_dead fs: σ* = 1 - d' + δ (the rise edge's dead time delays "on")
  double r_dead_ohm = 0.0;    // 2 δ (r_d - r_on): the estimator's dead-time map (docs/plant.md §3)
};
LossCoefficients loss_coefficients(const Circuit& c);  // at the nominal Ro
LossCoefficients loss_coefficients(const Circuit& c, double Ro_ohm);
// a d'² - b d' + c0 = 0 for d' at output v (V) and Io = v/Ro + p2 (docs/plant.md §2): d' the
// fraction of the period in which iL feeds the output (1 - σ* without dead time, 1 - σ* + δ with).
struct DutyQuadratic {
  double a = 0.0, b = 0.0, c0 = 0.0;
  double discriminant() const { return b * b - 4.0 * a * c0; }
};
inline DutyQuadratic duty_quadratic(const LossCoefficients& k, double p1, double p2, double v, double Io) {
  return {k.v_rect_V + k.rho * (v - k.r_C_ohm * p2), p1 - k.r_off_ohm * Io - k.v_dead_V, k.r_on_path_ohm * Io};
}
// u(p1, p2, v_r); Io = v_r inv_Ro + p2. Beyond the maximum gain (no real root) the duty of the
// maximum gain, d' = b/(2a): the estimate p̂ of a transient may lie there.
inline double equivalent_input_voltage(const LossCoefficients& k, double p1, double p2, double v_r, double Io) {
  if (!k.lossy) return p1;
  const DutyQuadratic q = duty_quadratic(k, p1, p2, v_r, Io);
  const double disc = q.discriminant();
  if (!(q.a > 0.0)) return p1;
  return v_r * (q.b + (disc > 0.0 ? std::sqrt(disc) : 0.0)) / (2.0 * q.a);
}

// x*(p) = -A(σ*)^-1 (G p + (1 - σ*) f_off) at the nominal Ro (DESIGN.md §2, not the paper's
// printed formula: see Errata 1). p = [vin, iLoad].
Vector2 equilibrium(const Circuit& c, const Vector2& p);
// Same, for an explicit load resistance.
Vector2 equilibrium(const Circuit& c, const Vector2& p, double Ro_ohm);
// Residual A(σ*)x* + G p + (1 - σ*) f_off of an equilibrium (≈ 0 for a correct x*).
Vector2 equilibrium_residual(const Circuit& c, const Vector2& p, const Vector2& x_star,
                             double Ro_ohm);

// Nominal parameter vector [vin.nominal, iload.nominal].
Vector2 nominal_parameters(const Circuit& c);

// The corners of the operating box vin × iLoad, in the order
// (min,min), (min,max), (max,min), (max,max).
struct OperatingPoint {
  double vin_V = 0.0;
  double iload_A = 0.0;
};

// exp([[A, B], [0, 0]] t) - I, top block row: Φ - I = e^{At} - I and Γ = ∫0^t e^{As} ds B, the
// exact zero-order-hold discretisation of x' = A x + B u (Van Loan). Computed as a Taylor series
// of e^X - I on X = [[A, B], [0, 0]] t / 2^s (‖X‖∞ ≤ 1/8, 18 terms) followed by s squarings in
// the form (e^{2X} - I) = (e^X - I)² + 2 (e^X - I): unlike Padé on e^X itself, this keeps the
// small entries of Φ - I relatively accurate, which matters when they multiply large states
// (η ~ θ x ~ 5e6 in the filtered estimator).
void affine_expm1(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t, Eigen::MatrixXd& PhiMinusI,
                  Eigen::MatrixXd& Gam);
// The method of both forms, at fixed sizes (no heap: the calibration's orbit evaluates it
// thousands of times) or with N = M = Eigen::Dynamic (the dynamic form above forwards to it).
template <int N, int M>
void affine_expm1(const Eigen::Matrix<double, N, N>& A, const Eigen::Matrix<double, N, M>& B, double t,
                  Eigen::Matrix<double, N, N>& PhiMinusI, Eigen::Matrix<double, N, M>& Gam) {
  constexpr int kCols = (N == Eigen::Dynamic || M == Eigen::Dynamic) ? Eigen::Dynamic : N + M;
  using Top = Eigen::Matrix<double, N, kCols>;  // the top block row [F, H] of X (the rest is 0)
  const Eigen::Index n = A.rows(), m = B.cols();
  Top X(n, n + m);
  X.template leftCols<N>(n) = A * t;
  X.template rightCols<M>(m) = B * t;
  const double norm = X.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.125) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.125)));
  X /= std::ldexp(1.0, squarings);
  // D = e^X - I = Σ_{k≥1} X^k / k!; with X's top row [F, H], the top row of term_{k-1} X is
  // [T_F F, T_F H] for term_{k-1}'s [T_F, T_H].
  Top term = X, D = X, next(n, n + m);
  for (int k = 2; k <= 18; ++k) {
    next.template leftCols<N>(n).noalias() = term.template leftCols<N>(n) * X.template leftCols<N>(n);
    next.template rightCols<M>(m).noalias() = term.template leftCols<N>(n) * X.template rightCols<M>(m);
    term = next / static_cast<double>(k);
    D += term;
  }
  // (e^{2X} - I) = (e^X - I)² + 2 (e^X - I), on the top row: [DF DF + 2 DF, DF DH + 2 DH].
  for (int s = 0; s < squarings; ++s) {
    next.template leftCols<N>(n).noalias() = D.template leftCols<N>(n) * D.template leftCols<N>(n);
    next.template rightCols<M>(m).noalias() = D.template leftCols<N>(n) * D.template rightCols<M>(m);
    D = next + 2.0 * D;
  }
  PhiMinusI = D.template leftCols<N>(n);
  Gam = D.template rightCols<M>(m);
}

// Affine drift of mode σ at x*: b_σ = A_σ x* + G p + f_σ (DESIGN.md §4).
Vector2 mode_drift(const Circuit& c, int sigma, const Vector2& x_star, const Vector2& p);

}  // namespace boostdesign
