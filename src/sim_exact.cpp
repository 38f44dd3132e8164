// The exact event-driven engine (simulation.engine = "exact", docs/simulator.md "Exact engine"):
// the plant and the continuous estimator of one mode form one linear system w' = A w + c, which
// the engine carries from event to event on its power series (truncated below double rounding,
// so the flow is exact to rounding, as the closed form would be), locating the comparator's and
// the diodes' events on it by safeguarded root-finding, and integrating the metrics over every
// piece exactly. No time grid: the pieces end at events, at scenario and output instants, and
// where the series would need more than ExactModes<2>::kMaxTerms terms.
#include "sim_exact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "sim_loop.hpp"
#include "units.hpp"

namespace boostdesign {

namespace {

constexpr int kMaxW = 2 + SwitchingController::kMaxStates;
constexpr int kMaxTerms = ExactModes<2>::kMaxTerms;

[[noreturn]] void refuse(const std::string& what, const std::string& rule) {
  throw ConfigError("simulation.engine", "exact", what + ": " + rule);
}

// Osborne's balancing of |A| (a few sweeps): the ∞-norm of D⁻¹ A D bounds the series' terms in
// the scaled state, so the truncation is judged where the state's components are comparable.
double balanced_norm(const Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  for (int sweep = 0; sweep < 20; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      double r = 0.0, c = 0.0;
      for (Eigen::Index j = 0; j < n; ++j)
        if (j != i) {
          r += std::fabs(A(i, j)) * d(j) / d(i);
          c += std::fabs(A(j, i)) * d(i) / d(j);
        }
      if (r > 0.0 && c > 0.0) {
        const double f = std::sqrt(r / c);
        if (f < 0.9 || f > 1.1) {
          d(i) *= f;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  double norm = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double row = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) row += std::fabs(A(i, j)) * d(j) / d(i);
    norm = std::max(norm, row);
  }
  return norm;
}

// sim_loop.hpp's illinois with the closing step: the exact engine's root finder.
template <class F>
double locate_root(F&& f, double lo, double hi, double flo, double fhi, double tol) {
  return illinois(f, lo, hi, flo, fhi, tol, 0.5 * tol);
}

// The first state event of a piece of length span (docs/simulator.md "Exact engine", Events): g
// the comparator's condition and e the diode's event function at τ into the piece (due at g ≥ 0,
// e > 0), g0 and e0 their values at τ = 0 (diode false: no diode event in this mode). Probed at
// half the expected phase, at the expected phase, then in quarters of it; the first bracket with
// a sign change is located by locate_root to 1e-10 of its probe point.
struct PieceEvent {
  double tau;  // into the piece (span when none)
  int kind;    // 0: none, 1: comparator, 2: diode
};
template <class G, class E>
PieceEvent first_event(G&& g, E&& e, double g0, double e0, bool diode, double span, double expect) {
  if (g0 >= 0.0 || e0 > 0.0) return {0.0, g0 >= 0.0 ? 1 : 2};
  double lo = 0.0, g_lo = g0, e_lo = e0;
  for (int probe = 0; lo < span; ++probe) {
    const double hi = std::min(span, lo + (probe <= 1 ? 0.5 : 0.25) * expect);
    const double g_hi = g(hi);
    const double e_hi = diode ? e(hi) : -1.0;
    if (g_hi >= 0.0 || e_hi > 0.0) {
      const double tol = 1e-10 * hi;
      const double t_c = g_hi >= 0.0 ? locate_root(g, lo, hi, g_lo, g_hi, tol) : HUGE_VAL;
      const double t_d = e_hi > 0.0 ? locate_root(e, lo, hi, e_lo, e_hi, tol) : HUGE_VAL;
      return {std::min(t_c, t_d), t_c <= t_d ? 1 : 2};
    }
    lo = hi;
    g_lo = g_hi;
    e_lo = e_hi;
  }
  return {span, 0};
}

// Σ c_j τ^j and its derivative (Horner), j ≤ J.
double series_value(const double* c, int J, double tau) {
  double v = c[J];
  for (int j = J - 1; j >= 0; --j) v = c[j] + tau * v;
  return v;
}
double series_slope(const double* c, int J, double tau) {
  double v = J * c[J];
  for (int j = J - 1; j >= 1; --j) v = j * c[j] + tau * v;
  return v;
}

// A profile as the exact engine runs it: on [t_i, t_{i+1}) the value v_i + slope_i (t - t_i), a
// ramp to the next point or (slope 0) held; Profile::value's pieces, right-continuous at steps.
struct AffineProfile {
  std::vector<double> t, v, slope;
  size_t piece(double t_s) const {
    size_t i = 0;
    while (i + 1 < t.size() && t[i + 1] <= t_s) ++i;
    return i;
  }
  double value_at(double t_s) const {
    const size_t i = piece(t_s);
    return slope[i] == 0.0 ? v[i] : v[i] + slope[i] * (t_s - t[i]);
  }
  double slope_at(double t_s) const { return slope[piece(t_s)]; }
};
// refuse_ramps: the sampled controller's path, which steps the profile one control period at a time.
AffineProfile affine_profile(const Profile& p, const std::string& channel, bool refuse_ramps) {
  AffineProfile s;
  const std::vector<ProfilePoint>& pts = p.points;
  for (size_t i = 0; i < pts.size(); ++i) {
    const ProfilePoint& pt = pts[i];
    if (refuse_ramps && pt.ramp && i > 0)
      refuse("a ramp in the " + channel + " profile (to t = " + format_number(pt.t_s) + " s) with a control rate",
             "the exact engine's sampled controller runs piecewise-constant profiles (one exact map a control "
             "period); ramps run on its continuous loop (no firmware.f_ctrl or simulation.controller_period), or "
             "use engine \"event-located\"");
    if (s.t.empty() && pt.t_s > 0.0) {  // held at the first value from t = 0 (Profile::value)
      s.t.push_back(0.0);
      s.v.push_back(pt.value);
      s.slope.push_back(0.0);
    }
    s.t.push_back(pt.t_s);
    s.v.push_back(pt.value);
    const bool ramp_next = i + 1 < pts.size() && pts[i + 1].ramp;
    s.slope.push_back(ramp_next ? (pts[i + 1].value - pt.value) / (pts[i + 1].t_s - pt.t_s) : 0.0);
  }
  if (s.t.empty()) {
    s.t.push_back(0.0);
    s.v.push_back(0.0);
    s.slope.push_back(0.0);
  }
  return s;
}

// Per-segment metrics in continuous time, with the definitions of MetricsAccumulator (the same
// windows, blocks of whole cycles for the settling time, extremes) but exact integrals.
class ExactMetrics {
 public:
  ExactMetrics(std::vector<double> bounds, double t_end, double vo_ref, double fs_target_Hz, double steady_fraction,
               double settling_floor_rel)
      : bounds_(std::move(bounds)), t_end_(t_end), vo_ref_(vo_ref), period_(1.0 / fs_target_Hz),
        steady_fraction_(steady_fraction), floor_rel_(settling_floor_rel) {}
  // The next instant at which the metrics need a piece to end (segment or window start).
  double next_boundary() const { return next_; }
  void at_boundary(double t, long switches) {
    if (seg_ < bounds_.size() && t >= bounds_[seg_]) start_segment(t, switches);
    if (!in_window_ && t >= window_start_) {  // the open block runs on (whole cycles)
      in_window_ = true;
      w_switches0_ = switches;
    }
    update_next();
  }
  // One piece of length dt with the means of vo, iL, p̂, p over it and the extremes of vo and |iL|.
  void add(double dt, double vo_mean, double iL_mean, double p1_hat, double p2_hat, double p1, double p2,
           double vo_lo, double vo_hi, double iL_abs_hi) {
    blk_.t += dt;
    blk_.vo += vo_mean * dt;
    seg_vo_max_ = std::max(seg_vo_max_, vo_hi);
    seg_vo_min_ = std::min(seg_vo_min_, vo_lo);
    seg_iL_max_ = std::max(seg_iL_max_, iL_abs_hi);
    if (in_window_) {
      w_.t += dt;
      w_.vo += vo_mean * dt;
      w_.iL += iL_mean * dt;
      w_.p1_hat += p1_hat * dt;
      w_.p2_hat += p2_hat * dt;
      w_.p1 += p1 * dt;
      w_.p2 += p2 * dt;
      w_vo_max_ = std::max(w_vo_max_, vo_hi);
      w_vo_min_ = std::min(w_vo_min_, vo_lo);
    }
  }
  // After a piece ending at t: a 0→1 switch there (rose) closes a block of ≥ 10 target periods;
  // any block reaching 20 periods closes.
  void after_piece(double t, bool rose) {
    if ((rose && blk_.t >= 10.0 * period_ * block_scale_) || blk_.t >= 20.0 * period_ * block_scale_)
      close_block(t);
  }
  void finish(double t_stop, long switches) {
    if (open_) close_segment(t_stop, switches);
  }
  const std::vector<SegmentMetrics>& segments() const { return done_; }

 private:
  struct Sums {
    double t = 0, vo = 0, iL = 0, p1_hat = 0, p2_hat = 0, p1 = 0, p2 = 0;
  };
  void update_next() {
    const double seg_next = seg_ < bounds_.size() ? bounds_[seg_] : HUGE_VAL;
    next_ = (!in_window_ && window_start_ < seg_next) ? window_start_ : seg_next;
  }
  void start_segment(double t, long switches) {
    if (open_) close_segment(t, switches);
    t0_ = t;
    t1_ = seg_ + 1 < bounds_.size() ? bounds_[seg_ + 1] : t_end_;
    ++seg_;
    window_start_ = t1_ - steady_fraction_ * (t1_ - t0_);
    cur_ = SegmentMetrics{};
    cur_.t_start = t0_;
    cur_.t_window_start = window_start_;
    blocks_.clear();
    block_scale_ = 1.0;
    blk_ = Sums{};
    w_ = Sums{};
    w_vo_max_ = seg_vo_max_ = -HUGE_VAL;
    w_vo_min_ = seg_vo_min_ = HUGE_VAL;
    seg_iL_max_ = 0.0;
    in_window_ = false;
    seg_switches0_ = switches;
    open_ = true;
  }
  void close_block(double t) {
    if (!(blk_.t > 0.0)) return;
    const bool merged = blocks_.push(blk_.vo / blk_.t, t, blk_.t);
    blk_ = Sums{};
    if (merged) block_scale_ *= 2.0;
  }
  void close_segment(double t_stop, long switches) {
    close_block(t_stop);
    cur_.t_end = t_stop;
    cur_.switch_count = switches - seg_switches0_;
    const bool any = seg_vo_max_ >= seg_vo_min_;
    cur_.vo_peak = any ? seg_vo_max_ : NAN;
    cur_.vo_min = any ? seg_vo_min_ : NAN;
    cur_.iL_peak = any ? seg_iL_max_ : NAN;
    if (in_window_ && w_.t > 0.0) {
      const double T = w_.t;
      cur_.vo_mean = w_.vo / T;
      cur_.vo_error = cur_.vo_mean - vo_ref_;
      cur_.vo_ripple_pp = w_vo_max_ - w_vo_min_;
      cur_.iL_mean = w_.iL / T;
      cur_.fs_avg = static_cast<double>(switches - w_switches0_) / (2.0 * T);
      cur_.p1_hat_error = (w_.p1_hat - w_.p1) / T;
      cur_.p2_hat_error = (w_.p2_hat - w_.p2) / T;
      cur_.vin_mean = w_.p1 / T;
      cur_.iload_mean = w_.p2 / T;
      // The step engines' settling rule; times in seconds, compared with a rounding margin.
      const double last_out = blocks_.last_outside_band(cur_.vo_mean, t0_, window_start_ * (1.0 - 1e-12),
                                                        10.0 * period_ * block_scale_ * (1.0 - 1e-9),
                                                        floor_rel_ * vo_ref_);
      cur_.settling_time = last_out - t0_;
      cur_.settled = last_out <= window_start_;
    } else {
      cur_.vo_mean = cur_.vo_error = cur_.vo_ripple_pp = cur_.iL_mean = cur_.fs_avg = NAN;
      cur_.p1_hat_error = cur_.p2_hat_error = cur_.vin_mean = cur_.iload_mean = NAN;
      cur_.settling_time = NAN;
      cur_.settled = false;
    }
    done_.push_back(cur_);
    open_ = false;
  }

  std::vector<double> bounds_;
  double t_end_, vo_ref_, period_, steady_fraction_, floor_rel_;
  size_t seg_ = 0;
  bool open_ = false, in_window_ = false;
  double t0_ = 0, t1_ = 0, window_start_ = 0, next_ = 0, block_scale_ = 1.0;
  long seg_switches0_ = 0, w_switches0_ = 0;
  SegmentMetrics cur_;
  Sums blk_, w_;
  double w_vo_max_ = -HUGE_VAL, w_vo_min_ = HUGE_VAL, seg_vo_max_ = -HUGE_VAL, seg_vo_min_ = HUGE_VAL, seg_iL_max_ = 0;
  SettlingBlocks<double> blocks_{4096};
  std::vector<SegmentMetrics> done_;
};

// The engine for a joint state of NW components (2: the plant alone, p̂ fixed; Dynamic: the
// plant and the estimator, at most kMaxW).
// The largest ρ = ‖A‖ τ for which J series terms are exact to rounding (series_terms), J = 1 …
// kMaxTerms: the term count of a piece is then a short table scan.
struct TermTable {
  double rho_max[kMaxTerms + 1] = {};
  TermTable() {
    for (int J = 1; J <= kMaxTerms; ++J) {
      double lo = 0.0, hi = 4.0;  // bisection on series_terms(ρ) ≤ J
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        const int need = series_terms(mid);
        if (need >= 0 && need <= J) lo = mid;
        else hi = mid;
      }
      rho_max[J] = lo;
    }
  }
  int terms(double rho) const { return terms_from(rho, 1); }
  // The same scan started at J = hint (the last piece's count: the next one is mostly the same).
  int terms_from(double rho, int hint) const {
    int J = std::min(std::max(hint, 1), kMaxTerms);
    if (J < kMaxTerms && rho <= rho_max[J]) {
      while (J > 1 && rho <= rho_max[J - 1]) --J;
      return J;
    }
    while (J < kMaxTerms && !(rho <= rho_max[J])) ++J;
    return J;
  }
  // Built once a process (1800 evaluations of series_terms): every engine shares it.
  static const TermTable& shared() {
    static const TermTable table;
    return table;
  }
};

// The engine for a joint state of NW components: 2 (the plant alone, p̂ fixed), 6 (the plant and
// the constant model's four estimator states) or Dynamic (any estimator, at most kMaxW).
template <int NW>
class ExactEngine {
 public:
  static constexpr int kMax = NW == Eigen::Dynamic ? kMaxW : NW;
  using VecW = Eigen::Matrix<double, NW, 1, 0, kMax, 1>;
  using MatW = Eigen::Matrix<double, NW, NW, 0, kMax, kMax>;
  using MatWU = Eigen::Matrix<double, NW, 2, 0, kMax, 2>;
  using RowP = Eigen::Matrix<double, 2, NW, 0, 2, kMax>;
  // What the events and metrics read of w: (iL, vC), and p̂ with an estimator.
  using Proj = std::conditional_t<NW == 2, Eigen::Vector2d, Eigen::Vector4d>;

