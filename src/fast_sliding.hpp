// The "fast-sliding" P objective (DESIGN.md §4b): inside the LMI's feasible set, the P
// whose slowest sliding pole over the operating points is fastest (most negative).
//
// Search: NLopt LN_COBYLA (derivative-free) from the analytic center, over the trace-1
// per-unit P̃ (its last diagonal entry eliminated) and an epigraph variable τ:
//   minimize τ   s.t.  pole_i(P) ≤ τ                       for every operating point i,
//                      λ_min(P̃) ≥ margin_rel · λ_min(P̃_c),
//                      λ_min(-(Â_v'P̃ + P̃Â_v)) ≥ margin_rel · λ_min(-(Â_v'P̃_c + P̃_cÂ_v))  (all v),
// where P̃_c is the analytic center: the margins are fractions of the center's own. The
// sliding pole does not depend on P's scale, so the normalization trace P̃ = 1 stays.
// COBYLA may end marginally outside its constraints; the answer is then pulled back along
// the segment to the center (the constrained set is convex and contains the center) until
// every margin holds, and it is certified in physical units like any P.
#pragma once

#include <string>
#include <vector>

#include "boostdesign/model.hpp"
#include "lmi.hpp"

namespace boostdesign {

struct FastSlidingResult {
  LmiStatus status = LmiStatus::SolverFailure;  // Solved: a certified P at least as fast as the center's
  LmiSolution solution;                  // P (physical), P_scaled, normalization, certificate, solver info
  double slowest_pole_center_per_s = 0.0;  // slowest sliding pole of the analytic center, 1/s
  double slowest_pole_per_s = 0.0;         // slowest sliding pole of solution.P, 1/s (≤ the center's)
  std::vector<double> poles_per_s;         // sliding pole of solution.P at each given point, 1/s
  double margin_rel = 0.0;                 // the margin fraction used
  std::vector<double> margins_scaled;      // required λ_min per scaled block: P̃, then -LMI_v per vertex
  std::vector<double> min_eig_scaled;      // achieved λ_min per scaled block (≥ margins_scaled)
  double pullback = 1.0;   // fraction of the step center → optimiser's answer kept (1: none needed)
  std::string message;
};

// points: the operating points p = [vin, iLoad] (e.g. report_points(c)). The problem must
// be the 2-state boost LMI (boost_lmi_problem) and center its certified analytic center.
FastSlidingResult optimize_fast_sliding(const Circuit& c, const LmiProblem& problem,
                                        const LmiSolution& center, const std::vector<Vector2>& points,
                                        double margin_rel);

}  // namespace boostdesign
