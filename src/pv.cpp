#include "pv.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace boostdesign {

namespace {
constexpr double kBoltzmann_J_K = 1.380649e-23;
constexpr double kElectronCharge_C = 1.602176634e-19;
constexpr double kStcIrradiance_W_m2 = 1000.0;
}  // namespace

PvModuleParams kyocera_kc200gt() {
  PvModuleParams m;
  m.name = "Kyocera KC200GT";
  m.Isc_A = 8.21;
  m.Voc_V = 32.9;
  m.Imp_A = 7.61;
  m.Vmp_V = 26.3;
  m.cells_series = 54;
  m.Ipv_A = 8.214;
  m.I0_A = 9.825e-8;
  m.a = 1.3;
  m.Rs_ohm = 0.221;
  m.Rp_ohm = 415.405;
  m.T_K = 298.15;
  return m;
}

PvArray::PvArray(PvModuleParams module, int n_series, int n_parallel)
    : module_(std::move(module)), ns_(n_series), np_(n_parallel) {
  if (ns_ < 1 || np_ < 1) throw std::invalid_argument("PvArray: needs n_series, n_parallel >= 1");
  vta_ = module_.a * module_.cells_series * kBoltzmann_J_K * module_.T_K / kElectronCharge_C;
}

double PvArray::module_current(double v, double ipv, double guess, bool have_guess) const {
  const PvModuleParams& m = module_;
  // f(I) = Ipv - I0 (exp((V + I Rs)/Vta) - 1) - (V + I Rs)/Rp - I, strictly decreasing in I.
  auto f = [&](double i, double& df) {
    const double e = std::exp((v + i * m.Rs_ohm) / vta_);
    df = -m.I0_A * m.Rs_ohm / vta_ * e - m.Rs_ohm / m.Rp_ohm - 1.0;
    return ipv - m.I0_A * (e - 1.0) - (v + i * m.Rs_ohm) / m.Rp_ohm - i;
  };
  double d = 0.0;
  // Bracket: f(lo) > 0 ≥ f(hi), widened until it holds.
  double lo = (v > 0 ? -v / m.Rs_ohm : 0.0) - 1.0, hi = ipv + 1.0;
  for (int i = 0; i < 200 && !(f(lo, d) > 0.0); ++i) lo -= 2.0 * (std::fabs(lo) + 1.0);
  for (int i = 0; i < 200 && !(f(hi, d) <= 0.0); ++i) hi += 2.0 * (std::fabs(hi) + 1.0);
  double x = (have_guess && guess > lo && guess < hi) ? guess : 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double fx = f(x, d);
    if (fx > 0.0) lo = x;
    else hi = x;
    if (fx == 0.0) return x;
    double next = x - fx / d;
    if (!std::isfinite(next) || !(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - x) <= 1e-13 * (1.0 + std::fabs(x))) return next;
    x = next;
  }
  return x;
}

double PvArray::current(double v_V, double G) const {
  const double ipv = module_.Ipv_A * G / kStcIrradiance_W_m2;
  return np_ * module_current(v_V / ns_, ipv, 0.0, false);
}

double PvArray::current(double v_V, double G, double i_guess_A) const {
  const double ipv = module_.Ipv_A * G / kStcIrradiance_W_m2;
  return np_ * module_current(v_V / ns_, ipv, i_guess_A / np_, true);
}

double PvArray::conductance(double v_V, double, double i_A) const {
  const PvModuleParams& m = module_;
  const double vm = v_V / ns_, im = i_A / np_;
  const double e = std::exp((vm + im * m.Rs_ohm) / vta_);
  const double df_dv = -m.I0_A / vta_ * e - 1.0 / m.Rp_ohm;
  const double df_di = -m.I0_A * m.Rs_ohm / vta_ * e - m.Rs_ohm / m.Rp_ohm - 1.0;
  return -(df_dv / df_di) * np_ / ns_;
}

double PvArray::open_circuit_voltage(double G) const {
  const PvModuleParams& m = module_;
  const double ipv = m.Ipv_A * G / kStcIrradiance_W_m2;
  // I = 0: g(V) = Ipv - I0 (exp(V/Vta) - 1) - V/Rp, decreasing; g(hi) ≤ 0 at the root of the diode term.
  double lo = 0.0, hi = vta_ * std::log1p(ipv / m.I0_A);
  auto g = [&](double v) { return ipv - m.I0_A * std::expm1(v / vta_) - v / m.Rp_ohm; };
  double x = hi;
  for (int it = 0; it < 200; ++it) {
    const double gx = g(x);
    if (gx > 0.0) lo = x;
    else hi = x;
    const double dg = -m.I0_A / vta_ * std::exp(x / vta_) - 1.0 / m.Rp_ohm;
    double next = x - gx / dg;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - x) <= 1e-14 * (1.0 + x)) {
      x = next;
      break;
    }
    x = next;
  }
  return x * ns_;
}

double PvArray::short_circuit_current(double G) const { return current(0.0, G); }

PvPoint PvArray::max_power_point(double G) const {
  // P(V) = V I(V) is unimodal on [0, Voc]: golden-section search.
  double a = 0.0, b = open_circuit_voltage(G);
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - r * (b - a), d = a + r * (b - a);
  double pc = c * current(c, G), pd = d * current(d, G);
  while (b - a > 1e-10 * (1.0 + b)) {
    if (pc > pd) {
      b = d;
      d = c;
      pd = pc;
      c = b - r * (b - a);
      pc = c * current(c, G);
    } else {
      a = c;
      c = d;
      pc = pd;
      d = a + r * (b - a);
      pd = d * current(d, G);
    }
  }
  PvPoint p;
  p.v_V = 0.5 * (a + b);
  p.i_A = current(p.v_V, G);
  p.p_W = p.v_V * p.i_A;
  return p;
}

}  // namespace boostdesign