  struct Key {  // one plant mode with one comparator σ
    bool built = false;
    MatW A;
    MatWU B;    // input u = p = [vin, iLoad]
    VecW f;
    RowP Hp;    // p̂ = Hp w + Jp u + jp (estimator)
    // The components of w that p̂ is when Hp selects two of them and Jp, jp vanish (the constant
    // model: p̂ is two of ξ's states), else -1: the projection is then a copy, not a product.
    int p_index[2] = {-1, -1};
    Eigen::Matrix2d Jp = Eigen::Matrix2d::Zero();
    Eigen::Vector2d jp = Eigen::Vector2d::Zero();
    Eigen::Vector2d dvo = Eigen::Vector2d::Zero();  // vo = dvo·x + (terms in u): the output equation's slope
    Eigen::Vector2d dvo_du = Eigen::Vector2d::Zero();  // and its slope in u (ESR: -ρ r_C on iLoad)
    double norm = 0;  // balanced ∞-norm of A, 1/s
    double max_span = HUGE_VAL;  // the longest piece of kMaxTerms - 10 terms, s
    // A's blocks as the recursion reads them: the plant's rows see the plant alone, A_m.
    Eigen::Matrix2d Ax = Eigen::Matrix2d::Zero();
    Eigen::Matrix<double, 4, 6> Ae = Eigen::Matrix<double, 4, 6>::Zero();  // rows 2-5 (NW = 6)
    // NW = 6 with the constant model's sparsity (nonzeros of rows 2-5 at most at columns
    // {0, 4}, {1, 5}, {0, 1, 2, 4}, {0, 1, 3, 5}): A as coefficient pairs, (rows 0-1) × w_0,
    // × w_1; (rows 2-3) × (w_0, w_1), × (w_4, w_5); (rows 4-5) × w_0, × w_1, × (w_2, w_3), × (w_4, w_5).
    bool paired = false;
    Eigen::Array2d pc[8];
  };

