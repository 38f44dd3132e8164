// The whole synthesis pipeline of DESIGN.md §2–§5: circuit bounds in, certified design out.
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"

namespace boostdesign {

enum class DesignStatus {
  Done,           // certified design
  Infeasible,     // α above ᾱ (or no common P at all), or no h reaches fs at a schedule node
  SolverFailure,  // both solvers failed
};

struct SlidingPoint {
  double vin_V = 0.0;
  double iload_A = 0.0;
  double pole_per_s = 0.0;
  double settling_time_s = 0.0;  // 4 / |pole|
};

struct Design {
  Config config;
  DutyBounds duty;
  Vector2 x_star;           // equilibrium at the nominal p
  Vector2 x_star_residual;  // A(σ*)x* + G p

  std::vector<LmiVertex> vertices;
  LmiProblem lmi_problem;
  LmiSolution lmi;                 // the emitted P (certified)
  LmiSolution analytic_center;     // primary solve (Ipopt, or the NLopt fallback)
  LmiSolution crosscheck;          // the other solver's analytic center
  double crosscheck_rel_diff = 0.0;
  DecayRateBound alpha_bound;
  bool fast_sliding_applied = false;  // lmi.objective = fast-sliding and its search succeeded
  std::string fast_sliding_message;   // the search's own account (empty for analytic-center)
  Matrix2 P;                       // = lmi.P as a fixed-size matrix

  std::vector<SlidingPoint> sliding;                 // for the emitted P
  std::vector<SlidingPoint> sliding_analytic_center; // for the analytic center's P

  ExoModel exo;
  Eigen::MatrixXd kappa;  // m×2
  Eigen::Matrix2d theta;
  std::vector<std::complex<double>> estimator_poles;
  double estimator_max_real_part = 0.0;  // of the whole (filtered) estimator, 1/s (< 0 required)

  double fs_target_Hz = 0.0;
  double h_nominal = 0.0;          // h at the nominal p as the controller uses it, 1/s
  double h_formula_nominal = 0.0;  // DESIGN.md §4 formula at the nominal p, 1/s
  double vo_offset_nominal_V = 0.0;  // reference correction at the nominal p, V
  HysteresisSchedule schedule;     // the controller's h and vo_offset tables
  HysteresisSchedule schedule_formula;  // h by the formula on the same grid
  FrequencyRange fs_range_fixed_h;
  CalibrationResult calibration;   // hysteresis.calibration = implementation (empty for formula)

  // Start-up: mode-0 rest points [vin/Ro + iLoad, vin] inside the band |s| < h at a schedule node
  // (the loop would stall there without the start-up rule, realization.hpp).
  struct RestPoint {
    double vin_V = 0.0, iload_A = 0.0, s = 0.0, h = 0.0;
  };
  std::vector<RestPoint> rest_points_in_band;

  ControllerRealization realization;  // every table the controller uses (simulator and C)
};

struct DesignResult {
  DesignStatus status = DesignStatus::SolverFailure;
  std::string message;  // why, when status != Done
  Design design;
};

// Runs the pipeline. Throws ConfigError only for configs that parse but cannot be
// designed for structural reasons (e.g. an unobservable exo-model).
DesignResult synthesize(const Config& cfg);

}  // namespace boostdesign
