// Hysteresis calibration (docs/calibration.md): residuals at the nodes of the deterministic
// method, re-checked by an independent steady-state evaluation; the "formula" mode keeps the
// paper's law; the interpolation error between nodes on a grid 4× finer, stated.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "calibration.hpp"
#include "hysteresis.hpp"

namespace bd = boostdesign;

namespace {

// The paper circuit with a continuous comparator and no noise: the periodic-orbit method.
const bd::Design& orbit_design() {
  static const bd::Design d = [] {
    bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.simulation.event_located = true;
    cfg.simulation.noise.power = 0.0;
    const bd::DesignResult r = bd::synthesize(cfg);
    EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

}  // namespace

// Every node: fs and mean vo on target within 1e-6 relative, as the calibration reports them and
// as a fresh evaluation of the steady state at the stored (h, vo_offset) finds them.
TEST(Calibration, PeriodicOrbitResidualsAtTheNodesAreBelowOnePpm) {
  const bd::Design& d = orbit_design();
  const bd::CalibrationResult& c = d.calibration;
  ASSERT_EQ(c.status, bd::CalibrationStatus::Ok) << c.message;
  EXPECT_EQ(c.method, bd::SteadyStateMethod::PeriodicOrbit);
  ASSERT_EQ(c.nodes.size(), d.schedule.h.size());
  const bd::LoopModel L = bd::loop_model(d);
  double worst_fs = 0.0, worst_vo = 0.0;
  for (size_t k = 0; k < c.nodes.size(); ++k) {
    const bd::CalibrationNode& n = c.nodes[k];
    EXPECT_EQ(d.schedule.h[k], n.h);
    EXPECT_EQ(d.schedule.vo_offset[k], n.vo_offset_V);
    const bd::SteadyState s = bd::steady_state(d, L, bd::Vector2(n.vin_V, n.iload_A), n.h, n.vo_offset_V);
    ASSERT_TRUE(s.ok) << s.why;
    worst_fs = std::max(worst_fs, std::fabs(s.fs_Hz / d.fs_target_Hz - 1.0));
    worst_vo = std::max(worst_vo, std::fabs(s.vo_mean_V / d.config.circuit.vo_ref_V - 1.0));
    // The formula's h is a first-order statement: the orbit differs from it, but only slightly.
    EXPECT_NEAR(n.h / n.h_formula, 1.0, 0.01) << n.vin_V << " " << n.iload_A;
  }
  std::cout << "[figure] periodic-orbit calibration residuals: |fs/fs* - 1| " << worst_fs << ", |vo/vo* - 1| "
            << worst_vo << ", " << c.evaluations << " orbit solves\n";
  EXPECT_LE(worst_fs, 1e-6);
  EXPECT_LE(worst_vo, 1e-6);
}

// Between the nodes the tables are bilinear: on a grid 4× finer the steady state at the
// interpolated (h, vo_offset) misses the targets by the interpolation error, stated here.
TEST(Calibration, InterpolationErrorOnAFourTimesFinerGrid) {
  const bd::Design& d = orbit_design();
  const bd::LoopModel L = loop_model(d);
  const bd::Circuit& c = d.config.circuit;
  double worst_fs = 0.0, worst_vo = 0.0;
  const int nv = 4 * (static_cast<int>(d.schedule.vin_V.size()) - 1), ni = 4 * (static_cast<int>(d.schedule.iload_A.size()) - 1);
  for (int i = 0; i <= nv; ++i)
    for (int j = 0; j <= ni; ++j) {
      const double vin = c.vin_V.min + (c.vin_V.max - c.vin_V.min) * i / nv;
      const double il = c.iload_A.min + (c.iload_A.max - c.iload_A.min) * j / ni;
      const bd::SteadyState s =
          bd::steady_state(d, L, bd::Vector2(vin, il), d.schedule.lookup(vin, il), d.schedule.offset(vin, il));
      ASSERT_TRUE(s.ok) << s.why;
      worst_fs = std::max(worst_fs, std::fabs(s.fs_Hz / d.fs_target_Hz - 1.0));
      worst_vo = std::max(worst_vo, std::fabs(s.vo_mean_V / c.vo_ref_V - 1.0));
    }
  std::cout << "[figure] interpolation error on the 4x finer grid: |fs/fs* - 1| " << worst_fs << ", |vo/vo* - 1| "
            << worst_vo << "\n";
  EXPECT_LE(worst_fs, 0.005);  // well inside the noise-free criterion of 2 %
  EXPECT_LE(worst_vo, 5e-5);   // a tenth of the noise-free criterion of 0.05 %
}

// "formula" keeps DESIGN.md §4: h at the nodes is the formula's, no correction, no dither.
TEST(Calibration, FormulaModeKeepsThePapersLaw) {
  bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
  cfg.hysteresis.calibration = bd::HysteresisCalibration::Formula;
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::Design& d = r.design;
  EXPECT_TRUE(d.calibration.nodes.empty());
  EXPECT_EQ(d.realization.dither_rel, 0.0);
  for (size_t k = 0; k < d.schedule.h.size(); ++k) {
    EXPECT_EQ(d.schedule.h[k], d.schedule_formula.h[k]);
    EXPECT_EQ(d.schedule.vo_offset[k], 0.0);
  }
  EXPECT_NEAR(d.h_nominal, 7.0149, 1e-4);  // the paper design's h at 350 V, 0 A (README)
}