  ExactEngine(const SwitchingController& ctrl, const ExactModes<2>& modes, const PlantOutput& po, int n)
      : ctrl_(ctrl), modes_(modes), po_(po), n_(n), dim_(NW == Eigen::Dynamic ? 2 + n : NW) {
    for (int j = 1; j <= kMaxTerms + 1; ++j) inv_[j] = 1.0 / j;
  }
  ExactEngine(const ExactEngine&) = delete;  // term() points into d_
  ExactEngine& operator=(const ExactEngine&) = delete;

  int dim() const { return dim_; }
  bool estimator() const { return n_ > 0; }

  const Key& key(int mode, int sigma) {
    Key& k = keys_[mode * 2 + sigma];
    if (!k.built) build(k, mode, sigma);
    return k;
  }

  // Series of w(τ) from w with the constant drive c = B u + f: d_0 = w, d_1 = A w + c,
  // d_j = A d_{j-1} / j, exact to rounding for τ ≤ span; and its projection on (iL, vC, p̂).
  void series(const Key& k, const VecW& w, const Eigen::Vector2d& u, double span) {
    series_terms_of<false>(k, w, u, span);
  }
  // The same on a ramp, u(τ) = u + du τ: w' = A w + B u + f + B du τ adds B du to 2 d_2, so
  // d_2 = (A d_1 + B du) / 2 and the terms after it follow from d_2 as before (at least 2 terms).
  void series(const Key& k, const VecW& w, const Eigen::Vector2d& u, const Eigen::Vector2d& du, double span) {
    if (&k != slope_key_ || du != slope_du_) {
      half_slope_drive_ = (k.B * du) * 0.5;
      slope_x_ = k.B.template topRows<2>() * du;
      slope_key_ = &k;
      slope_du_ = du;
    }
    series_terms_of<true>(k, w, u, span);
  }
  // d(iL, vC)/dt at the plant state x: A_m x + B_m u + f_m of the last series; on a ramp at τ into
  // the piece, + B_m du τ.
  Eigen::Vector2d plant_slope(const Key& k, const Eigen::Vector2d& x) const { return k.Ax * x + drive_x_; }
  Eigen::Vector2d plant_slope(const Key& k, const Eigen::Vector2d& x, double tau) const {
    return k.Ax * x + drive_x_ + slope_x_ * tau;
  }

 private:
  template <bool kRamp>
  void series_terms_of(const Key& k, const VecW& w, const Eigen::Vector2d& u, double span) {
    int& hint = J_hint_[&k - keys_];  // per mode and σ: the two phases need different counts
    J_ = hint = terms_.terms_from(k.norm * span, hint);
    if constexpr (kRamp) J_ = std::max(J_, 2);
    if (&k != drive_key_ || u != drive_u_) {  // the drive changes with the mode and the profile only
      drive_ = k.B * u + k.f;
      drive_x_ = k.B.template topRows<2>() * u + k.f.template head<2>();
      drive_key_ = &k;
      drive_u_ = u;
    }
    d_[0] = w;
    if constexpr (NW == 6) {
      if (k.paired) {
        series_paired<kRamp>(k, w);
        project<kRamp>(k, u);
        return;
      }
      // A = [[A_m, 0], [B_σ C_y, F]]: the plant's rows need only its own 2×2 block.
      d_[1].template head<2>().noalias() = k.Ax * w.template head<2>();
      d_[1].template head<2>() += drive_x_;
      d_[1].template tail<4>().noalias() = k.Ae * w;
      d_[1].template tail<4>().noalias() += k.B.template bottomRows<4>() * u;
      d_[1].template tail<4>() += k.f.template tail<4>();
      for (int j = 2; j <= J_; ++j) {
        d_[j].template head<2>().noalias() = (k.Ax * d_[j - 1].template head<2>()) * inv_[j];
        d_[j].template tail<4>().noalias() = (k.Ae * d_[j - 1]) * inv_[j];
        if constexpr (kRamp)
          if (j == 2) d_[2] += half_slope_drive_;
      }
    } else {
      d_[1].noalias() = k.A * w;
      d_[1].noalias() += k.B * u;
      d_[1] += k.f;
      for (int j = 2; j <= J_; ++j) {
        d_[j].noalias() = k.A * d_[j - 1];
        d_[j] *= inv_[j];
        if constexpr (kRamp)
          if (j == 2) d_[2] += half_slope_drive_;
      }
    }
    project<kRamp>(k, u);
  }

 public:
  // The projection's terms are read in place where they are w's first components: the plant
  // alone, or the constant model with p̂ = (ξ_0, ξ_1) = (w_2, w_3).
  template <bool kRamp>
  void project(const Key& k, const Eigen::Vector2d& u) {
    if constexpr (NW == 2) {
      proj_at(d_[0].data(), NW);
    } else if (NW == 6 && k.p_index[0] == 2 && k.p_index[1] == 3) {
      proj_at(d_[0].data(), NW);
    } else {
      if (k.p_index[0] >= 0) {
        const int i0 = k.p_index[0], i1 = k.p_index[1];
        for (int j = 0; j <= J_; ++j) {
          Proj& pj = proj_[j];
          const VecW& dj = d_[j];
          pj(0) = dj(0);
          pj(1) = dj(1);
          pj(2) = dj(i0);
          pj(3) = dj(i1);
        }
      } else {
        for (int j = 0; j <= J_; ++j) {
          proj_[j].template head<2>() = d_[j].template head<2>();
          proj_[j].template tail<2>().noalias() = k.Hp * d_[j];
        }
        proj_[0].template tail<2>() += k.Jp * u + k.jp;
        if constexpr (kRamp) proj_[1].template tail<2>() += k.Jp * slope_du_;
      }
      proj_at(proj_[0].data(), kProj);
    }
  }
  // The constant model's recursion on its sparsity (Key::paired): w's components in pairs
  // (iL, vC), (ξ_0, ξ_1), (ξ_2, ξ_3), each pair a product of coefficient pairs with a pair of d_{j-1}
  // (7 products of pairs a term instead of the dense 28 products).
  template <bool kRamp>
  void series_paired(const Key& k, const VecW& w) {
    using P2 = Eigen::Array2d;
    const VecW& c = drive_;
    auto next = [&](const double* p, double* q, double scale, const double* add) {
      const P2 x = Eigen::Map<const P2>(p), e01 = Eigen::Map<const P2>(p + 2), e23 = Eigen::Map<const P2>(p + 4);
      P2 q01 = k.pc[0] * x(0) + k.pc[1] * x(1);
      P2 q23 = k.pc[2] * x + k.pc[3] * e23;
      P2 q45 = k.pc[4] * x(0) + k.pc[5] * x(1) + k.pc[6] * e01 + k.pc[7] * e23;
      if (add) {
        q01 += Eigen::Map<const P2>(add);
        q23 += Eigen::Map<const P2>(add + 2);
        q45 += Eigen::Map<const P2>(add + 4);
      } else {
        q01 *= scale;
        q23 *= scale;
        q45 *= scale;
      }
      Eigen::Map<P2> out01(q), out23(q + 2), out45(q + 4);
      out01 = q01;
      out23 = q23;
      out45 = q45;
    };
    next(w.data(), d_[1].data(), 1.0, c.data());
    for (int j = 2; j <= J_; ++j) {
      next(d_[j - 1].data(), d_[j].data(), inv_[j], nullptr);
      if constexpr (kRamp)
        if (j == 2) d_[2] += half_slope_drive_;
    }
  }
  // The projection's term j (iL, vC and, with an estimator, p̂), its terms S doubles apart.
  template <int S = 0>
  Eigen::Map<const Proj, Eigen::Aligned16> term(int j) const {
    return Eigen::Map<const Proj, Eigen::Aligned16>(proj_base_ + j * (S > 0 ? S : proj_stride_));
  }
  VecW eval(double tau) const {
    VecW v = d_[J_];
    for (int j = J_ - 1; j >= 0; --j) v = d_[j] + tau * v;
    return v;
  }
  // (iL, vC) and, with an estimator, (p̂1, p̂2) at τ.
  Proj eval_proj(double tau) const {
    return proj_stride_ == kInPlace ? eval_proj_strided<kInPlace>(tau) : eval_proj_strided<kProj>(tau);
  }
  template <int S>
  Proj eval_proj_strided(double tau) const {
    Proj v = term<S>(J_);
    for (int j = J_ - 1; j >= 0; --j) v = term<S>(j) + tau * v;
    return v;
  }
  // d(iL, vC)/dτ at τ.
  Eigen::Vector2d eval_dx(double tau) const {
    Eigen::Vector2d v = J_ * term(J_).template head<2>();
    for (int j = J_ - 1; j >= 1; --j) v = j * term(j).template head<2>() + tau * v;
    return v;
  }
  // ∫_0^τ (iL, vC, p̂) dt / τ = Σ proj_j τ^j / (j + 1).
  Proj mean_proj(double tau) const {
    Proj v = term(J_) * inv_[J_ + 1];
    for (int j = J_ - 1; j >= 0; --j) v = term(j) * inv_[j + 1] + tau * v;
    return v;
  }
  double max_series_span(const Key& k) const { return k.max_span; }

