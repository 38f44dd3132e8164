// The multi-rate controller (issue 13) in the simulator's inner loop: the generated float C
// split (step_fast every sample, step_slow after each block, from the golden headers of the paper's
// design and of the high-ripple led_5to12 at slow dividers 1, 10 and 100) and the double C++ split
// against the double single-rate controller, same scenario (S2 steps of vin and iLoad, the config's
// noise). Required (tests/tolerances.hpp): switch counts within 0.5 %, steady vo of every segment
// within 0.05 % of vo*, p̂ within the validation's 2 % of p; printed: the p̂ bias per divider.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "controller.hpp"
#include "boostdesign/pipeline.hpp"
#include "sim_loop.hpp"
#include "boostdesign/simulate.hpp"
#include "codegen/golden/led_n100_controller.h"
#include "codegen/golden/led_n10_controller.h"
#include "codegen/golden/led_n1_controller.h"
#include "codegen/golden/paper_controller.h"
#include "codegen/golden/paper_n100_controller.h"
#include "codegen/golden/paper_n10_controller.h"
#include "codegen/support.hpp"
#include "cycle_model.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;

namespace {

static_assert(BD_REAL_IS_FLOAT == 1, "the SIL test runs the float build of the generated controller");

// The sim_loop controller contract around a generated split controller: both paths every sample,
// the slow one right after a block end (its result is taken into use at the next block end
// whenever it finishes within the slow period, so this is the firmware's timing too).
template <class State, void (*Init)(State*, BD_REAL, BD_REAL), int (*Fast)(State*, BD_REAL, BD_REAL),
          int (*Slow)(State*), void (*Estimate)(const State*, BD_REAL*, BD_REAL*)>
class SplitC {
 public:
  void init(double vin0_V, double iload0_A) { Init(&st_, static_cast<BD_REAL>(vin0_V), static_cast<BD_REAL>(iload0_A)); }
  int step(double iL_A, double vo_V) {
    const int sigma = Fast(&st_, static_cast<BD_REAL>(iL_A), static_cast<BD_REAL>(vo_V));
    slow_runs_ += Slow(&st_);
    return sigma;
  }
  Vector2 estimate() const {
    BD_REAL vin = 0, iload = 0;
    Estimate(&st_, &vin, &iload);
    return {static_cast<double>(vin), static_cast<double>(iload)};
  }
  double surface() const { return 0.0; }  // the fast path keeps no diagnostic copy of s
  double width() const { return static_cast<double>(st_.h); }
  long slow_runs() const { return slow_runs_; }
  unsigned long overruns() const { return st_.overruns; }

 private:
  State st_{};
  long slow_runs_ = 0;
};

#define BD_SPLIT(name) SplitC<bd_##name##_state, bd_##name##_init, bd_##name##_step_fast, bd_##name##_step_slow, bd_##name##_estimate>

const Design& design_at(const std::string& file) {
  return design_from_json(slurp(source_path(file)));
}

struct Run {
  SimResult result;
  double vo_worst_rel = 0;   // max over segments of |steady vo - vo*| / vo*
  double p1_bias_rel = 0;    // max over segments of |p̂1 - vin| / vin (steady window means)
  double p2_bias_A = 0;      // max over segments of |p̂2 - iLoad|
};

template <class Controller>
Run run(Controller& ctrl, const Design& d, const Scenario& sc) {
  Run r;
  r.result = simulate_with(ctrl, d, sc, SimOptions{}, [](const Sample&) {});
  for (const SegmentMetrics& s : r.result.segments) {
    r.vo_worst_rel = std::max(r.vo_worst_rel, std::fabs(s.vo_error) / d.config.circuit.vo_ref_V);
    r.p1_bias_rel = std::max(r.p1_bias_rel, std::fabs(s.p1_hat_error) / s.vin_mean);
    r.p2_bias_A = std::max(r.p2_bias_A, std::fabs(s.p2_hat_error));
  }
  return r;
}

void print(const std::string& what, const Run& r, const Run& ref) {
  std::printf("[ multirate] %s: switches %ld (single-rate %ld, rel %.3g), worst steady |vo/vo* - 1| %.3g (single %.3g), "
              "p1 bias %.3g (single %.3g) rel, p2 bias %.3g A (single %.3g A)\n",
              what.c_str(), r.result.switch_count, ref.result.switch_count,
              std::fabs(static_cast<double>(r.result.switch_count - ref.result.switch_count)) /
                  static_cast<double>(ref.result.switch_count),
              r.vo_worst_rel, ref.vo_worst_rel, r.p1_bias_rel, ref.p1_bias_rel, r.p2_bias_A, ref.p2_bias_A);
}

void expect_close(const Design& d, const std::string& what, const Run& r, const Run& ref) {
  ASSERT_EQ(ref.result.status, SimStatus::Completed) << what << ": " << ref.result.message;
  ASSERT_EQ(r.result.status, SimStatus::Completed) << what << ": " << r.result.message;
  print(what, r, ref);
  EXPECT_GT(ref.result.switch_count, 1000) << what;
  EXPECT_LE(std::fabs(static_cast<double>(r.result.switch_count - ref.result.switch_count)),
            tol::kMultirateSwitchRel * static_cast<double>(ref.result.switch_count))
      << what;
  EXPECT_LE(r.vo_worst_rel, tol::kMultirateVoRel) << what;
  EXPECT_LE(r.p1_bias_rel, d.config.validation.p_tol_rel) << what;
}

template <class C>
void compare(const std::string& base_config, const std::string& split_config, int divider, C& c_ctrl) {
  const Design& base = design_at(base_config);
  const Design& d = design_at(split_config);
  ASSERT_EQ(d.realization.slow.divider, divider);
  ASSERT_EQ(d.realization.slow.split, divider > 1);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController single(base, SwitchingController::configured_form(base));
  ASSERT_FALSE(single.multirate());
  const Run ref = run(single, base, sc);
  // The double C++ split on its own design (calibrated for the split).
  SwitchingController split(d, SwitchingController::configured_form(d));
  if (divider == 1) split.use_multirate(d.realization.slow);
  ASSERT_TRUE(split.multirate());
  ASSERT_EQ(split.slow_divider(), divider);
  const std::string tag = d.config.name + " (N = " + std::to_string(divider) + ")";
  expect_close(d, tag + ", C++ split", run(split, d, sc), ref);
  expect_close(d, tag + ", float C split", run(c_ctrl, d, sc), ref);
  EXPECT_EQ(c_ctrl.overruns(), 0UL);  // the slow path always ran before the next block end
  EXPECT_GT(c_ctrl.slow_runs(), 0);
}

PipelineOptions design_only() {
  PipelineOptions o;
  o.validate = false;
  o.write_artifacts = false;
  return o;
}

}  // namespace

