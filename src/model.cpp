#include "boostdesign/model.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace boostdesign {

namespace {

double rectifier_resistance(const Parasitics& q) {
  return q.rectifier == Rectifier::Diode ? q.r_d_ohm : q.r_on_ohm;
}
double rectifier_drop(const Parasitics& q) { return q.rectifier == Rectifier::Diode ? q.v_f_V : 0.0; }
// ρ = Ro/(Ro + r_C): 1 exactly without ESR.
double esr_ratio(const Circuit& c, double Ro_ohm) { return Ro_ohm / (Ro_ohm + c.parasitics.r_C_ohm); }
// The averaged CCM model has no loss and no drop: σ* = 1 - vin/vo*, today's formulas bit for bit.
bool lossless_averaged(const Circuit& c) {
  const Parasitics& q = c.parasitics;
  return q.r_L_ohm == 0.0 && q.r_C_ohm == 0.0 && q.r_on_ohm == 0.0 && rectifier_resistance(q) == 0.0 &&
         rectifier_drop(q) == 0.0 && q.t_dead_s == 0.0;
}
// The rectifier path of an "off"-like mode: the rectifier itself, or its body diode in a dead time.
bool off_like(int mode) { return mode == kModeOff || mode == kModeBodyHigh; }
// -r/L without a signed zero: the lossless matrices stay exactly today's.
double loss_rate(double r_ohm, double L_H) { return r_ohm == 0.0 ? 0.0 : -r_ohm / L_H; }

// The quadratic of σ* at load Ro and output vo (docs/plant.md §2).
DutyQuadratic duty_quadratic(const Circuit& c, const Vector2& p, double Ro_ohm, double vo_V) {
  return duty_quadratic(loss_coefficients(c, Ro_ohm), p(0), p(1), vo_V, vo_V / Ro_ohm + p(1));
}

}  // namespace

namespace {
// The ranged parasitics that enter the model: v_f and r_d only with a diode rectifier.
struct RangedField {
  const char* key;
  const char* unit;
  const std::optional<Range>* range;
  double Parasitics::*field;
};
std::vector<RangedField> ranged_fields(const Circuit& c) {
  const ParasiticRanges& r = c.parasitic_ranges;
  const bool diode = c.parasitics.rectifier == Rectifier::Diode;
  std::vector<RangedField> out;
  auto add = [&](const char* key, const char* unit, const std::optional<Range>& range, double Parasitics::*field) {
    if (range.has_value()) out.push_back({key, unit, &range, field});
  };
  add("r_L", "ohm", r.r_L_ohm, &Parasitics::r_L_ohm);
  add("r_C", "ohm", r.r_C_ohm, &Parasitics::r_C_ohm);
  add("r_on", "ohm", r.r_on_ohm, &Parasitics::r_on_ohm);
  if (diode) {
    add("v_f", "V", r.v_f_V, &Parasitics::v_f_V);
    add("r_d", "ohm", r.r_d_ohm, &Parasitics::r_d_ohm);
  }
  return out;
}
}  // namespace

std::vector<Parasitics> parasitic_corners(const Circuit& c) {
  std::vector<Parasitics> corners = {c.parasitics};
  for (const RangedField& f : ranged_fields(c)) {
    const Range& r = **f.range;
    if (!(r.min < r.max)) continue;
    std::vector<Parasitics> next;
    for (Parasitics q : corners)
      for (double v : {r.min, r.max}) {
        q.*f.field = v;
        next.push_back(q);
      }
    corners = std::move(next);
  }
  return corners;
}

bool parasitics_spread(const Circuit& c) { return !ranged_parasitic_values(c, c.parasitics).empty(); }

Parasitics parasitic_extreme(const Circuit& c, bool high) {
  Parasitics q = c.parasitics;
  for (const RangedField& f : ranged_fields(c)) q.*f.field = high ? (*f.range)->max : (*f.range)->min;
  return q;
}

Circuit with_parasitics(const Circuit& c, const Parasitics& q) {
  Circuit out = c;
  out.parasitics = q;
  out.parasitic_ranges = ParasiticRanges{};
  return out;
}

std::vector<ParasiticValue> ranged_parasitic_values(const Circuit& c, const Parasitics& q) {
  std::vector<ParasiticValue> out;
  for (const RangedField& f : ranged_fields(c))
    if ((*f.range)->min < (*f.range)->max) out.push_back({f.key, f.unit, q.*f.field});
  return out;
}