 private:
  // Estimator input y = (iL, z) as an affine map of the plant state and u in (mode, σ): the
  // controller's own estimator_input probed at unit vectors (it is affine in them).
  struct Affine2 {
    Eigen::Matrix2d Cx = Eigen::Matrix2d::Zero(), Du = Eigen::Matrix2d::Zero();
    Eigen::Vector2d e = Eigen::Vector2d::Zero();
  };
  Affine2 estimator_input_map(int mode, int sigma) const {
    auto y = [&](const Eigen::Vector2d& x, const Eigen::Vector2d& u) {
      return ctrl_.estimator_input(x(0), po_.vo(x, mode, u), sigma);
    };
    Affine2 m;
    const Eigen::Vector2d z = Eigen::Vector2d::Zero();
    m.e = y(z, z);
    for (int i = 0; i < 2; ++i) {
      m.Cx.col(i) = y(Eigen::Vector2d::Unit(i), z) - m.e;
      m.Du.col(i) = y(z, Eigen::Vector2d::Unit(i)) - m.e;
    }
    return m;
  }

  void build(Key& k, int mode, int sigma) const {
    const int N = dim_;
    k.A = MatW::Zero(N, N);
    k.B = MatWU::Zero(N, 2);
    k.f = VecW::Zero(N);
    k.Hp = RowP::Zero(2, N);
    k.A.template topLeftCorner<2, 2>() = modes_.A(mode);
    k.B.template topRows<2>() = modes_.B(mode);
    k.f.template head<2>() = modes_.f(mode);
    const Eigen::Vector2d z = Eigen::Vector2d::Zero();
    const double vo0 = po_.vo(z, mode, z);
    k.dvo << po_.vo(Eigen::Vector2d::Unit(0), mode, z) - vo0, po_.vo(Eigen::Vector2d::Unit(1), mode, z) - vo0;
    k.dvo_du << po_.vo(z, mode, Eigen::Vector2d::Unit(0)) - vo0, po_.vo(z, mode, Eigen::Vector2d::Unit(1)) - vo0;
    if (n_ > 0) {
      const EstimatorRealization& e = ctrl_.continuous_estimator();
      const bool dcm = mode == kModeDcm && sigma == 0 && e.dcm;
      const Eigen::MatrixXd& F = dcm ? e.F_dcm : e.F;
      const Eigen::MatrixXd& Bs = dcm ? e.B_dcm : (sigma ? e.B1 : e.B0);
      const Affine2 y = estimator_input_map(mode, sigma);
      k.A.block(2, 2, n_, n_) = F;
      k.A.block(2, 0, n_, 2) = Bs * y.Cx;
      k.B.block(2, 0, n_, 2) = Bs * y.Du;
      k.f.segment(2, n_) = Bs * y.e;
      // p̂ = P_ξ ξ + P_y y + p_0, probed on output_estimate (affine in ξ and y).
      double xi[SwitchingController::kMaxStates] = {};
      const Eigen::Vector2d p0 = ctrl_.output_estimate(xi, z);
      Eigen::Matrix<double, 2, Eigen::Dynamic> Pxi(2, n_);
      for (int i = 0; i < n_; ++i) {
        xi[i] = 1.0;
        Pxi.col(i) = ctrl_.output_estimate(xi, z) - p0;
        xi[i] = 0.0;
      }
      Eigen::Matrix2d Py;
      for (int i = 0; i < 2; ++i) Py.col(i) = ctrl_.output_estimate(xi, Eigen::Vector2d::Unit(i)) - p0;
      k.Hp.block(0, 0, 2, 2) = Py * y.Cx;
      k.Hp.block(0, 2, 2, n_) = Pxi;
      k.Jp = Py * y.Du;
      k.jp = Py * y.e + p0;
      if (k.Jp.isZero(0.0) && k.jp.isZero(0.0))
        for (int r = 0; r < 2; ++r)
          for (int c = 0; c < N; ++c)
            if (k.Hp(r, c) == 1.0 && k.Hp.row(r).cwiseAbs().sum() == 1.0) k.p_index[r] = c;
      if (k.p_index[0] < 0 || k.p_index[1] < 0) k.p_index[0] = k.p_index[1] = -1;
    }
    k.norm = balanced_norm(Eigen::MatrixXd(k.A));
    k.max_span = k.norm > 0.0 ? terms_.rho_max[kMaxTerms - 10] / k.norm : HUGE_VAL;
    k.Ax = k.A.template topLeftCorner<2, 2>();
    if constexpr (NW == 6) {
      k.Ae = k.A.template bottomRows<4>();
      static const bool kAllowed[4][6] = {
          {true, false, false, false, true, false},
          {false, true, false, false, false, true},
          {true, true, true, false, true, false},
          {true, true, false, true, false, true},
      };
      bool fits = true;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 6; ++c)
          if (!kAllowed[r][c] && k.Ae(r, c) != 0.0) fits = false;
      k.paired = fits;
      const MatW& A = k.A;
      auto pair = [](double a, double b) { return Eigen::Array2d(a, b); };
      k.pc[0] = pair(A(0, 0), A(1, 0));
      k.pc[1] = pair(A(0, 1), A(1, 1));
      k.pc[2] = pair(A(2, 0), A(3, 1));
      k.pc[3] = pair(A(2, 4), A(3, 5));
      k.pc[4] = pair(A(4, 0), A(5, 0));
      k.pc[5] = pair(A(4, 1), A(5, 1));
      k.pc[6] = pair(A(4, 2), A(5, 3));
      k.pc[7] = pair(A(4, 4), A(5, 5));
    }
    k.built = true;
  }

