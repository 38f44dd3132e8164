#include "controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace boostdesign {

namespace {

using Eigen::MatrixXd;

// Relative deviation of a node list from the uniform grid it spans.
bool is_uniform(const std::vector<double>& nodes) {
  if (nodes.size() <= 2) return true;
  const double step = (nodes.back() - nodes.front()) / static_cast<double>(nodes.size() - 1);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const double expected = nodes.front() + step * static_cast<double>(i);
    if (std::fabs(nodes[i] - expected) > 1e-12 * (std::fabs(nodes.back()) + std::fabs(step))) return false;
  }
  return true;
}

}  // namespace

EstimatorForm SwitchingController::configured_form(const Design& design) {
  return design.config.estimator.r >= 1 ? EstimatorForm::Filtered : EstimatorForm::Basic;
}

SwitchingController::SwitchingController(const Design& design, EstimatorForm form) : form_(form) {
  const Config& cfg = design.config;
  T_ = cfg.simulation.controller_period_s;
  if (!(T_ > 0.0)) throw std::invalid_argument("SwitchingController: controller period must be > 0");
  // The design's own realization when it is the one asked for; else the same function anew.
  const bool basic = form_ == EstimatorForm::Basic;
  const bool reuse = !basic && design.realization.period_s == T_ && design.realization.estimator.r == cfg.estimator.r;
  const ControllerRealization fresh = reuse ? ControllerRealization{} : realize_controller(design, T_, basic);
  const ControllerRealization& rz = reuse ? design.realization : fresh;

  M_[0] = rz.PD(0, 0);
  M_[1] = rz.PD(0, 1);
  M_[2] = rz.PD(1, 0);
  M_[3] = rz.PD(1, 1);
  vo_ref_ = rz.vo_ref_V;
  inv_Ro_ = rz.inv_Ro_per_ohm;
  p1_floor_ = rz.p1_floor_V;
  loss_ = rz.loss;
  r_C_ = rz.loss.r_C_ohm;
  inv_rho_ = 1.0 / rz.loss.rho;
  v_shift_ = rz.loss.v_rect_V;
  iload_shift_ = v_shift_ * inv_Ro_;
  dead_fraction_ = rz.loss.dead_fraction;
  v_dead_ = rz.loss.v_dead_V;
  r_dead_ = rz.loss.r_dead_ohm;
  measurement_map_ = r_C_ != 0.0 || v_shift_ != 0.0;
  p_known_ = nominal_parameters(cfg.circuit);
  h_scheduled_ = rz.h_scheduled;
  h_nominal_ = rz.h_nominal;
  vo_offset_nominal_ = rz.vo_offset_nominal_V;
  stall_samples_ = rz.stall_samples;
  dither_rel_ = rz.dither_rel;
  shaping_ = rz.dither_rel > 0.0;  // the calibrated sampled comparator (realization.hpp)
  delay_periods_ = decision_delay_periods(cfg);

  const HysteresisSchedule& sch = rz.schedule;
  if (h_scheduled_) {
    const int nv = static_cast<int>(sch.vin_V.size()), ni = static_cast<int>(sch.iload_A.size());
    if (nv < 1 || ni < 1 || nv > kMaxGrid || ni > kMaxGrid || sch.h.size() != static_cast<size_t>(nv * ni) ||
        sch.vo_offset.size() != sch.h.size())
      throw std::invalid_argument("SwitchingController: hysteresis schedule of unsupported size");
    if (!is_uniform(sch.vin_V) || !is_uniform(sch.iload_A))
      throw std::invalid_argument("SwitchingController: hysteresis schedule grid is not uniform");
    vin_lo_ = sch.vin_V.front();
    vin_hi_ = sch.vin_V.back();
    iload_lo_ = sch.iload_A.front();
    iload_hi_ = sch.iload_A.back();
    std::copy(sch.vin_V.begin(), sch.vin_V.end(), vin_nodes_.begin());
    std::copy(sch.iload_A.begin(), sch.iload_A.end(), iload_nodes_.begin());
    n_cell_vin_ = std::max(nv - 1, 1);
    n_cell_iload_ = std::max(ni - 1, 1);
    // A single node: inverse spacing 0, fraction always 0.
    inv_dvin_ = nv > 1 ? (nv - 1) / (sch.vin_V.back() - sch.vin_V.front()) : 0.0;
    inv_diload_ = ni > 1 ? (ni - 1) / (sch.iload_A.back() - sch.iload_A.front()) : 0.0;
    auto bilinear_cells = [&](const std::vector<double>& table, std::vector<double>& out) {
      out.assign(static_cast<size_t>(4 * n_cell_vin_ * n_cell_iload_), 0.0);
      auto node = [&](int i, int j) {
        return table[static_cast<size_t>(std::min(i, nv - 1) * ni + std::min(j, ni - 1))];
      };
      for (int i = 0; i < n_cell_vin_; ++i)
        for (int j = 0; j < n_cell_iload_; ++j) {
          const double h00 = node(i, j), h10 = node(i + 1, j), h01 = node(i, j + 1), h11 = node(i + 1, j + 1);
          double* cc = &out[static_cast<size_t>(4 * (i * n_cell_iload_ + j))];
          cc[0] = h00;
          cc[1] = h10 - h00;
          cc[2] = h01 - h00;
          cc[3] = h11 - h10 - h01 + h00;
        }
    };
    bilinear_cells(sch.h, cells_);
    bilinear_cells(sch.vo_offset, offset_cells_);
  }

  if (form_ == EstimatorForm::None) {
    if (rz.slow.split) {
      use_multirate(rz.slow);  // the calibration runs the split as the firmware does
      return;
    }
    init(p_known_(0), p_known_(1));
    return;
  }

  const EstimatorRealization& e = rz.estimator;
  continuous_ = e;
  const SampledEstimator& sd = rz.sampled;
  const Eigen::Index n = e.F.rows();
  if (n > kMaxStates) throw std::invalid_argument("SwitchingController: estimator too large");
  n_ = static_cast<int>(n);
  m_ = e.m;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      Fd_[static_cast<size_t>(i * n + j)] = sd.Phi_minus_I(i, j);
      Fd_cm_[static_cast<size_t>(j * n + i)] = sd.Phi_minus_I(i, j);
    }
    for (Eigen::Index j = 0; j < 2; ++j) {
      const size_t k = static_cast<size_t>(2 * i + j);
      Ep0_[k] = sd.E_prev[0](i, j);
      Ep1_[k] = sd.E_prev[1](i, j);
      dEp_[k] = Ep1_[k] - Ep0_[k];
      Ec0_[k] = sd.E_curr[0](i, j);
      Ec1_[k] = sd.E_curr[1](i, j);
      dEc_[k] = Ec1_[k] - Ec0_[k];
      Init_[k] = e.init_x(i, j);
      init_p_[k] = e.init_p(i, j);
    }
    Cxi_[static_cast<size_t>(i)] = e.H(0, i);
    Cxi_[static_cast<size_t>(kMaxStates + i)] = e.H(1, i);
  }
  dcm_ = sd.dcm;
  if (dcm_) {
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) Fd_dcm_[static_cast<size_t>(i * n + j)] = sd.Phi_minus_I_dcm(i, j);
      for (Eigen::Index j = 0; j < 2; ++j) {
        Ep_dcm_[static_cast<size_t>(2 * i + j)] = sd.E_prev_dcm(i, j);
        Ec_dcm_[static_cast<size_t>(2 * i + j)] = sd.E_curr_dcm(i, j);
      }
    }
    ramp_iL_ = sd.ramp_iL;
    ramp_z_ = sd.ramp_z;
    ramp_p1_ = sd.ramp_p1;
    dcm_threshold_ = sd.dcm_iL_threshold_A;
  }
  Dxi_ = {e.J(0, 0), e.J(0, 1), e.J(1, 0), e.J(1, 1)};
  feedthrough_ = e.J.cwiseAbs().maxCoeff() > 0.0;
  for (int r2 = 0; r2 < 2; ++r2) {  // a unit row of Cξ selects one state exactly
    int idx = -1, nonzero = 0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (e.H(r2, j) != 0.0) {
        ++nonzero;
        idx = e.H(r2, j) == 1.0 ? static_cast<int>(j) : -2;
      }
    select_[r2] = (nonzero == 1 && idx >= 0) ? idx : -1;
  }
  if (select_[0] < 0 || select_[1] < 0) select_[0] = select_[1] = -1;
  if (rz.slow.split) {
    use_multirate(rz.slow);
    return;
  }
  init(p_known_(0), p_known_(1));
}

