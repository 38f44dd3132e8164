#include "boost_lmi.hpp"

#include <cmath>

namespace boostdesign {

std::vector<LmiVertex> lmi_vertices(const Circuit& c) {
  const DutyBounds d = duty_bounds(c);
  std::vector<LmiVertex> v;
  const bool ro_range = c.Ro_ohm.min != c.Ro_ohm.max;
  const std::vector<Parasitics> corners = parasitic_corners(c);
  for (double sigma : {d.sigma_star_min, d.sigma_star_max}) {
    for (double Ro : ro_range ? std::vector<double>{c.Ro_ohm.min, c.Ro_ohm.max} : std::vector<double>{c.Ro_ohm.nominal})
      for (const Parasitics& q : corners) v.push_back({sigma, Ro, q});
  }
  return v;
}

PerUnitBase per_unit_base(const Circuit& c) {
  const double Z_base = std::sqrt(c.L_H / c.C_F);
  return {c.vo_ref_V, c.vo_ref_V / Z_base, 1.0 / std::sqrt(c.L_H * c.C_F)};
}

LmiProblem boost_lmi_problem(const Circuit& c, double alpha_per_s) {
  LmiProblem problem;
  for (const LmiVertex& v : lmi_vertices(c))
    problem.vertices.push_back(averaged_matrix(with_parasitics(c, v.parasitics), v.sigma, v.Ro_ohm));
  problem.alpha_per_s = alpha_per_s;
  const PerUnitBase base = per_unit_base(c);
  problem.state_scale = Eigen::Vector2d(base.I_base_A, base.V_base_V);
  problem.time_scale_per_s = base.omega_base_per_s;
  return problem;
}

}  // namespace boostdesign