  const SwitchingController& ctrl_;
  const ExactModes<2>& modes_;
  const PlantOutput& po_;
  int n_;
  int dim_;
  const TermTable& terms_ = TermTable::shared();
  Key keys_[2 * ExactModes<2>::kMaxModes];
  int J_hint_[2 * ExactModes<2>::kMaxModes] = {};  // the last term count of each key
  std::array<VecW, kMaxTerms + 1> d_;
  std::array<Proj, kMaxTerms + 1> proj_;
  static constexpr int kProj = NW == 2 ? 2 : 4;
  static constexpr int kInPlace = NW == Eigen::Dynamic ? kProj : NW;  // the stride of terms read in d_
  static_assert(NW == Eigen::Dynamic || sizeof(VecW) == NW * sizeof(double), "the terms d_j lie NW doubles apart");
  const double* proj_base_ = nullptr;  // term j at proj_base_ + j proj_stride_
  int proj_stride_ = kProj;
  void proj_at(const double* base, int stride) {
    proj_base_ = base;
    proj_stride_ = stride;
  }

 public:
  Proj start() const { return term(0); }                                     // (iL, vC, p̂) at τ = 0
  Eigen::Vector2d start_slope() const { return term(1).template head<2>(); }  // d(iL, vC)/dτ at 0
  int J_ = 1;
  double inv_[kMaxTerms + 2] = {};
  // The drive c = B u + f of the last series, and its plant rows B_m u + f_m, for that key and u.
  VecW drive_;
  Eigen::Vector2d drive_x_ = Eigen::Vector2d::Zero();
  const Key* drive_key_ = nullptr;
  Eigen::Vector2d drive_u_ = Eigen::Vector2d::Constant(NAN);
  // A ramp piece's drive slope: B du / 2 (added to d_2) and its plant rows B_m du, for that key and du.
  VecW half_slope_drive_;
  Eigen::Vector2d slope_x_ = Eigen::Vector2d::Zero();
  const Key* slope_key_ = nullptr;
  Eigen::Vector2d slope_du_ = Eigen::Vector2d::Constant(NAN);
};

struct RunState {
  double t = 0;
  int sigma = 0, mode = kModeOff;
  bool band = false;          // the hysteresis band in use (false: stalled, h = 0)
  double stall_at = HUGE_VAL; // when the band drops (no switch for stall_samples samples)
  double dead_end = -1.0;     // end of the running dead time (≤ 0: none)
  long switches = 0, pieces = 0;
};

template <int NW>
SimResult run_exact(SwitchingController& ctrl, const Design& design, const Scenario& sc, const SimOptions& options,
                    const RunSetup& st, const SampleSink& sink) {
  using Engine = ExactEngine<NW>;
  using VecW = typename Engine::VecW;
  using Key = typename Engine::Key;
  using Proj = typename Engine::Proj;
  const bool estimator = ctrl.form() != EstimatorForm::None;
  const int n = estimator ? ctrl.estimator_states() : 0;
  const ExactModes<2> modes = converter_modes(st.plant, st.loop.Ts_s, st.plant_Ro_ohm);
  const PlantOutput& po = st.loop.plant;
  Engine eng(ctrl, modes, po, n);
  const int N = eng.dim();

  const AffineProfile vin = affine_profile(sc.vin, "vin", false), iload = affine_profile(sc.iload, "iload", false);
  std::vector<double> changes;  // where a step, a ramp's start or a ramp's end changes u or du
  for (const AffineProfile* p : {&vin, &iload})
    for (double t : p->t)
      if (t > 0.0) changes.push_back(t);
  std::sort(changes.begin(), changes.end());
  changes.erase(std::unique(changes.begin(), changes.end()), changes.end());
  size_t change_i = 0;
  auto u_at = [&](double t) { return Eigen::Vector2d(vin.value_at(t), iload.value_at(t)); };
  auto du_at = [&](double t) { return Eigen::Vector2d(vin.slope_at(t), iload.slope_at(t)); };

  const double t_end = st.t_end_s;
  std::vector<double> bounds = {0.0};
  for (double e : sc.events_s)
    if (e > 0.0 && e < t_end) bounds.push_back(e);
  std::sort(bounds.begin(), bounds.end());
  bounds.erase(std::unique(bounds.begin(), bounds.end()), bounds.end());
  ExactMetrics metrics(bounds, t_end, design.config.circuit.vo_ref_V, design.fs_target_Hz, options.steady_fraction,
                       options.settling_floor_rel);
  // The stall rule drops the band at the (stall_samples + 1)-th sample after a switch, which lies
  // (stall_samples + 1/2) periods after it on average over the switch's place in its period.
  const double stall_time = (static_cast<double>(ctrl.stall_samples()) + 0.5) * ctrl.period_s();
  // Output rows at k·output_period (--output-period), else at the step engines' instants
  // k·decimation·Ts; evaluated inside the pieces.
  const long dec = std::max(1L, st.loop.decimation);
  const bool by_period = options.output_period_s > 0.0;
  const double out_period = by_period ? options.output_period_s : static_cast<double>(dec) * st.loop.Ts_s;
  const long n_out = by_period ? static_cast<long>(std::ceil(t_end / out_period - 1e-9))
                               : (st.loop.n_steps + dec - 1) / dec;
  long out_k = 0;
  const double guard_window = options.guard_window_periods / design.fs_target_Hz;
  const long guard_max = st.loop.guard_max_switches;
  double guard_t0 = 0.0;
  long guard_switches = 0;
  const double min_probe = 1e-3 / design.fs_target_Hz;

  RunState rs;
  VecW w = VecW::Zero(N);
  w(0) = st.x0(0);
  w(1) = st.x0(1);
  // u at the piece's start and, on a ramp, its slope du: u(τ) = u + du τ inside the piece.
  Eigen::Vector2d u = u_at(0.0), du = du_at(0.0);
  bool ramp = du(0) != 0.0 || du(1) != 0.0;
  auto u_in = [&](double tau) { return ramp ? Eigen::Vector2d(u + du * tau) : u; };
  rs.mode = po.diode && w(0) <= 0.0 ? kModeDcm : kModeOff;
  ctrl.init(st.loop.p1_guess, st.loop.p2_guess);
  if constexpr (NW != 2) {  // the estimator starts from the first measurement
    const Eigen::Vector2d x0 = w.template head<2>();
    const Eigen::Vector2d y0 = ctrl.estimator_input(x0(0), po.vo(x0, rs.mode, u), 0);
    double xi[SwitchingController::kMaxStates] = {};
    ctrl.initial_estimator_state(y0, xi);
    for (int i = 0; i < n; ++i) w(2 + i) = xi[i];
  }
  // p̂ fixed (no estimator): x* and h once.
  const Eigen::Vector2d p_known = ctrl.known_parameters();
  const SwitchingController::Equilibrium q_known = ctrl.equilibrium_at(p_known(0), p_known(1));
  auto p_of = [&](const Key& k, const VecW& wv) -> Eigen::Vector2d {
    if (!estimator) return p_known;
    return k.Hp * wv + k.Jp * u + k.jp;
  };
  // The comparator's event function at (iL, vC, p̂) of a projection. The last evaluation that
  // found it due is the located event, where the next piece starts at the same p̂ (bit for bit):
  // its first evaluation takes x*(p̂), h(p̂) from there.
  Eigen::Vector2d due_p = Eigen::Vector2d::Constant(NAN);
  SwitchingController::Equilibrium due_q;
  auto condition = [&](const Key& k, const Proj& v, int sigma, double vo_u) {
    const Eigen::Vector2d x = v.template head<2>();
    const double vo = k.dvo.dot(x) + vo_u;
    if constexpr (NW == 2) {
      return ctrl.switch_condition_with(q_known, p_known(1), x(0), vo, sigma, rs.band);
    } else {  // switch_condition_at, with x*(p̂), h(p̂) kept from the last evaluation that found it due
      const bool kept = v(2) == due_p(0) && v(3) == due_p(1);
      const SwitchingController::Equilibrium q = kept ? due_q : ctrl.equilibrium_at(v(2), v(3));
      const double g = ctrl.switch_condition_with(q, v(3), x(0), vo, sigma, rs.band);
      if (g >= 0.0) {
        due_p = v.template tail<2>();
        due_q = q;
      }
      return g;
    }
  };
  auto project = [&](const Key& k, const VecW& wv) {
    Proj v;
    v.template head<2>() = wv.template head<2>();
    if constexpr (NW != 2) v.template tail<2>() = p_of(k, wv);
    return v;
  };
  // The first decision has no band (the stall count starts full): σ = 1 where s ≤ 0, which is a
  // switch from the controller's initial σ = 0 and so brings the band back (controller.hpp step 4).
  if (condition(eng.key(rs.mode, 0), project(eng.key(rs.mode, 0), w), 0, po.vo(Eigen::Vector2d::Zero(), rs.mode, u)) >= 0.0) {
    rs.sigma = 1;
    rs.mode = po.mode_at_switch(1, w(0));
    if (po.t_dead_s > 0.0) rs.dead_end = po.t_dead_s;
    rs.band = true;
    rs.stall_at = stall_time;
    rs.switches = 1;  // counted as the step engines count the first decision
  }
  SimResult result;
  result.scenario = sc.name;
  result.t_end_s = t_end;
  result.event_located = true;
  result.engine = SimEngine::Exact;
  double last_duration[2] = {0.25 / design.fs_target_Hz, 0.25 / design.fs_target_Hz};
  double mode_started = 0.0;
  int zero_pieces = 0;
  double scalar_c[kMaxTerms + 1];  // vo or iL as a scalar series of the piece (its interior extreme)
  metrics.at_boundary(0.0, 0);

  auto emit = [&](const Key& k, const Proj& v, double t, const Eigen::Vector2d& u_row) {
    const Eigen::Vector2d x = v.template head<2>();
    Eigen::Vector2d p = p_known;
    if constexpr (NW != 2) p = v.template tail<2>();
    Sample s;
    s.t_s = t;
    s.iL_A = x(0);
    s.vo_V = k.dvo.dot(x) + po.vo(Eigen::Vector2d::Zero(), rs.mode, u_row);
    s.vin_V = u_row(0);
    s.iload_A = u_row(1);
    s.sigma = rs.sigma;
    s.p1_hat_V = p(0);
    s.p2_hat_A = p(1);
    s.s = ctrl.surface_at_estimate(p(0), p(1), x(0), s.vo_V, rs.sigma);
    s.h = ctrl.width_at(p(0), p(1));
    s.irradiance_W_m2 = s.v_pv_V = s.i_pv_A = s.i_bat_A = s.v_bat_V = s.soc = NAN;
    sink(s);
  };
  auto stop = [&](SimStatus status, const std::string& msg) {
    result.status = status;
    result.message = msg;
  };

  while (rs.t < t_end) {
    if ((rs.pieces & 0xFFF) == 0 && interrupt_signal() != 0) {
      stop(SimStatus::Interrupted, "interrupted by signal " + std::to_string(interrupt_signal()) + " at t = " +
                                       std::to_string(rs.t) + " s");
      break;
    }
    const Key& k = eng.key(rs.mode, rs.sigma);
    // The piece's end: the earliest timed instant (profile change, metrics boundary, dead time's
    // end, the band's drop, the series' reach).
    double t_next = std::min(t_end, change_i < changes.size() ? changes[change_i] : HUGE_VAL);
    t_next = std::min(t_next, metrics.next_boundary());
    if (rs.dead_end > rs.t) t_next = std::min(t_next, rs.dead_end);
    if (rs.band) t_next = std::min(t_next, rs.stall_at);
    // The phase is expected to end after the last time spent in this σ (the rest of it, or half the
    // time spent so far when it runs long: a stalled phase is crossed in geometrically growing
    // pieces); the series is built for 1.25 times that (the probes below), so that its terms are few.
    const double elapsed = rs.t - mode_started;
    const double expect =
        std::max({last_duration[rs.sigma] - elapsed, 0.5 * elapsed, 0.25 * last_duration[rs.sigma], min_probe});
    t_next = std::min(t_next, rs.t + std::min(eng.max_series_span(k), 1.25 * expect));
    const double span = std::max(t_next - rs.t, 0.0);
    // vo's term in u, vo_u + dvo_u τ (ESR: iLoad through r_C); dvo_u = 0 with u held, where the
    // sum is vo_u itself (vo_u is never -0).
    double dvo_u = 0.0;
    if (ramp) {
      u = u_at(rs.t);
      eng.series(k, w, u, du, span);
      dvo_u = k.dvo_du.dot(du);
    } else {
      eng.series(k, w, u, span);
    }
    const double vo_u = po.vo(Eigen::Vector2d::Zero(), rs.mode, u);
    auto vo_u_at = [&](double tau) { return vo_u + dvo_u * tau; };
    // State events inside the piece: the comparator leaving σ, a diode changing state
    // (first_event; a crossing that enters and leaves the band within one probe interval is not seen).
    auto g = [&](double tau) { return condition(k, eng.eval_proj(tau), rs.sigma, vo_u_at(tau)); };
    const bool diode_events = po.events && rs.mode != kModeOn;
    auto e_diode = [&](double tau) {
      const Proj v = eng.eval_proj(tau);
      return po.diode_event(Eigen::Vector2d(v.template head<2>()), rs.mode, u_in(tau));
    };
    const double d0 = diode_events ? po.diode_event(Eigen::Vector2d(eng.start().template head<2>()), rs.mode, u) : -1.0;
    const PieceEvent ev = first_event(g, e_diode, condition(k, eng.start(), rs.sigma, vo_u), d0, diode_events, span, expect);
    const double tau_event = ev.tau;
    const int kind = ev.kind;
    const double t_piece_end = kind == 0 ? t_next : rs.t + tau_event;
    // Output rows inside the piece.
    if (sink)
      while (out_k < n_out && static_cast<double>(out_k) * out_period < t_piece_end) {
        const double t_row = static_cast<double>(out_k) * out_period;
        const double tau_row = std::max(t_row - rs.t, 0.0);
        emit(k, eng.eval_proj(tau_row), t_row, u_in(tau_row));
        ++out_k;
      }
    // Metrics over [0, τ]: exact means; extremes of vo and iL at the ends or where their
    // derivative changes sign inside.
    if (tau_event > 0.0) {
      const Proj m = eng.mean_proj(tau_event);
      if constexpr (NW == 2) w = eng.eval_proj(tau_event);
      else w = eng.eval(tau_event);
      const int J = eng.J_;
      const Eigen::Vector2d x1 = w.template head<2>();
      const Eigen::Vector2d x0 = eng.term(0).template head<2>();
      const double vo0 = k.dvo.dot(x0) + vo_u, vo1 = k.dvo.dot(x1) + vo_u_at(tau_event);
      double vo_lo = std::min(vo0, vo1), vo_hi = std::max(vo0, vo1);
      double iL_hi = std::max(std::fabs(x0(0)), std::fabs(x1(0)));
      // The slopes of (iL, vC) at the ends: d_1, and the plant's own rows x' = A_m x + c_m at τ
      // (the plant does not see the estimator).
      const Eigen::Vector2d dx0 = eng.start_slope();
      const Eigen::Vector2d dx1 = ramp ? eng.plant_slope(k, x1, tau_event) : eng.plant_slope(k, x1);
      // An interior extreme of the component cv·x + offset + offset_slope τ where its slope
      // changes sign from a to b: the scalar series, its derivative located to 1e-9 of τ (NaN where none).
      auto interior = [&](const Eigen::Vector2d& cv, double offset, double offset_slope, double a, double b) {
        if (!((a > 0.0 && b < 0.0) || (a < 0.0 && b > 0.0))) return std::numeric_limits<double>::quiet_NaN();
        for (int j = 0; j <= J; ++j) scalar_c[j] = cv.dot(eng.term(j).template head<2>());
        scalar_c[0] += offset;
        if (offset_slope != 0.0) scalar_c[1] += offset_slope;
        const double sgn = a < 0.0 ? 1.0 : -1.0;
        const double t_x = locate_root([&](double tt) { return sgn * series_slope(scalar_c, J, tt); }, 0.0,
                                       tau_event, sgn * a, sgn * b, 1e-9 * tau_event);
        return series_value(scalar_c, J, t_x);
      };
      const double vo_x = interior(k.dvo, vo_u, dvo_u, k.dvo.dot(dx0) + dvo_u, k.dvo.dot(dx1) + dvo_u);
      if (vo_x == vo_x) {
        vo_lo = std::min(vo_lo, vo_x);
        vo_hi = std::max(vo_hi, vo_x);
      }
      const double iL_x = interior(Eigen::Vector2d(1.0, 0.0), 0.0, 0.0, dx0(0), dx1(0));
      if (iL_x == iL_x) iL_hi = std::max(iL_hi, std::fabs(iL_x));
      // Means over the piece: the affine terms at its midpoint.
      const double vo_mean = k.dvo.dot(m.template head<2>()) + vo_u_at(0.5 * tau_event);
      Eigen::Vector2d pm = p_known;
      if constexpr (NW != 2) pm = m.template tail<2>();
      const Eigen::Vector2d u_mean = u_in(0.5 * tau_event);
      metrics.add(tau_event, vo_mean, m(0), pm(0), pm(1), u_mean(0), u_mean(1), vo_lo, vo_hi, iL_hi);
      zero_pieces = 0;
    } else if (++zero_pieces > 16) {
      stop(SimStatus::ChatteringGuard, "more than 16 events at one instant t = " + std::to_string(rs.t) + " s");
      break;
    }
    rs.t = t_piece_end;
    ++rs.pieces;
    bool rose = false;
    if (kind == 1) {
      last_duration[rs.sigma] = std::max(rs.t - mode_started, min_probe);
      mode_started = rs.t;
      rs.sigma = 1 - rs.sigma;
      rs.mode = po.mode_at_switch(rs.sigma, w(0));
      if (rs.mode == kModeDcm) w(0) = 0.0;
      if (po.t_dead_s > 0.0) rs.dead_end = rs.t + po.t_dead_s;
      rs.band = true;
      rs.stall_at = rs.t + stall_time;
      ++rs.switches;
      ++guard_switches;
      rose = rs.sigma == 1;
      if (!std::isfinite(w.sum())) {
        stop(SimStatus::NonFinite, "state not finite at t = " + std::to_string(rs.t) + " s");
        break;
      }
    } else if (kind == 2) {
      rs.mode = po.mode_after_diode_event(rs.mode);
      if (rs.mode == kModeDcm) w(0) = 0.0;
    } else {
      if (rs.dead_end > 0.0 && rs.t >= rs.dead_end) {  // the synchronous switch σ takes over
        rs.dead_end = -1.0;
        rs.mode = rs.sigma;
      }
      if (rs.band && rs.t >= rs.stall_at) {
        rs.band = false;
        rs.stall_at = HUGE_VAL;
      }
      if (change_i < changes.size() && rs.t >= changes[change_i]) {
        ++change_i;
        u = u_at(rs.t);
        du = du_at(rs.t);
        ramp = du(0) != 0.0 || du(1) != 0.0;
      }
    }
    if (rs.t >= metrics.next_boundary()) metrics.at_boundary(rs.t, rs.switches);
    metrics.after_piece(rs.t, rose);
    if (rs.t >= guard_t0 + guard_window) {
      guard_t0 = rs.t;
      guard_switches = 0;
    }
    if (guard_switches > guard_max) {
      stop(SimStatus::ChatteringGuard, std::to_string(guard_switches) + " switch events within " +
                                           format_number(guard_window) + " s (bound " + std::to_string(guard_max) +
                                           ") at t = " + std::to_string(rs.t) + " s");
      break;
    }
  }
  if (result.status == SimStatus::Completed && !std::isfinite(w.sum())) stop(SimStatus::NonFinite, "state not finite at t_end");
  metrics.finish(std::min(rs.t, t_end), rs.switches);
  result.t_stop_s = std::min(rs.t, t_end);
  result.steps = rs.pieces;
  result.switch_count = rs.switches;
  result.segments = metrics.segments();
  return result;
}

}  // namespace

