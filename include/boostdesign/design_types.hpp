// The value types a synthesized Design holds (design.hpp): the LMI problem and its solution,
// the estimator realization, the hysteresis tables, the calibration's account and the controller
// realization. Public because Design holds them by value; the functions that compute them are
// internals (src/lmi.hpp, boost_lmi.hpp, estimator.hpp, hysteresis.hpp, calibration.hpp,
// realization.hpp).
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "boostdesign/model.hpp"

namespace boostdesign {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Polytopic Lyapunov LMI (DESIGN.md §3; the scaled formulation and the solvers: src/lmi.hpp).

struct LmiProblem {
  std::vector<MatrixXd> vertices;  // A_v, n×n, physical units (1/s)
  double alpha_per_s = 0.0;        // required decay rate α, 1/s
  VectorXd state_scale;            // T = diag(state_scale): per-unit bases (n), e.g. [I_base A, V_base V]
  double time_scale_per_s = 1.0;   // ω_base, 1/s: the scaled problem uses (A + αI)/ω_base
};

enum class LmiStatus {
  Solved,          // analytic center found and certified
  Infeasible,      // no P exists for this α (phase 1 proved it: min max-eig ≥ 0)
  SolverFailure,   // the solver stopped without an answer (iterations, numerical trouble)
};
const char* to_string(LmiStatus s);

// The independent check of P in physical units (certify, src/lmi.hpp).
struct Certificate {
  double min_eig_P = 0.0;             // λ_min(P) (> 0 required), units of P
  std::vector<double> max_eig_lmi;    // λ_max(A_v'P + P A_v + 2αP), one per vertex (< 0 required)
  bool valid = false;                 // P symmetric, finite, every condition strictly satisfied
};

struct SolverInfo {
  std::string name;       // "ipopt", "nlopt:LD_LBFGS", "nlopt:LN_COBYLA", ...
  std::string status;     // solver's own status text
  int iterations = 0;     // Ipopt iterations / NLopt objective evaluations
  int phase1_iterations = 0;  // Newton steps of the phase-1 start
  double time_s = 0.0;    // wall time of the solve (report only, never in outputs that must be byte-stable)
};

struct LmiSolution {
  LmiStatus status = LmiStatus::SolverFailure;
  MatrixXd P;             // physical units (n×n, state order of the vertices)
  MatrixXd P_scaled;      // P̃ = T' P T, per-unit coordinates, trace 1
  std::string normalization;   // e.g. "trace(T' P T) = 1, T = diag(100.6, 450)"
  Certificate certificate;     // of P in physical units
  SolverInfo solver;
  double barrier_value = 0.0;  // -log det P̃ - Σ_v log det(-(Â_v'P̃ + P̃Â_v)) at the solution
  double centrality = 0.0;     // squared Newton decrement of that barrier on trace P̃ = 1 (0 at the center)
  std::string message;         // human explanation (always set)
};

// What max_decay_rate (src/lmi.hpp) proved: ᾱ, its bisection bracket and the work spent.
struct DecayRateBound {
  double alpha_max_per_s = 0.0;    // largest α proven feasible (a strictly feasible P found)
  double alpha_upper_per_s = 0.0;  // smallest α proven infeasible
  double alpha_single_vertex_per_s = 0.0;  // min_v(-max Re λ(A_v)), the initial upper bracket
  bool feasible_at_zero = false;   // a common P exists for α = 0
  bool conclusive = true;          // every phase-1 test was conclusive
  int bisection_steps = 0;         // feasibility tests after the bracket
  int newton_steps = 0;            // phase-1 Newton steps in total
  std::string message;
};

// The boost converter's LMI (src/boost_lmi.hpp).

// One vertex of the polytope (lmi_vertices).
struct LmiVertex {
  double sigma = 0.0;   // duty-cycle vertex σ*
  double Ro_ohm = 0.0;  // load-resistance vertex
  Parasitics parasitics;  // parasitic vertex (a corner of their ranges; the design's values without)
};

// Parameter estimator (DESIGN.md §5; gains and realizations: src/estimator.hpp).

// Exo-system ζ' = A_p ζ, p = C_p ζ.
struct ExoModel {
  Eigen::MatrixXd A_p;  // m×m
  Eigen::MatrixXd C_p;  // 2×m
};

// An estimator as one linear system ξ' = F ξ + B_σ x, p̂ = H ξ + J x, started at
// ξ_0 = init_p p̂_0 + init_x x_0 (the filtered and the basic form: src/estimator.hpp).
struct EstimatorRealization {
  int m = 0;  // exo-state dimension
  int r = 0;  // number of first-order filters
  Eigen::MatrixXd F;       // n×n, 1/s
  Eigen::MatrixXd B0, B1;  // n×2, mode σ = 0 and σ = 1
  Eigen::MatrixXd H;       // 2×n
  Eigen::MatrixXd J;       // 2×2
  Eigen::MatrixXd init_p;  // n×2
  Eigen::MatrixXd init_x;  // n×2
  // Discontinuous conduction (diode rectifier only, docs/plant.md §3 "Estimator in DCM"): iL is
  // held at 0, so the iL row of the plant carries no information on p; the estimator's own
  // model of that row is then x'_0 = 0 (A and G rows 0 zero) in F_dcm, B_dcm.
  bool dcm = false;
  Eigen::MatrixXd F_dcm, B_dcm;  // n×n, n×2
};

// The estimator sampled every T, exact at the samples (the method: sample_estimator,
// src/estimator.hpp): ξ_k = ξ_{k-1} + (Fd - I) ξ_{k-1} + E_prev,σ x_{k-1} + E_curr,σ x_k.
struct SampledEstimator {
  double period_s = 0.0;
  Eigen::MatrixXd Phi_minus_I;  // n×n, Fd - I = e^{FT} - I
  Eigen::MatrixXd E_prev[2];    // n×2 per mode σ held over the period: weight of x_{k-1}
  Eigen::MatrixXd E_curr[2];    // n×2: weight of x_k
  // A period in discontinuous conduction (EstimatorRealization::dcm): the same update with
  // Fd_dcm - I, E_prev_dcm, E_curr_dcm, p2 taken from the vC row alone (p1 does not act on the
  // plant while iL = 0). A period that starts in "off" and reaches iL = 0 blends the off and dcm
  // tables by the predicted share of each (docs/plant.md §3).
  bool dcm = false;
  Eigen::MatrixXd Phi_minus_I_dcm, E_prev_dcm, E_curr_dcm;
  // The off-mode ramp in the estimator's coordinates over one period, T iL' = ramp_iL iL + ramp_z
  // z + ramp_p1 p̂1 (ramp_iL 1, the others A/V): predicts when iL reaches 0 in the coming period.
  double ramp_iL = 0.0, ramp_z = 0.0, ramp_p1 = 0.0;
  // A sample with iL at or below this (A) counts as iL = 0: measurement noise (3σ) and one
  // quantization step of the iL channel, whichever is larger.
  double dcm_iL_threshold_A = 0.0;
};

// Hysteresis (DESIGN.md §4; the formulas: src/hysteresis.hpp).

// h on a grid over [vin.min, vin.max] × [iload.min, iload.max], row-major: h[i_vin * n_iload + j].
// Firmware interpolates bilinearly between grid nodes and clamps to the box edges.
struct HysteresisSchedule {
  std::vector<double> vin_V;     // n_vin nodes, ascending
  std::vector<double> iload_A;   // n_iload nodes, ascending (one node when min == max)
  std::vector<double> h;         // n_vin × n_iload
  // Reference correction v_r - vo* (V) on the same grid (hysteresis calibration; empty = 0).
  std::vector<double> vo_offset;
  double lookup(double vin, double iload) const;  // h, bilinear, clamped
  double offset(double vin, double iload) const;  // vo_offset, bilinear, clamped (0 if empty)
};

// Lowest and highest fs over the operating box for one fixed h (fixed_h_frequency_range).
struct FrequencyRange {
  double min_Hz = 0.0;
  double max_Hz = 0.0;
};

// Hysteresis calibration (docs/calibration.md; src/calibration.hpp).

// The steady state of the closed loop at one operating point, for a given h and correction.
struct SteadyState {
  bool ok = false;            // a periodic switching steady state was found
  std::string why;            // when not ok
  double fs_Hz = 0.0;         // mean switching frequency
  double vo_mean_V = 0.0;     // time-averaged vo
  double iL_mean_A = 0.0;     // time-averaged iL
  double iL_ripple_pp_A = 0.0;  // max - min of iL over the steady state
  double vo_ripple_pp_V = 0.0;  // max - min of vo
};

// How the implementation's steady state is computed.
enum class SteadyStateMethod {
  PeriodicOrbit,    // continuous comparator, no noise, two-phase plant: Newton on the exact closed-form orbit
  Simulation,       // sampled comparator, noise or a measurement chain: a seeded simulation on the step grid
  ExactSimulation,  // continuous comparator, no noise, other plants (diode, ESR, dead time): the exact engine
};
const char* to_string(SteadyStateMethod m);

struct CalibrationNode {
  double vin_V = 0.0, iload_A = 0.0;
  double h_formula = 0.0;       // DESIGN.md §4 (1/s)
  double h = 0.0;               // calibrated (1/s)
  double vo_offset_V = 0.0;     // reference correction v_r - vo* (V)
  SteadyState formula;          // the implementation with h_formula and no correction
  SteadyState calibrated;       // with h and the correction
  int evaluations = 0;          // steady-state computations spent on this node
};

enum class CalibrationStatus {
  Ok,           // every node reaches fs = target and mean vo = vo*
  Unreachable,  // some node cannot: `message` names it and the reason
};

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::Ok;
  std::string message;
  SteadyStateMethod method = SteadyStateMethod::Simulation;
  std::vector<CalibrationNode> nodes;  // row-major over the schedule grid (vin, then iLoad)
  // Worst |fs/fs* - 1| and |vo/vo* - 1| over the nodes, with h_formula and after calibration.
  double worst_fs_dev_formula = 0.0, worst_fs_dev = 0.0;
  double worst_vo_dev_formula = 0.0, worst_vo_dev = 0.0;
  int evaluations = 0;
};