void SwitchingController::use_multirate(const SlowPath& slow) {
  if (slow.divider < 1) throw std::invalid_argument("SwitchingController: the slow divider must be at least 1");
  if (form_ != EstimatorForm::None) {
    const Eigen::Index n = n_;
    if (slow.PhiN_minus_I.rows() != n || slow.W_all.rows() != n)
      throw std::invalid_argument("SwitchingController: slow-path tables of another estimator");
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) FdN_[static_cast<size_t>(i * n + j)] = slow.PhiN_minus_I(i, j);
      for (Eigen::Index j = 0; j < 2; ++j) {
        const size_t k = static_cast<size_t>(2 * i + j);
        W_all_[k] = slow.W_all(i, j);
        W_ends_[k] = slow.W_ends(i, j);
        W_prev1_[k] = slow.W_prev1(i, j);
        W_curr1_[k] = slow.W_curr1(i, j);
      }
    }
  }
  split_ = true;
  divider_ = slow.divider;
  stall_blocks_ = slow.stall_blocks;
  init(p_known_(0), p_known_(1));
}

void SwitchingController::publish() {
  double offset = vo_offset_nominal_;
  const double h = h_scheduled_ ? lookup_h(p_hat_[0], p_hat_[1], offset) : h_nominal_;
  const double vo_r = vo_ref_ + offset;
  const double Io = vo_r * inv_Ro_ + p_hat_[1];
  const double u = equivalent_input_voltage(loss_, p_hat_[0], p_hat_[1], vo_r, Io);
  const double p1c = u > p1_floor_ ? u : p1_floor_;
  const double iL_num = vo_r * Io;
  dither_ ^= dither_ << 13;  // xorshift32, one word per slow period
  dither_ ^= dither_ >> 17;
  dither_ ^= dither_ << 5;
  const double h_band = h * (1.0 + dither_rel_ * (static_cast<double>(dither_) * 0x1p-32 - 0.5)) * p1c;
  const double vrp = vo_r * p1c;
  next_.a_iL2 = p1c * M_[0];
  next_.a_iLvo = p1c * (M_[1] + M_[2]);
  next_.a_vo2 = p1c * M_[3];
  next_.b_iL = iL_num * M_[0] + vrp * M_[2];
  next_.b_vo = iL_num * M_[1] + vrp * M_[3];
  next_.h_band = h_band;
  next_.h = idle_blocks_ >= stall_blocks_ ? 0.0 : h_band;
  next_.p1c = p1c;
  next_.iL_num = iL_num;
  next_.vo_r = vo_r;
  next_.h_unscaled = h;
  published_ = true;
}