namespace {

// Every instant inside (0, t_end) at which the scenario changes the run: its events and its
// profiles' points.
template <class F>
void for_each_change(const Scenario& sc, double t_end, F&& f) {
  for (double e : sc.events_s)
    if (e > 0.0 && e < t_end) f(e, "scenario " + sc.name + "'s event");
  for (const ProfilePoint& pt : sc.vin.points)
    if (pt.t_s > 0.0 && pt.t_s < t_end) f(pt.t_s, std::string("a vin profile point"));
  for (const ProfilePoint& pt : sc.iload.points)
    if (pt.t_s > 0.0 && pt.t_s < t_end) f(pt.t_s, std::string("an iload profile point"));
}

}  // namespace

void check_exact_engine(const Design& design, const Scenario& sc, const SimOptions& options) {
  const SimulationSettings& ss = design.config.simulation;
  const bool noise_on = options.noise.value_or(true) && ss.noise.power > 0.0 && ss.noise.seen_by != NoiseSeenBy::None;
  if (sc.pv_battery)
    refuse("scenario " + sc.name + " (PV array and battery)", "the exact engine runs profile scenarios (S1, S2, custom)");
  if (noise_on && !ss.sampled_controller)
    refuse("measurement noise on",
           "the continuous controller has no sample instants to take noise at: run without noise (--no-noise, "
           "simulation.noise.power = 0), or give a control rate (firmware.f_ctrl)");
  if (design.config.measurement.given && !ss.sampled_controller)
    refuse("a measurement section with the continuous comparator",
           "ADCs, sample phase and delays belong to the sampled loop: give a control rate (firmware.f_ctrl), or use "
           "engine \"event-located\"");
  if (design.config.firmware.slow_divider > 1 && !ss.sampled_controller)
    refuse("firmware.slow_divider > 1", "the multi-rate controller samples its comparator: give a control rate");
  (void)affine_profile(sc.vin, "vin", ss.sampled_controller);
  (void)affine_profile(sc.iload, "iload", ss.sampled_controller);
  if (ss.sampled_controller) {  // the loop steps on the simulation.Ts grid (exact_sampled_stride)
    const double t_end = options.t_end_s > 0 ? options.t_end_s : sc.t_end_s;
    for_each_change(sc, t_end, [&](double t_s, const std::string& what) {
      const double n = t_s / ss.Ts_s;
      if (std::fabs(n - std::round(n)) > 1e-9 * std::max(1.0, n))
        refuse(what + " at t = " + format_number(t_s) + " s",
               "the exact engine's sampled controller steps on the simulation.Ts grid (" + format_number(ss.Ts_s) +
                   " s): put it on a multiple of Ts");
    });
  }
}