TEST(MultirateSil, PaperAtSlowDividers1_10_100) {
  BD_SPLIT(paper) c1;
  compare("configs/paper.json", "configs/paper.json", 1, c1);
  BD_SPLIT(paper_n10) c10;
  compare("configs/paper.json", "tests/codegen/configs/paper_n10.json", 10, c10);
  BD_SPLIT(paper_n100) c100;
  compare("configs/paper.json", "tests/codegen/configs/paper_n100.json", 100, c100);
}

TEST(MultirateSil, HighRippleLedAtSlowDividers1_10_100) {
  BD_SPLIT(led_n1) c1;
  compare("configs/led_5to12.json", "tests/codegen/configs/led_n1.json", 1, c1);
  BD_SPLIT(led_n10) c10;
  compare("configs/led_5to12.json", "tests/codegen/configs/led_n10.json", 10, c10);
  BD_SPLIT(led_n100) c100;
  compare("configs/led_5to12.json", "tests/codegen/configs/led_n100.json", 100, c100);
}

// The slow-path tables: at N = 1 they are the fast tables (W = I, Phi^1); at N > 1 Phi^N - I is the
// exponential of F over N T, and W (1/N) sum Phi^i checked by its closed form (Phi^N - I)(Phi - I)^-1 / N.
TEST(MultirateRealization, SlowTablesAgainstClosedForms) {
  const Design& d = design_from_config("paper.json");
  const ControllerRealization& rz = d.realization;
  const SlowPath one = realize_slow_path(rz, 1, true);
  const Eigen::MatrixXd& D = rz.sampled.Phi_minus_I;
  EXPECT_LE((one.PhiN_minus_I - D).norm(), tol::kAlgebraRel * D.norm());
  const Eigen::MatrixXd W_all1 = rz.sampled.E_prev[0] + rz.sampled.E_curr[0];
  EXPECT_LE((one.W_all - W_all1).norm(), tol::kAlgebraRel * W_all1.norm());
  for (int N : {7, 100, 1000}) {
    const SlowPath s = realize_slow_path(rz, N, true);
    const Eigen::Index n = D.rows();
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd P = I;
    for (int i = 0; i < N; ++i) P = (P * (I + D)).eval();
    EXPECT_LE((s.PhiN_minus_I - (P - I)).norm(), 1e-9 * (P - I).norm()) << N;
    const Eigen::MatrixXd W = (P - I) * D.inverse() / N;
    const Eigen::MatrixXd expected = W * rz.sampled.E_prev[0];
    EXPECT_LE((s.W_ends - expected).norm(), 1e-8 * expected.norm()) << N;
    EXPECT_EQ(s.stall_blocks, (rz.stall_samples + N - 1) / N);
  }
}