Matrix2 mode_matrix(const Circuit& c, int mode, double Ro_ohm) {
  const Parasitics& q = c.parasitics;
  const double rho = esr_ratio(c, Ro_ohm);
  const double vC_rate = -1.0 / ((Ro_ohm + q.r_C_ohm) * c.C_F);
  Matrix2 A;
  if (off_like(mode))
    A << loss_rate(q.r_L_ohm + (mode == kModeOff ? rectifier_resistance(q) : q.r_d_ohm) + rho * q.r_C_ohm, c.L_H),
        -rho / c.L_H, rho / c.C_F, vC_rate;
  else if (mode == kModeOn || mode == kModeBodyLow)
    A << loss_rate(q.r_L_ohm + (mode == kModeOn ? q.r_on_ohm : q.r_d_ohm), c.L_H), 0.0, 0.0, vC_rate;
  else
    A << 0.0, 0.0, 0.0, vC_rate;
  return A;
}

Matrix2 mode_input_matrix(const Circuit& c, int mode, double Ro_ohm) {
  const double rho = esr_ratio(c, Ro_ohm);
  Matrix2 G;
  G << (mode == kModeDcm ? 0.0 : 1.0 / c.L_H), (off_like(mode) ? rho * c.parasitics.r_C_ohm / c.L_H : 0.0),
      0.0, -rho / c.C_F;
  return G;
}

Matrix2 input_matrix(const Circuit& c) {
  Matrix2 G;
  G << 1.0 / c.L_H, 0.0, 0.0, -1.0 / c.C_F;
  return G;
}

Vector2 mode_offset(const Circuit& c, int mode) {
  // The body diodes: the rectifier's drop opposes iL > 0, the switch's (switch node at -v_f) drives
  // iL < 0 back towards 0.
  if (mode == kModeBodyHigh) return {-c.parasitics.v_f_V / c.L_H, 0.0};
  if (mode == kModeBodyLow) return {c.parasitics.v_f_V / c.L_H, 0.0};
  return {mode == kModeOff ? -rectifier_drop(c.parasitics) / c.L_H : 0.0, 0.0};
}

Matrix2 switch_difference(const Circuit& c) {
  return mode_matrix(c, kModeOn, c.Ro_ohm.nominal) - mode_matrix(c, kModeOff, c.Ro_ohm.nominal);
}

Matrix2 averaged_matrix(const Circuit& c, double sigma_bar, double Ro_ohm) {
  return sigma_bar * mode_matrix(c, 1, Ro_ohm) + (1.0 - sigma_bar) * mode_matrix(c, 0, Ro_ohm);
}

double output_voltage(const Circuit& c, double Ro_ohm, int mode, double iL_A, double vC_V, double iload_A) {
  const double r_C = c.parasitics.r_C_ohm;
  if (r_C == 0.0) return vC_V;
  const double iD = off_like(mode) ? iL_A : 0.0;
  return esr_ratio(c, Ro_ohm) * (vC_V + r_C * (iD - iload_A));
}

double sigma_star(const Circuit& c, double vin_V) { return 1.0 - vin_V / c.vo_ref_V; }

double sigma_star(const Circuit& c, const Vector2& p, double Ro_ohm) {
  if (lossless_averaged(c)) return sigma_star(c, p(0));
  const DutyQuadratic dq = duty_quadratic(c, p, Ro_ohm, c.vo_ref_V);
  const double disc = dq.discriminant();
  if (!(disc >= 0.0) || !(dq.a > 0.0)) return NAN;
  const double d_off = (dq.b + std::sqrt(disc)) / (2.0 * dq.a);  // the larger root: normal operation
  if (!(d_off > 0.0 && d_off <= 1.0)) return NAN;
  const double delta = dead_fraction(c.parasitics);
  if (delta == 0.0) return 1.0 - d_off;
  // The commanded duty: the rise edge's dead time (iL > 0: the rectifier's body diode) takes δ of
  // the period from "on"; the feeding fraction d' covers the fall edge's dead time as well.
  const double sigma = 1.0 - d_off + delta;
  return d_off >= 2.0 * delta && sigma <= 1.0 ? sigma : NAN;
}