int exact_sampled_stride(const Design& design, const Scenario& sc, const SimOptions& options) {
  const SimulationSettings& ss = design.config.simulation;
  const double ratio = ss.controller_period_s / ss.Ts_s;
  if (!(ratio >= 1.0 && ratio < 1e9)) return 1;  // not a run make_run_setup accepts
  const int every = static_cast<int>(std::lround(ratio));
  const MeasurementChain mc = measurement_chain(design.config, every, ss.Ts_s);
  long stride = std::gcd(std::gcd(static_cast<long>(every), static_cast<long>(mc.sample_offset)),
                         static_cast<long>(mc.delay_steps));
  const double t_end = options.t_end_s > 0 ? options.t_end_s : sc.t_end_s;
  for_each_change(sc, t_end, [&](double t_s, const std::string&) {
    const double n = std::round(t_s / ss.Ts_s);  // beyond 2^53 steps the run is refused by its bound
    stride = n < 0x1p53 ? std::gcd(stride, static_cast<long>(n)) : 1;
  });
  return static_cast<int>(std::max(stride, 1L));
}

bool exact_engine_covers(const Design& design, const Scenario& scenario, const SimOptions& options) {
  try {
    check_exact_engine(design, scenario, options);
  } catch (const ConfigError&) {
    return false;
  }
  return true;
}

SimResult simulate_exact(const Design& design, const Scenario& scenario, const SimOptions& options,
                         const SampleSink& sink) {
  const RunSetup setup = make_run_setup(design, scenario, options);  // checks check_exact_engine too
  SwitchingController ctrl(design, scenario.estimator ? SwitchingController::configured_form(design)
                                                      : EstimatorForm::None);
  ctrl.use_continuous_comparator();
  if (ctrl.form() == EstimatorForm::None) return run_exact<2>(ctrl, design, scenario, options, setup, sink);
  if (ctrl.estimator_states() == 4) return run_exact<6>(ctrl, design, scenario, options, setup, sink);
  return run_exact<Eigen::Dynamic>(ctrl, design, scenario, options, setup, sink);
}

// ---------------------------------------------------------------- the calibration's steady state

