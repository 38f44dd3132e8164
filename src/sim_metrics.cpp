// Streamed per-segment metrics (sim_loop.hpp MetricsAccumulator) and their JSON form.
#include <algorithm>
#include <cmath>

#include "sim_loop.hpp"

namespace boostdesign {

const char* to_string(SimStatus s) {
  switch (s) {
    case SimStatus::Completed: return "completed";
    case SimStatus::ChatteringGuard: return "chattering_guard";
    case SimStatus::NonFinite: return "non_finite";
    case SimStatus::Unsupported: return "unsupported";
    case SimStatus::Interrupted: return "interrupted";
  }
  return "unknown";
}

MetricsAccumulator::MetricsAccumulator(std::vector<long> boundaries, long n_steps, double Ts,
                                       double vo_ref, double fs_target_Hz, double steady_fraction,
                                       double settling_floor_rel)
    : bounds_(std::move(boundaries)), n_steps_(n_steps), Ts_(Ts), vo_ref_(vo_ref),
      steady_fraction_(steady_fraction), settling_floor_rel_(settling_floor_rel) {
  if (bounds_.empty() || bounds_.front() != 0) bounds_.insert(bounds_.begin(), 0);
  period_steps_ = std::max(1L, std::lround(1.0 / (fs_target_Hz * Ts)));
  next_boundary_ = 0;
  next_event_ = 0;
}

void MetricsAccumulator::update_next_event() {
  next_event_ = (!in_window_ && window_start_ < next_boundary_) ? window_start_ : next_boundary_;
}

void MetricsAccumulator::on_event(long k, BlockSums& open, long switches) {
  if (k >= next_boundary_) start_segment(k, open, switches);
  if (!in_window_ && k >= window_start_) {
    // The open block's steps so far lie before the window; its min/max restart here (the
    // segment's extremes keep them).
    fold_extremes(open);
    pre_window_ = open;
    open.vo_min = HUGE_VAL;
    open.vo_max = -HUGE_VAL;
    w_switches0_ = switches;
    in_window_ = true;
  }
  update_next_event();
}

void MetricsAccumulator::start_segment(long k, BlockSums& open, long switches) {
  if (open_) close_segment(k, open, switches);
  seg_k0_ = k;
  seg_k1_ = (seg_ + 1 < bounds_.size()) ? bounds_[seg_ + 1] : n_steps_;
  next_boundary_ = (seg_ + 1 < bounds_.size()) ? seg_k1_ : n_steps_ + 1;
  ++seg_;
  const long len = seg_k1_ - seg_k0_;
  window_start_ = seg_k1_ - std::max(1L, std::lround(steady_fraction_ * static_cast<double>(len)));
  cur_ = SegmentMetrics{};
  cur_.t_start = static_cast<double>(seg_k0_) * Ts_;
  cur_.t_window_start = static_cast<double>(window_start_) * Ts_;
  blocks_.clear();
  // Blocks of ≥ 10 target periods ending on a 0→1 event: whole cycles (no ripple), with the
  // cycle-to-cycle jitter that measurement noise causes averaged down.
  block_min_ = 10 * period_steps_;
  block_max_ = 20 * period_steps_;
  pre_window_ = BlockSums{};
  window_ = BlockSums{};
  seg_vo_max_ = -HUGE_VAL;
  seg_vo_min_ = HUGE_VAL;
  seg_iL_abs_max_ = 0.0;
  in_window_ = false;
  seg_switches0_ = switches;
  open_ = true;
}

void MetricsAccumulator::fold_extremes(const BlockSums& b) {
  seg_vo_max_ = std::max(seg_vo_max_, b.vo_max);
  seg_vo_min_ = std::min(seg_vo_min_, b.vo_min);
  seg_iL_abs_max_ = std::max(seg_iL_abs_max_, b.iL_abs_max);
}

void MetricsAccumulator::close_block(long k_end, BlockSums& b) {
  if (b.n == 0) return;
  fold_extremes(b);
  if (in_window_) {
    window_.vo += b.vo - pre_window_.vo;
    window_.iL += b.iL - pre_window_.iL;
    window_.p1_hat += b.p1_hat - pre_window_.p1_hat;
    window_.p2_hat += b.p2_hat - pre_window_.p2_hat;
    window_.p1 += b.p1 - pre_window_.p1;
    window_.p2 += b.p2 - pre_window_.p2;
    window_.vo_min = std::min(window_.vo_min, b.vo_min);
    window_.vo_max = std::max(window_.vo_max, b.vo_max);
    pre_window_ = BlockSums{};
  }
  const bool merged = blocks_.push(b.vo / static_cast<double>(b.n), k_end, b.n);
  b = BlockSums{};
  if (merged) {
    block_min_ *= 2;
    block_max_ *= 2;
  }
}

void MetricsAccumulator::close_segment(long k_stop, BlockSums& open, long switches) {
  close_block(k_stop, open);
  cur_.t_end = static_cast<double>(k_stop) * Ts_;
  cur_.switch_count = switches - seg_switches0_;
  const bool any_step = seg_vo_max_ >= seg_vo_min_;  // a run stopped at the segment start has none
  cur_.vo_peak = any_step ? seg_vo_max_ : NAN;
  cur_.vo_min = any_step ? seg_vo_min_ : NAN;
  cur_.iL_peak = any_step ? seg_iL_abs_max_ : NAN;
  const long w_n = in_window_ ? k_stop - window_start_ : 0;
  if (w_n > 0) {
    const double n = static_cast<double>(w_n);
    cur_.vo_mean = window_.vo / n;
    cur_.vo_error = cur_.vo_mean - vo_ref_;
    cur_.vo_ripple_pp = window_.vo_max - window_.vo_min;
    cur_.iL_mean = window_.iL / n;
    cur_.fs_avg = static_cast<double>(switches - w_switches0_) / (2.0 * n * Ts_);
    cur_.p1_hat_error = (window_.p1_hat - window_.p1) / n;
    cur_.p2_hat_error = (window_.p2_hat - window_.p2) / n;
    cur_.vin_mean = window_.p1 / n;
    cur_.iload_mean = window_.p2 / n;
    const long last_out = blocks_.last_outside_band(cur_.vo_mean, seg_k0_, window_start_, block_min_,
                                                    settling_floor_rel_ * vo_ref_);
    cur_.settling_time = static_cast<double>(last_out - seg_k0_) * Ts_;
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

void MetricsAccumulator::finish(long k_stop, BlockSums& open, long switches) {
  if (open_) close_segment(k_stop, open, switches);
}

namespace {
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json metrics_json(const SimResult& r) {
  nlohmann::json segs = nlohmann::json::array();
  for (const SegmentMetrics& s : r.segments) {
    segs.push_back({{"t_start", number(s.t_start)},
                    {"t_end", number(s.t_end)},
                    {"vo_mean", number(s.vo_mean)},
                    {"vo_error", number(s.vo_error)},
                    {"vo_ripple_pp", number(s.vo_ripple_pp)},
                    {"iL_mean", number(s.iL_mean)},
                    {"fs_avg", number(s.fs_avg)},
                    {"settling_time", number(s.settling_time)},
                    {"p1_hat_error", number(s.p1_hat_error)},
                    {"p2_hat_error", number(s.p2_hat_error)},
                    {"switch_count", s.switch_count},
                    {"settled", s.settled},
                    {"t_window_start", number(s.t_window_start)},
                    {"vin_mean", number(s.vin_mean)},
                    {"iload_mean", number(s.iload_mean)},
                    {"vo_peak", number(s.vo_peak)},
                    {"vo_min", number(s.vo_min)},
                    {"iL_peak", number(s.iL_peak)}});
  }
  nlohmann::json j = {{"scenario", r.scenario},
                      {"status", to_string(r.status)},
                      {"message", r.message},
                      {"t_end", number(r.t_end_s)},
                      {"t_stop", number(r.t_stop_s)},
                      {"steps", r.steps},
                      {"switch_count", r.switch_count},
                      {"event_located", r.event_located},
                      {"engine", to_string(r.engine)},
                      {"segments", segs}};
  if (r.pv_battery) {
    const PvBatteryMetrics& m = *r.pv_battery;
    j["pv_battery"] = {{"vin_min", number(m.vin_min)},
                       {"vin_max", number(m.vin_max)},
                       {"vin_in_range", m.vin_in_range},
                       {"soc_start", number(m.soc_start)},
                       {"soc_end", number(m.soc_end)},
                       {"v_bat_end", number(m.v_bat_end)},
                       {"i_bat_end", number(m.i_bat_end)},
                       {"v_bat_max", number(m.v_bat_max)},
                       {"i_bat_max", number(m.i_bat_max)},
                       {"irradiance_min", number(m.irradiance_min)},
                       {"irradiance_max", number(m.irradiance_max)}};
  }
  return j;
}

}  // namespace boostdesign