// The fit check (docs/firmware.md "Does it fit"): the paper's design at its 20 MHz default rate does
// not fit a 168 MHz Cortex-M4F at any divider; the message names the load, the largest f_ctrl and
// the divider. A slow enough design fits and says so.
TEST(MultirateFit, PaperOnA168MHzCortexM4FIsRefusedWithTheFixes) {
  nlohmann::json j = nlohmann::json::parse(slurp(source_path("configs/paper.json")));
  j["firmware"] = {{"core", "cortex-m4f"}, {"core_clock", "168 MHz"}, {"slow_divider", 10}};
  const PipelineResult r = run_pipeline(parse_config(j), design_only());
  ASSERT_EQ(r.status, RunStatus::InvalidConfig) << r.message;
  std::printf("[ fit      ] %s\n", r.message.c_str());
  EXPECT_NE(r.message.find("firmware.core_clock = 1.68e+08 Hz"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("of the core clock"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("the largest f_ctrl that fits at slow_divider 10 is"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("no slow_divider fits at f_ctrl = 20 MHz"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("below the minimum control rate"), std::string::npos) << r.message;

  // The numbers behind it: load = (f c_fast + f/N c_slow) / clock.
  const DesignResult dr = synthesize(parse_config(j));
  ASSERT_EQ(dr.status, DesignStatus::Done);
  const CycleBudget b = cycle_budget(dr.design);
  const FitCheck fc = check_fit(dr.design, b);
  const CoreTiming& t = core_timing(Core::CortexM4F);
  const double expected = (20e6 * b.fast_cycles(t, 200e3) + 2e6 * b.slow_cycles(t)) / 168e6;
  EXPECT_NEAR(fc.load, expected, tol::kAlgebraRel * expected);
  EXPECT_GT(fc.load, 1.0);  // more than the whole core
  EXPECT_FALSE(fc.fits);
  EXPECT_EQ(fc.min_divider, 0);
  // The largest f_ctrl is where the load equals the limit.
  EXPECT_NEAR(fc.max_f_ctrl_Hz * (cycles(b.fast, t) + (cycles(b.fast_block, t) + cycles(b.slow, t)) / 10.0) +
                  2.0 * 200e3 * cycles(b.fast_switch, t),
              0.7 * 168e6, 1e-9 * 168e6);
}

TEST(MultirateFit, ASlowDividerThatFitsIsNamedAndAFittingDesignSaysSo) {
  // The paper's design at 10 MHz (50 samples a switching period; at its 7.2 MHz minimum the sampled
  // calibration does not lock at one node) on a 1 GHz Cortex-M7: the fast path fits, the slow path
  // at every sample does not; the smallest divider that fits then fits, one less does not.
  nlohmann::json j = nlohmann::json::parse(slurp(source_path("configs/paper.json")));
  j["firmware"] = {{"core", "cortex-m7"}, {"core_clock", "1 GHz"}, {"slow_divider", 1}, {"f_ctrl", "10 MHz"}};
  const PipelineResult refused = run_pipeline(parse_config(j), design_only());
  std::printf("[ fit      ] %s\n", refused.message.c_str());
  ASSERT_EQ(refused.status, RunStatus::InvalidConfig);
  const DesignResult dr = synthesize(parse_config(j));
  ASSERT_EQ(dr.status, DesignStatus::Done);
  const FitCheck at1 = check_fit(dr.design, cycle_budget(dr.design));
  ASSERT_TRUE(at1.checked);
  EXPECT_FALSE(at1.fits);
  ASSERT_GT(at1.min_divider, 1);
  EXPECT_NE(refused.message.find("the smallest slow_divider that fits at f_ctrl = 10 MHz is " +
                                 std::to_string(at1.min_divider)),
            std::string::npos)
      << refused.message;
  j["firmware"]["slow_divider"] = at1.min_divider;
  const DesignResult fitting = synthesize(parse_config(j));
  ASSERT_EQ(fitting.status, DesignStatus::Done);
  const FitCheck fc = check_fit(fitting.design, cycle_budget(fitting.design));
  EXPECT_TRUE(fc.fits) << fc.message;
  EXPECT_LE(fc.load, 0.7);
  EXPECT_GT(fc.load, 0.6);  // the smallest divider is close to the limit
  // One divider less: the same code's budget (a design synthesized there may not calibrate: the
  // sampled loop can lock at some node, which is exit 3 and not the fit check's concern).
  Design below = fitting.design;
  below.realization.slow.divider = at1.min_divider - 1;
  EXPECT_FALSE(check_fit(below, cycle_budget(below)).fits);
  const std::string summary = design_summary(fitting);
  std::printf("%s", summary.c_str());
  EXPECT_NE(summary.find("fits          yes"), std::string::npos) << summary;
}