// The controller realization (ARCHITECTURE.md "A realization printed, never re-derived"): every
// table the switching controller uses, computed once by the design. The simulator's
// SwitchingController and the generated C both read these tables; neither recomputes them.
// The slow path of the multi-rate controller (docs/firmware.md "Multi-rate controller"): the
// estimator updated once every N fast samples from per-mode sums the fast path accumulates. Over
// block K (fast samples j = 1..N, x_0 the last sample of the previous block) the sampled estimator
// of one fast period, ξ_j = Φ ξ_{j-1} + u_j, u_j = E_prev,σ x_{j-1} + E_curr,σ x_j, is summed as
//   ξ_N = Φ^N ξ_0 + W Σ_j u_j,   W = (1/N) Σ_{i<N} Φ^i,
// which is exact when u_j is constant over the block, and at a fixed point (steady state) for any
// u_j with that mean; Φ^N keeps the estimator's own dynamics exact at every N. With the sums the
// fast path keeps, S_σ = Σ_{σ_{j-1}=σ} x_j and the on-time rise R = Σ_{σ_{j-1}=1} (x_j - x_{j-1}),
//   W Σ u = W_all (S_0 + S_1) + W_ends (x_0 - x_N) + W_prev1 (S_1 - R) + W_curr1 S_1,
// W_all = W (E_prev,0 + E_curr,0), W_ends = W E_prev,0, W_prev1 = W (E_prev,1 - E_prev,0),
// W_curr1 = W (E_curr,1 - E_curr,0).
struct SlowPath {
  bool split = false;              // fast/slow split (firmware.slow_divider > 1, or asked for)
  int divider = 1;                 // N: fast samples per slow period
  Eigen::MatrixXd PhiN_minus_I;    // n×n, e^{F N T} - I
  Eigen::MatrixXd W_all, W_ends, W_prev1, W_curr1;  // n×2 each
  long stall_blocks = 1;           // slow periods without a switch before the band is dropped
};