void SwitchingController::block_end(double iL_A, double vo_V) {
  count_ = divider_;
  if (published_) {
    live_ = next_;
    if (acc_.switched) live_.h = live_.h_band;  // the loop is running: no stall on old news
    published_ = false;
    p1c_ = live_.p1c;
    iL_num_ = live_.iL_num;
    vo_r_ = live_.vo_r;
    h_ = live_.h_unscaled;
  }
  done_ = acc_;
  done_.x_end[0] = iL_A;
  done_.x_end[1] = vo_V;
  done_.sigma_end = applied_;
  acc_ = Block{};
}

void SwitchingController::slow_update() {
  const Block& b = done_;
  if (form_ != EstimatorForm::None) {
    const int n = n_;
    if (!started_) {
      start(b.x_end[0], b.x_end[1]);
    } else {
      // The block's sums as SlowPath (realization.hpp) weighs them.
      double S_all[2], ends[2], S_prev1[2], S_curr1[2];
      for (int j = 0; j < 2; ++j) {
        S_all[j] = b.sum[0][j] + b.sum[1][j];
        ends[j] = x_first_[j] - b.x_end[j];
        const double rise = b.rise[j] + (b.sigma_end ? b.x_end[j] : 0.0) - (sigma_first_ ? x_first_[j] : 0.0);
        S_curr1[j] = b.sum[1][j];
        S_prev1[j] = S_curr1[j] - rise;
      }
      double next[kMaxStates];
      for (int i = 0; i < n; ++i) {
        double acc = 0.0;
        for (int j = 0; j < 2; ++j) {
          const size_t k = static_cast<size_t>(2 * i + j);
          acc += W_all_[k] * S_all[j] + W_ends_[k] * ends[j] + W_prev1_[k] * S_prev1[j] + W_curr1_[k] * S_curr1[j];
        }
        for (int l = 0; l < n; ++l) acc += FdN_[static_cast<size_t>(i * n + l)] * xi_[static_cast<size_t>(l)];
        next[i] = xi_[static_cast<size_t>(i)] + acc;
      }
      for (int i = 0; i < n; ++i) xi_[static_cast<size_t>(i)] = next[i];
    }
    double p0 = 0.0, p1 = 0.0;
    for (int j = 0; j < n; ++j) {
      p0 += Cxi_[static_cast<size_t>(j)] * xi_[static_cast<size_t>(j)];
      p1 += Cxi_[static_cast<size_t>(kMaxStates + j)] * xi_[static_cast<size_t>(j)];
    }
    if (feedthrough_) {
      p0 += Dxi_[0] * b.x_end[0] + Dxi_[1] * b.x_end[1];
      p1 += Dxi_[2] * b.x_end[0] + Dxi_[3] * b.x_end[1];
    }
    p_hat_[0] = p0;
    p_hat_[1] = iload_shift_ != 0.0 ? p1 + iload_shift_ : p1;
    if (dead_fraction_ != 0.0) correct_dead_time(b.x_end[0], b.x_end[1]);
  }
  x_first_[0] = b.x_end[0];
  x_first_[1] = b.x_end[1];
  sigma_first_ = b.sigma_end;
  idle_blocks_ = b.switched ? 0 : std::min(idle_blocks_ + 1, stall_blocks_);
  publish();
}