double max_output_voltage(const Circuit& c, const Vector2& p, double Ro_ohm) {
  if (lossless_averaged(c)) return HUGE_VAL;
  auto reachable = [&](double vo) {
    const DutyQuadratic dq = duty_quadratic(c, p, Ro_ohm, vo);
    return dq.a > 0.0 && dq.discriminant() >= 0.0;
  };
  // The discriminant falls with vo (the load and the losses grow with it): bisect its sign change.
  double lo = 0.0, hi = c.vo_ref_V;
  while (reachable(hi) && hi < 1e9) {
    lo = hi;
    hi *= 2.0;
  }
  if (!reachable(lo)) return 0.0;
  for (int it = 0; it < 200 && hi - lo > 1e-12 * hi; ++it) {
    const double mid = 0.5 * (lo + hi);
    (reachable(mid) ? lo : hi) = mid;
  }
  return lo;
}

namespace {
template <class F>
void for_each_corner(const Circuit& c, F&& f) {
  for (double vin : {c.vin_V.min, c.vin_V.max})
    for (double il : {c.iload_A.min, c.iload_A.max})
      for (double Ro : {c.Ro_ohm.min, c.Ro_ohm.max}) f(Vector2(vin, il), Ro);
}
}  // namespace

namespace {
// The duty bounds of one plant (no ranges).
DutyBounds duty_bounds_at(const Circuit& c) {
  if (lossless_averaged(c))
    return {sigma_star(c, c.vin_V.max), sigma_star(c, c.vin_V.min), sigma_star(c, c.vin_V.nominal)};
  DutyBounds d{HUGE_VAL, -HUGE_VAL, sigma_star(c, nominal_parameters(c), c.Ro_ohm.nominal)};
  for_each_corner(c, [&](const Vector2& p, double Ro) {
    const double s = sigma_star(c, p, Ro);
    d.sigma_star_min = std::isnan(s) ? NAN : std::min(d.sigma_star_min, s);
    d.sigma_star_max = std::isnan(s) ? NAN : std::max(d.sigma_star_max, s);
  });
  return d;
}
}  // namespace

DutyBounds duty_bounds(const Circuit& c) {
  if (!parasitics_spread(c)) return duty_bounds_at(c);
  DutyBounds d = duty_bounds_at(with_parasitics(c, c.parasitics));  // its nominal σ*
  for (const Parasitics& q : parasitic_corners(c)) {
    const DutyBounds b = duty_bounds_at(with_parasitics(c, q));
    // NaN (vo* out of reach at some corner) stays NaN, as within one plant.
    d.sigma_star_min = std::isnan(b.sigma_star_min) ? NAN : std::min(d.sigma_star_min, b.sigma_star_min);
    d.sigma_star_max = std::isnan(b.sigma_star_max) ? NAN : std::max(d.sigma_star_max, b.sigma_star_max);
  }
  return d;
}

ReachCheck check_reachable(const Circuit& c) {
  ReachCheck r;
  double worst = HUGE_VAL;
  const std::vector<Parasitics> corners = parasitic_corners(c);
  for (const Parasitics& q : corners) {
    const Circuit cq = with_parasitics(c, q);
    if (lossless_averaged(cq)) continue;
    for_each_corner(cq, [&](const Vector2& p, double Ro) {
      const double vo_max = max_output_voltage(cq, p, Ro);
      if (vo_max < worst) {
        worst = vo_max;
        r = {std::isfinite(sigma_star(cq, p, Ro)), p(0), p(1), Ro, vo_max, q};
      }
    });
  }
  // Any unreachable corner fails the check; report the corner of the lowest reachable vo.
  for (const Parasitics& q : corners) {
    const Circuit cq = with_parasitics(c, q);
    if (lossless_averaged(cq)) continue;
    for_each_corner(cq, [&](const Vector2& p, double Ro) {
      if (!std::isfinite(sigma_star(cq, p, Ro))) r.reachable = false;
    });
  }
  return r;
}

LossCoefficients loss_coefficients(const Circuit& c) { return loss_coefficients(c, c.Ro_ohm.nominal); }

