// Exact plant propagation and the drives of the simulation loop (sim_loop.hpp).
#include <algorithm>
#include <cmath>

#include "sim_loop.hpp"

namespace boostdesign {

void affine_exponential(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                        Eigen::MatrixXd& Phi, Eigen::MatrixXd& Gam) {
  affine_expm1(A, B, t, Phi, Gam);
  Phi += Eigen::MatrixXd::Identity(A.rows(), A.cols());
}

int series_terms(double rho) {
  if (!(rho >= 0.0) || rho > 4.0) return -1;
  if (rho == 0.0) return 1;
  double term = rho;  // ρ^{J+1}/(J+1)! for J = 0
  for (int J = 1; J <= ExactModes<2>::kMaxTerms; ++J) {
    term *= rho / (J + 1);
    const double ratio = rho / (J + 2);
    if (ratio < 1.0 && term / (1.0 - ratio) <= 1e-17) return J;
  }
  return -1;
}

ExactModes<2> converter_modes(const Circuit& c, double Ts) { return converter_modes(c, Ts, c.Ro_ohm.nominal); }

ExactModes<2> converter_modes(const Circuit& c, double Ts, double Ro_ohm) {
  std::array<ExactModes<2>::Mode, ExactModes<2>::kMaxModes> m;
  const int count = c.parasitics.t_dead_s > 0.0 ? 5 : (c.parasitics.rectifier == Rectifier::Diode ? 3 : 2);
  for (int k = 0; k < count; ++k)
    m[static_cast<size_t>(k)] = {mode_matrix(c, k, Ro_ohm), mode_input_matrix(c, k, Ro_ohm), mode_offset(c, k)};
  return ExactModes<2>(m, count, Ts);
}

PlantOutput plant_output(const Circuit& c, double Ro_ohm) {
  PlantOutput po;
  po.r_C_ohm = c.parasitics.r_C_ohm;
  po.rho = Ro_ohm / (Ro_ohm + po.r_C_ohm);
  po.diode = c.parasitics.rectifier == Rectifier::Diode;
  po.t_dead_s = po.diode ? 0.0 : c.parasitics.t_dead_s;  // the config refuses a dead time with a diode
  po.v_f_V = po.diode || po.t_dead_s > 0.0 ? c.parasitics.v_f_V : 0.0;
  po.events = po.diode || po.t_dead_s > 0.0;
  return po;
}

ExactModes<3> pv_converter_modes(const Circuit& c, double Cin_F, double Ts) {
  return pv_converter_modes(c, Cin_F, Ts, c.Ro_ohm.nominal);
}

ExactModes<3> pv_converter_modes(const Circuit& c, double Cin_F, double Ts, double Ro_ohm) {
  Eigen::Matrix3d A[2];
  for (int s = 0; s < 2; ++s) {
    const double off = s ? 0.0 : 1.0;
    A[s] << 0.0, -off / c.L_H, 1.0 / c.L_H,                        // L iL' = vin - (1-σ) vo
        off / c.C_F, -1.0 / (Ro_ohm * c.C_F), 0.0,               // C vo' = (1-σ) iL - vo/Ro - iLoad
        -1.0 / Cin_F, 0.0, 0.0;                                  // Cin vin' = i_pv - iL
  }
  Eigen::Matrix<double, 3, 2> B;
  B << 0.0, 0.0, 0.0, -1.0 / c.C_F, 1.0 / Cin_F, 0.0;
  return ExactModes<3>(A[0], A[1], B, Ts);
}

std::vector<ProfilePiece> profile_pieces(const Profile& p, double Ts, long n_steps) {
  std::vector<ProfilePiece> out;
  const auto& pts = p.points;
  for (size_t i = 0; i < pts.size(); ++i) {
    const long k0 = std::lround(pts[i].t_s / Ts);
    const long k1 = (i + 1 < pts.size()) ? std::lround(pts[i + 1].t_s / Ts) : std::max(n_steps, k0 + 1);
    if (k1 <= k0) continue;
    ProfilePiece q;
    q.k0 = k0;
    q.k1 = k1;
    if (i + 1 < pts.size() && pts[i + 1].ramp) {
      q.slope_per_step = (pts[i + 1].value - pts[i].value) / static_cast<double>(k1 - k0);
      q.v_mid0 = pts[i].value + 0.5 * q.slope_per_step;
    } else {
      q.v_mid0 = pts[i].value;
    }
    out.push_back(q);
  }
  if (out.empty()) out.push_back({0, std::max(n_steps, 1L), pts.empty() ? 0.0 : pts.back().value, 0.0});
  return out;
}

ProfileDrive::ProfileDrive(const Scenario& sc, const Circuit& c, double Ts, long n_steps, double Ro_ohm)
    : modes_(converter_modes(c, Ts, Ro_ohm)),
      vin_(profile_pieces(sc.vin, Ts, n_steps)),
      iload_(profile_pieces(sc.iload, Ts, n_steps)) {}

PvBatteryDrive::PvBatteryDrive(const Scenario& sc, const Circuit& c, double Ts, double Ro_ohm)
    : modes_(pv_converter_modes(c, sc.pv.Cin_F, Ts, Ro_ohm)), sc_(&sc), Ts_(Ts), battery_(sc.pv.battery, sc.pv.soc0) {
  v_bat_ = battery_.voltage(0.0);
}

void PvBatteryDrive::update(long k, const VecN& x) {
  const PvBatterySetup& pv = sc_->pv;
  const double t_mid = (static_cast<double>(k) + 0.5) * Ts_;
  // Irradiance, linear between profile points (index advanced incrementally).
  const auto& ts = pv.irradiance.t_s;
  const auto& gs = pv.irradiance.G_W_m2;
  while (irr_i_ + 1 < ts.size() && t_mid >= ts[irr_i_ + 1]) ++irr_i_;
  if (irr_i_ + 1 < ts.size())
    G_ = gs[irr_i_] + (gs[irr_i_ + 1] - gs[irr_i_]) * (t_mid - ts[irr_i_]) / (ts[irr_i_ + 1] - ts[irr_i_]);
  else
    G_ = gs.empty() ? 0.0 : gs.back();
  const double vin = x(2);
  i_pv_ = (k == 0) ? pv.array.current(vin, G_) : pv.array.current(vin, G_, i_pv_);

  // CC-CV charging current (positive into the battery), DESIGN.md §7.
  const ChargingProfile& ch = pv.charging;
  if (t_mid < ch.t_start_s) {
    i_charge_ = 0.0;
  } else if (t_mid < ch.t_cv_s) {
    i_charge_ = std::min(ch.ramp_A_per_s * (t_mid - ch.t_start_s), ch.i_cc_A);
  } else {
    if (!cv_) {
      v_cv_ = v_bat_;  // hold the terminal voltage reached at the end of constant current
      cv_ = true;
    }
    i_charge_ = -battery_.current_for_voltage(v_cv_);
  }
  v_bat_ = battery_.voltage(-i_charge_);
  const double p_bat = v_bat_ * i_charge_;
  const double vo = std::max(x(1), 1.0);  // the downstream converter needs vo > 0
  const double iload = p_bat / (ch.efficiency * vo);
  u_ << i_pv_, iload;
  p_ << vin, iload;
  battery_.advance(-i_charge_, Ts_);

  vin_min_ = std::min(vin_min_, vin);
  vin_max_ = std::max(vin_max_, vin);
  g_min_ = std::min(g_min_, G_);
  g_max_ = std::max(g_max_, G_);
  v_bat_max_ = std::max(v_bat_max_, v_bat_);
  i_bat_max_ = std::max(i_bat_max_, i_charge_);
}

PvBatteryMetrics PvBatteryDrive::metrics(const Circuit& c, double soc0) const {
  PvBatteryMetrics m;
  m.vin_min = vin_min_;
  m.vin_max = vin_max_;
  m.vin_in_range = vin_min_ >= c.vin_V.min && vin_max_ <= c.vin_V.max;
  m.soc_start = soc0;
  m.soc_end = battery_.soc();
  m.v_bat_end = v_bat_;
  m.i_bat_end = i_charge_;
  m.v_bat_max = v_bat_max_;
  m.i_bat_max = i_bat_max_;
  m.irradiance_min = g_min_;
  m.irradiance_max = g_max_;
  return m;
}

}  // namespace boostdesign