SteadyState exact_steady_state(const Design& design, SwitchingController& ctrl, const Vector2& p, double h,
                               double vo_offset_V, const SteadyBudget& budget, SteadyWarmStart& start) {
  using Engine = ExactEngine<2>;
  using Key = Engine::Key;
  const Circuit& c = design.config.circuit;
  const double fs = design.fs_target_Hz;
  // The engine reads the modes' A, B, f only: the step passed here sets nothing it uses.
  const ExactModes<2> modes = converter_modes(c, 0.01 / fs);
  const PlantOutput po = plant_output(c, c.Ro_ohm.nominal);
  ctrl.set_known_parameters(p(0), p(1));
  ctrl.set_fixed_width(h, vo_offset_V);
  ctrl.init(p(0), p(1));
  Engine eng(ctrl, modes, po, 0);
  const SwitchingController::Equilibrium q = ctrl.equilibrium_at(p(0), p(1));

  const double t_settle = budget.settle_periods / fs;
  const double t_window_end = (budget.settle_periods + budget.window_periods) / fs;
  const double t_cap = (budget.settle_periods + 2.0 * budget.window_periods + 100.0) / fs;
  const double stall_time = (static_cast<double>(ctrl.stall_samples()) + 0.5) * ctrl.period_s();  // as run_exact
  const double min_probe = 1e-3 / fs;

  Eigen::Vector2d x = start.x;
  int sigma = start.sigma, mode = start.mode;
  double t = 0.0;
  double dead_end = start.dead_left_s > 0.0 ? start.dead_left_s : -1.0;
  bool band = true;  // resumed as if σ had just been taken (SwitchingController::resume_in_mode)
  double stall_at = stall_time;
  double last_duration[2] = {0.25 / fs, 0.25 / fs};
  double mode_started = 0.0;
  int zero_pieces = 0;

  long rises = 0;
  double t_first = 0.0, t_last = 0.0;
  Eigen::Vector2d integral = Eigen::Vector2d::Zero(), integral_last = Eigen::Vector2d::Zero();  // ∫ (iL, vo) dt
  double iL_lo = HUGE_VAL, iL_hi = -HUGE_VAL, vo_lo = HUGE_VAL, vo_hi = -HUGE_VAL;
  double ripple_last[4] = {0.0, 0.0, 0.0, 0.0};  // the extremes at the last rise: iL lo, hi, vo lo, hi
  SteadyState out;
  auto condition = [&](const Key& k, const Eigen::Vector2d& xv, double vo_u) {
    return ctrl.switch_condition_with(q, p(1), xv(0), k.dvo.dot(xv) + vo_u, sigma, band);
  };
  bool done = false;
  while (!done && t < t_cap) {
    const Key& k = eng.key(mode, sigma);
    // The piece's end and the probes as in run_exact: the dead time's end, the band's drop, the
    // series' reach, 1.25 times the time this phase is expected to last.
    double t_next = t_cap;
    if (dead_end > t) t_next = std::min(t_next, dead_end);
    if (band) t_next = std::min(t_next, stall_at);
    const double elapsed = t - mode_started;
    const double expect = std::max({last_duration[sigma] - elapsed, 0.5 * elapsed, 0.25 * last_duration[sigma], min_probe});
    t_next = std::min(t_next, t + std::min(eng.max_series_span(k), 1.25 * expect));
    const double span = std::max(t_next - t, 0.0);
    eng.series(k, x, p, span);
    const double vo_u = po.vo(Eigen::Vector2d::Zero(), mode, p);
    auto g = [&](double tau) { return condition(k, eng.eval_proj(tau), vo_u); };
    const bool diode_events = po.events && mode != kModeOn;
    auto e_diode = [&](double tau) { return po.diode_event(eng.eval_proj(tau), mode, p); };
    const double d0 = diode_events ? po.diode_event(eng.start(), mode, p) : -1.0;
    const PieceEvent ev = first_event(g, e_diode, condition(k, eng.start(), vo_u), d0, diode_events, span, expect);
    const double tau_event = ev.tau;
    const int kind = ev.kind;
    if (tau_event > 0.0) {
      const Eigen::Vector2d x1 = eng.eval_proj(tau_event);
      if (rises > 0) {  // exact integrals; the extremes at the ends or where the slope changes sign
        const Eigen::Vector2d m = eng.mean_proj(tau_event);
        integral += Eigen::Vector2d(m(0), k.dvo.dot(m) + vo_u) * tau_event;
        const Eigen::Vector2d dx0 = eng.start_slope(), dx1 = eng.eval_dx(tau_event);
        auto fold = [&](double iL, double vo) {
          iL_lo = std::min(iL_lo, iL);
          iL_hi = std::max(iL_hi, iL);
          vo_lo = std::min(vo_lo, vo);
          vo_hi = std::max(vo_hi, vo);
        };
        fold(x(0), k.dvo.dot(x) + vo_u);
        fold(x1(0), k.dvo.dot(x1) + vo_u);
        // An interior extremum of the component c·x (c = (1, 0): iL; c = dvo: vo), folded into both.
        auto interior = [&](const Eigen::Vector2d& cv) {
          const double a = cv.dot(dx0), b = cv.dot(dx1);
          if (!((a > 0.0 && b < 0.0) || (a < 0.0 && b > 0.0))) return;
          const double sgn = a < 0.0 ? 1.0 : -1.0;
          const double t_x = illinois([&](double tt) { return sgn * cv.dot(eng.eval_dx(tt)); }, 0.0, tau_event,
                                      sgn * a, sgn * b, 1e-9 * tau_event);
          const Eigen::Vector2d xe = eng.eval_proj(t_x);
          fold(xe(0), k.dvo.dot(xe) + vo_u);
        };
        interior(Eigen::Vector2d(1.0, 0.0));
        interior(k.dvo);
      }
      x = x1;
      zero_pieces = 0;
    } else if (++zero_pieces > 16) {
      out.why = "chattering: more than 16 events at one instant t = " + format_number(t) + " s";
      return out;
    }
    t = kind == 0 ? t_next : t + tau_event;
    if (kind == 1) {
      last_duration[sigma] = std::max(t - mode_started, min_probe);
      mode_started = t;
      sigma = 1 - sigma;
      mode = po.mode_at_switch(sigma, x(0));
      if (mode == kModeDcm) x(0) = 0.0;
      if (po.t_dead_s > 0.0) dead_end = t + po.t_dead_s;
      band = true;
      stall_at = t + stall_time;
      if (sigma == 1 && t >= t_settle) {
        if (rises == 0) t_first = t;
        ++rises;
        t_last = t;
        integral_last = integral;
        ripple_last[0] = iL_lo;
        ripple_last[1] = iL_hi;
        ripple_last[2] = vo_lo;
        ripple_last[3] = vo_hi;
        done = t >= t_window_end && rises >= 3;  // the window ends on a switch-on
      }
    } else if (kind == 2) {
      mode = po.mode_after_diode_event(mode);
      if (mode == kModeDcm) x(0) = 0.0;
    } else {
      if (dead_end > 0.0 && t >= dead_end) {  // the synchronous switch σ takes over
        dead_end = -1.0;
        mode = sigma;
      }
      if (band && t >= stall_at) {
        band = false;
        stall_at = HUGE_VAL;
      }
    }
    if (!x.allFinite()) {
      out.why = "the state became non-finite";
      return out;
    }
  }
  start.valid = true;
  start.x = x;
  start.sigma = sigma;
  start.mode = mode;
  start.dead_left_s = dead_end > t ? dead_end - t : 0.0;
  if (rises < 3 || !(t_last > t_first)) {
    out.why = "the loop does not switch (" + std::to_string(rises) + " switch-ons in the window)";
    return out;
  }
  const double T = t_last - t_first;
  out.fs_Hz = static_cast<double>(rises - 1) / T;
  out.iL_mean_A = integral_last(0) / T;
  out.vo_mean_V = integral_last(1) / T;
  out.iL_ripple_pp_A = ripple_last[1] - ripple_last[0];
  out.vo_ripple_pp_V = ripple_last[3] - ripple_last[2];
  out.ok = true;
  return out;
}

}  // namespace boostdesign