LossCoefficients loss_coefficients(const Circuit& c, double Ro_ohm) {
  LossCoefficients k;
  if (lossless_averaged(c)) return k;
  const Parasitics& q = c.parasitics;
  k.lossy = true;
  k.v_rect_V = rectifier_drop(q);
  k.rho = esr_ratio(c, Ro_ohm);
  k.r_C_ohm = q.r_C_ohm;
  k.r_off_ohm = rectifier_resistance(q) - q.r_on_ohm + k.rho * q.r_C_ohm;
  k.r_on_path_ohm = q.r_L_ohm + q.r_on_ohm;
  const double delta = dead_fraction(q);
  if (delta > 0.0) {  // 2δ of body-diode conduction a period (docs/plant.md §2, dead time)
    k.dead_fraction = delta;
    k.v_dead_V = 2.0 * delta * q.v_f_V;
    k.r_dead_ohm = 2.0 * delta * (q.r_d_ohm - q.r_on_ohm);
    k.r_on_path_ohm += k.r_dead_ohm;
  }
  return k;
}

namespace {
// Ḡ p + d' f_off of the averaged model (exactly G p when lossless).
Vector2 averaged_drive(const Circuit& c, const Vector2& p, double sigma, double Ro_ohm) {
  if (lossless_averaged(c)) return input_matrix(c) * p;
  const Matrix2 G = sigma * mode_input_matrix(c, kModeOn, Ro_ohm) + (1.0 - sigma) * mode_input_matrix(c, kModeOff, Ro_ohm);
  return G * p + (1.0 - sigma) * mode_offset(c, kModeOff);
}

// With a dead time, the averaged affine system over a period at the commanded duty σ, iL > 0 at
// both edges (docs/plant.md §2): "on" for σ - δ, the synchronous rectifier for 1 - σ - δ, the
// rectifier's body diode for 2δ. A x + b = 0 at the equilibrium.
void dead_time_average(const Circuit& c, const Vector2& p, double sigma, double Ro_ohm, Matrix2& A, Vector2& b) {
  const double delta = dead_fraction(c.parasitics);
  const double w[3] = {1.0 - sigma - delta, sigma - delta, 2.0 * delta};
  const int modes[3] = {kModeOff, kModeOn, kModeBodyHigh};
  A.setZero();
  b.setZero();
  for (int i = 0; i < 3; ++i) {
    A += w[i] * mode_matrix(c, modes[i], Ro_ohm);
    b += w[i] * (mode_input_matrix(c, modes[i], Ro_ohm) * p + mode_offset(c, modes[i]));
  }
}
}  // namespace

Vector2 equilibrium(const Circuit& c, const Vector2& p, double Ro_ohm) {
  const double sigma = sigma_star(c, p, Ro_ohm);
  if (c.parasitics.t_dead_s > 0.0) {
    Matrix2 A;
    Vector2 b;
    dead_time_average(c, p, sigma, Ro_ohm, A, b);
    return -A.partialPivLu().solve(b);
  }
  const Matrix2 A = averaged_matrix(c, sigma, Ro_ohm);
  return -A.partialPivLu().solve(averaged_drive(c, p, sigma, Ro_ohm));
}

Vector2 equilibrium(const Circuit& c, const Vector2& p) {
  return equilibrium(c, p, c.Ro_ohm.nominal);
}

Vector2 equilibrium_residual(const Circuit& c, const Vector2& p, const Vector2& x_star,
                             double Ro_ohm) {
  const double sigma = sigma_star(c, p, Ro_ohm);
  if (c.parasitics.t_dead_s > 0.0) {
    Matrix2 A;
    Vector2 b;
    dead_time_average(c, p, sigma, Ro_ohm, A, b);
    return A * x_star + b;
  }
  return averaged_matrix(c, sigma, Ro_ohm) * x_star + averaged_drive(c, p, sigma, Ro_ohm);
}

Vector2 nominal_parameters(const Circuit& c) { return {c.vin_V.nominal, c.iload_A.nominal}; }

Vector2 mode_drift(const Circuit& c, int sigma, const Vector2& x_star, const Vector2& p) {
  const Vector2 b = mode_matrix(c, sigma, c.Ro_ohm.nominal) * x_star + input_matrix(c) * p;
  if (lossless_averaged(c)) return b;
  return b + (mode_input_matrix(c, sigma, c.Ro_ohm.nominal) - input_matrix(c)) * p + mode_offset(c, sigma);
}

using Eigen::MatrixXd;

void affine_expm1(const MatrixXd& A, const MatrixXd& B, double t, MatrixXd& PhiMinusI, MatrixXd& Gam) {
  affine_expm1<Eigen::Dynamic, Eigen::Dynamic>(A, B, t, PhiMinusI, Gam);
}

}  // namespace boostdesign