void SwitchingController::select_cell(double vin_V, double iload_A) const {
  // (vin, iLoad) is inside the box; the truncated grid position picks the cell.
  const int ia = std::min(static_cast<int>((vin_V - vin_lo_) * inv_dvin_), n_cell_vin_ - 1);
  const int ib = std::min(static_cast<int>((iload_A - iload_lo_) * inv_diload_), n_cell_iload_ - 1);
  const int nv = inv_dvin_ > 0.0 ? n_cell_vin_ + 1 : 1, ni = inv_diload_ > 0.0 ? n_cell_iload_ + 1 : 1;
  cell_.vin0 = vin_nodes_[static_cast<size_t>(ia)];
  cell_.vin1 = vin_nodes_[static_cast<size_t>(std::min(ia + 1, nv - 1))];
  cell_.iload0 = iload_nodes_[static_cast<size_t>(ib)];
  cell_.iload1 = iload_nodes_[static_cast<size_t>(std::min(ib + 1, ni - 1))];
  const size_t at = static_cast<size_t>(4 * (ia * n_cell_iload_ + ib));
  std::copy(&cells_[at], &cells_[at] + 4, cell_.c);
  std::copy(&offset_cells_[at], &offset_cells_[at] + 4, cell_.o);
}

void SwitchingController::init(double vin0_V, double iload0_A) {
  if (form_ == EstimatorForm::None) {
    vin0_V = p_known_(0);
    iload0_A = p_known_(1);
  }
  p_hat_[0] = vin0_V;
  p_hat_[1] = iload0_A;
  xi0_.fill(0.0);
  for (int i = 0; i < n_; ++i)
    xi0_[static_cast<size_t>(i)] = init_p_[static_cast<size_t>(2 * i)] * vin0_V +
                                   init_p_[static_cast<size_t>(2 * i + 1)] * (iload0_A - iload_shift_);
  xi_ = xi0_;
  started_ = false;
  x_prev_[0] = x_prev_[1] = 0.0;
  sigma_ = 0;
  sigma_held_ = 0;
  decisions_ = 0;
  applied_ = 0;
  duty_ = 0.0;
  s_scaled_ = 0.0;
  since_switch_ = stall_samples_;  // full: the first decision has no band
  dither_ = controller_defaults::kDitherSeed;
  center_ = mean_error_up_ = mean_error_down_ = 0.0;
  update_equilibrium();
  h_scaled_ = h_band_scaled_ = h_ * p1c_;
  if (split_) {
    // The first sample ends a block of its own: it primes the estimator (one sample, no period).
    acc_ = Block{};
    done_ = Block{};
    count_ = 1;
    idle_blocks_ = stall_blocks_;  // full: the first decisions have no band
    x_first_[0] = x_first_[1] = 0.0;
    sigma_first_ = 0;
    publish();
    live_ = next_;
    published_ = false;
  }
}

}  // namespace boostdesign