struct ControllerRealization {
  double period_s = 0.0;             // control period T = 1/f_ctrl, s
  bool continuous_comparator = false;  // comparator acts between samples (simulation.event_located)
  Matrix2 PD = Matrix2::Zero();      // P D: s(x) = (x - x*)' P D x (DESIGN.md §4)
  // x*(p̂) = [v_r (v_r/Ro + p̂2) / max(u, p1_floor), v_r], v_r = vo* + vo_offset(p̂), u = p̂1 for the
  // ideal converter (DESIGN.md §2
  // with the reference correction of the calibration).
  double vo_ref_V = 0.0;
  double inv_Ro_per_ohm = 0.0;       // 1 / Ro nominal
  double p1_floor_V = 0.0;
  // With losses max(p̂1, ·) holds the equivalent input voltage u(p̂, v_r) instead (docs/plant.md §2).
  LossCoefficients loss;
  bool h_scheduled = true;           // h and vo_offset from the tables (else the nominal values)
  HysteresisSchedule schedule;       // h (1/s) and vo_offset (V) on the uniform (vin, iLoad) grid
  double h_nominal = 0.0;            // at the nominal p, 1/s
  double vo_offset_nominal_V = 0.0;  // at the nominal p, V
  EstimatorRealization estimator;    // continuous ξ' = F ξ + B_σ x, p̂ = H ξ + J x
  SampledEstimator sampled;          // the same, exact at the samples (period_s)
  long stall_samples = 1;            // start-up/stall rule, samples (kStallPeriods / (fs T))
  double dither_rel = 0.0;           // threshold dither amplitude a (0: none, and no timing-error shaping)
  SlowPath slow;                     // the multi-rate split (slow.split false: one rate)
};

}  // namespace boostdesign
