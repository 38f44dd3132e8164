#include "lmi_barrier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "units.hpp"

namespace boostdesign::detail {

namespace {

// Newton centering stops when λ²/2 ≤ this (λ: Newton decrement; per-unit problem).
constexpr double kCenteringTol = 1e-11;
// Barrier parameter growth t ← kBarrierGrowth t between centerings.
constexpr double kBarrierGrowth = 20.0;
// Backtracking line search: Armijo fraction and step reduction.
constexpr double kArmijo = 0.25;
constexpr double kBacktrack = 0.5;
constexpr int kMaxBacktracks = 80;
// Conservative factor on the gap bound ν/t (centering is only approximate).
constexpr double kGapSafety = 1.5;

double max_eigenvalue(const MatrixXd& S) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(S, Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}
double min_eigenvalue(const MatrixXd& S) {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(S, Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

// In-place Cholesky factorization of the symmetric d×d matrix whose lower triangle A holds
// (column-major): A ← L, L L' = A. False unless positive definite with a finite factor.
inline bool cholesky_lower(double* A, int d) {
  for (int c = 0; c < d; ++c) {
    double diag = A[c + d * c];
    for (int p = 0; p < c; ++p) diag -= A[c + d * p] * A[c + d * p];
    if (!(diag > 0.0) || !std::isfinite(diag)) return false;
    const double l = std::sqrt(diag);
    A[c + d * c] = l;
    for (int r = c + 1; r < d; ++r) {
      double v = A[r + d * c];
      for (int p = 0; p < c; ++p) v -= A[r + d * p] * A[c + d * p];
      A[r + d * c] = v / l;
    }
  }
  return true;
}

// x ← (L L')^-1 x for the factor of cholesky_lower.
void cholesky_solve(const double* L, int d, double* x) {
  for (int r = 0; r < d; ++r) {
    double v = x[r];
    for (int p = 0; p < r; ++p) v -= L[r + d * p] * x[p];
    x[r] = v / L[r + d * r];
  }
  for (int r = d - 1; r >= 0; --r) {
    double v = x[r];
    for (int p = r + 1; p < d; ++p) v -= L[p + d * r] * x[p];
    x[r] = v / L[r + d * r];
  }
}

// Equality-constrained Newton direction for min f(y) s.t. a'y = const (y already on the
// plane): d = -H^-1 (r + a w), a'd = 0. Returns false if H is not positive definite.
// By Eigen's LLT: the deep point, whose rounding the solvers' answers (and the golden
// headers) inherit.
bool newton_direction(const MatrixXd& H, const VectorXd& r, const VectorXd& a, VectorXd& d) {
  Eigen::LLT<MatrixXd> llt(H);
  if (llt.info() != Eigen::Success) return false;
  const VectorXd Hr = llt.solve(r);
  const VectorXd Ha = llt.solve(a);
  const double w = -a.dot(Hr) / a.dot(Ha);
  d = -(Hr + w * Ha);
  return d.allFinite();
}

// The same by plain loops on reused storage: the feasibility tests of the bisection.
bool newton_direction_unrolled(const MatrixXd& H, const VectorXd& r, const VectorXd& a, Phase1Workspace& ws,
                               VectorXd& d) {
  const int K = static_cast<int>(H.rows());
  ws.H.resize(static_cast<size_t>(K) * static_cast<size_t>(K));
  for (int c = 0; c < K; ++c)
    for (int i = c; i < K; ++i) ws.H[static_cast<size_t>(i + K * c)] = H(i, c);
  if (!cholesky_lower(ws.H.data(), K)) return false;
  ws.Hr = r;
  ws.Ha = a;
  cholesky_solve(ws.H.data(), K, ws.Hr.data());
  cholesky_solve(ws.H.data(), K, ws.Ha.data());
  const double w = -a.dot(ws.Hr) / a.dot(ws.Ha);
  d = -(ws.Hr + w * ws.Ha);
  return d.allFinite();
}

}  // namespace

int AffineBlocks::barrier_degree() const {
  int nu = 0;
  for (const MatrixXd& F : constant) nu += static_cast<int>(F.rows());
  return nu;
}

namespace {

// Block j's share of evaluate_barrier. D > 0: the block dimension fixed at compile time (the
// loops unroll); D = 0: d given at run time.
template <int D>
bool add_block(const AffineBlocks& blocks, size_t j, int d_runtime, const VectorXd& y, int order,
               BarrierEval& out, BarrierWorkspace& ws) {
  const int d = D > 0 ? D : d_runtime;
  const int K = blocks.num_vars;
  const std::vector<MatrixXd>& Fk = blocks.coefficient[j];
  const double* F0 = blocks.constant[j].data();
  const size_t dd = static_cast<size_t>(d) * static_cast<size_t>(d);
  if (ws.F.size() < dd) ws.F.resize(dd);
  double* F = ws.F.data();
  // Lower triangle of F_j(y) (every F_jk is symmetric).
  for (int c = 0; c < d; ++c)
    for (int r = c; r < d; ++r) F[r + d * c] = F0[r + d * c];
  for (int k = 0; k < K; ++k) {
    const double yk = y(k);
    const double* G = Fk[static_cast<size_t>(k)].data();
    for (int c = 0; c < d; ++c)
      for (int r = c; r < d; ++r) F[r + d * c] += yk * G[r + d * c];
  }
  if (!cholesky_lower(F, d)) return false;
  double log_det = 0.0;
  for (int i = 0; i < d; ++i) log_det += 2.0 * std::log(F[i + d * i]);  // log det F = 2 Σ log L_ii
  out.value -= log_det;
  if (order < 1) return true;
  // W_k = L^-1 F_jk L^-T: tr(F^-1 F_jk) = tr(W_k), tr(F^-1 F_jk F^-1 F_jl) = <W_k, W_l>.
  // X = L^-1 F_jk by forward substitution, then W_k = L^-1 X' (F_jk symmetric), lower
  // triangle only.
  if (ws.X.size() < dd) ws.X.resize(dd);
  if (ws.W.size() < dd * static_cast<size_t>(K)) ws.W.resize(dd * static_cast<size_t>(K));
  double* X = ws.X.data();
  for (int k = 0; k < K; ++k) {
    const double* G = Fk[static_cast<size_t>(k)].data();
    double* W = ws.W.data() + dd * static_cast<size_t>(k);
    for (int c = 0; c < d; ++c)
      for (int r = 0; r < d; ++r) {
        double v = G[r + d * c];
        for (int p = 0; p < r; ++p) v -= F[r + d * p] * X[p + d * c];
        X[r + d * c] = v / F[r + d * r];
      }
    // Column c of W is L^-1 times row c of X; its entries above the diagonal are those
    // of the earlier columns (W symmetric).
    for (int c = 0; c < d; ++c)
      for (int r = c; r < d; ++r) {
        double v = X[c + d * r];
        for (int p = 0; p < c; ++p) v -= F[r + d * p] * W[c + d * p];
        for (int p = c; p < r; ++p) v -= F[r + d * p] * W[p + d * c];
        W[r + d * c] = v / F[r + d * r];
      }
    double trace = 0.0;
    for (int i = 0; i < d; ++i) trace += W[i + d * i];
    out.gradient(k) -= trace;
  }
  if (order < 2) return true;
  double* H = out.hessian.data();
  for (int k = 0; k < K; ++k) {
    const double* Wk = ws.W.data() + dd * static_cast<size_t>(k);
    for (int l = 0; l <= k; ++l) {
      const double* Wl = ws.W.data() + dd * static_cast<size_t>(l);
      double diag = 0.0, off = 0.0;
      for (int c = 0; c < d; ++c) {
        diag += Wk[c + d * c] * Wl[c + d * c];
        for (int r = c + 1; r < d; ++r) off += Wk[r + d * c] * Wl[r + d * c];
      }
      const double h = diag + 2.0 * off;
      H[k + K * l] += h;
      if (l != k) H[l + K * k] += h;
    }
  }
  return true;
}

// Both evaluators' start: out cleared for `order` (value, then gradient, then Hessian of K
// unknowns) and not in the domain; false when y is not finite.
bool begin_evaluation(int K, const VectorXd& y, int order, BarrierEval& out) {
  out.in_domain = false;
  out.value = 0.0;
  if (order >= 1) out.gradient.setZero(K);
  if (order >= 2) out.hessian.setZero(K, K);
  return y.allFinite();
}

}  // namespace

bool evaluate_barrier(const AffineBlocks& blocks, const VectorXd& y, int order, BarrierEval& out,
                      BarrierWorkspace& ws) {
  const int K = blocks.num_vars;
  if (!begin_evaluation(K, y, order, out)) return false;
  if (ws.Wm.size() != static_cast<size_t>(K)) ws.Wm.resize(static_cast<size_t>(K));
  for (size_t j = 0; j < blocks.constant.size(); ++j) {
    const std::vector<MatrixXd>& Fk = blocks.coefficient[j];
    ws.Fm = blocks.constant[j];
    for (int k = 0; k < K; ++k) ws.Fm.noalias() += y(k) * Fk[static_cast<size_t>(k)];
    ws.llt.compute(ws.Fm);
    if (ws.llt.info() != Eigen::Success) return false;
    ws.L = ws.llt.matrixL();
    double log_det = 0.0;
    for (Eigen::Index i = 0; i < ws.L.rows(); ++i) {
      const double d = ws.L(i, i);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      log_det += 2.0 * std::log(d);  // log det F = 2 Σ log L_ii
    }
    out.value -= log_det;
    if (order < 1) continue;
    // L^-1 once (the blocks are tiny; lazy products avoid the blocked kernels' set-up).
    ws.Linv.setIdentity(ws.L.rows(), ws.L.cols());
    ws.L.triangularView<Eigen::Lower>().solveInPlace(ws.Linv);
    for (int k = 0; k < K; ++k) {
      // W_k = L^-1 F_jk L^-T: tr(F^-1 F_jk) = tr(W_k), tr(F^-1 F_jk F^-1 F_jl) = <W_k, W_l>.
      MatrixXd& W = ws.Wm[static_cast<size_t>(k)];
      ws.Xm.noalias() = ws.Linv.lazyProduct(Fk[static_cast<size_t>(k)]);
      W.noalias() = ws.Xm.lazyProduct(ws.Linv.transpose());
      out.gradient(k) -= W.trace();
    }
    if (order < 2) continue;
    for (int k = 0; k < K; ++k)
      for (int l = 0; l <= k; ++l) {
        const double h = ws.Wm[static_cast<size_t>(k)].cwiseProduct(ws.Wm[static_cast<size_t>(l)]).sum();
        out.hessian(k, l) += h;
        if (l != k) out.hessian(l, k) += h;
      }
  }
  out.in_domain = std::isfinite(out.value);
  return out.in_domain;
}

bool evaluate_barrier_unrolled(const AffineBlocks& blocks, const VectorXd& y, int order, BarrierEval& out,
                               BarrierWorkspace& ws) {
  const int K = blocks.num_vars;
  if (!begin_evaluation(K, y, order, out)) return false;
  for (size_t j = 0; j < blocks.constant.size(); ++j) {
    const int d = static_cast<int>(blocks.constant[j].rows());
    const bool ok = d == 2   ? add_block<2>(blocks, j, d, y, order, out, ws)
                    : d == 3 ? add_block<3>(blocks, j, d, y, order, out, ws)
                             : add_block<0>(blocks, j, d, y, order, out, ws);
    if (!ok) return false;
  }
  out.in_domain = std::isfinite(out.value);
  return out.in_domain;
}

BarrierEval evaluate_barrier(const AffineBlocks& blocks, const VectorXd& y, int order) {
  BarrierEval out;
  BarrierWorkspace ws;
  evaluate_barrier(blocks, y, order, out, ws);
  return out;
}

int entry_index(int i, int j) {
  if (i > j) std::swap(i, j);
  return j * (j + 1) / 2 + i;
}

ScaledLmi make_scaled_lmi(const LmiProblem& problem) {
  ScaledLmi s;
  s.n = static_cast<int>(problem.vertices.front().rows());
  s.m = s.n * (s.n + 1) / 2;
  s.T = problem.state_scale;
  s.trace_row = VectorXd::Zero(s.m);
  s.basis.assign(static_cast<size_t>(s.m), MatrixXd::Zero(s.n, s.n));
  for (int j = 0; j < s.n; ++j)
    for (int i = 0; i <= j; ++i) {
      MatrixXd& E = s.basis[static_cast<size_t>(entry_index(i, j))];
      E(i, j) = 1.0;
      E(j, i) = 1.0;
      if (i == j) s.trace_row(entry_index(i, j)) = 1.0;
    }
  const MatrixXd I = MatrixXd::Identity(s.n, s.n);
  for (const MatrixXd& A : problem.vertices) {
    // Â = T^-1 (A + αI) T / ω_base (DESIGN.md §3, per-unit coordinates x = T x̃).
    const MatrixXd shifted = A + problem.alpha_per_s * I;
    MatrixXd hat(s.n, s.n);
    for (int i = 0; i < s.n; ++i)
      for (int j = 0; j < s.n; ++j)
        hat(i, j) = shifted(i, j) * s.T(j) / (s.T(i) * problem.time_scale_per_s);
    s.shifted.push_back(hat);
  }
  return s;
}

MatrixXd to_matrix(const ScaledLmi& s, const VectorXd& x) {
  MatrixXd P = MatrixXd::Zero(s.n, s.n);
  for (int k = 0; k < s.m; ++k) P += x(k) * s.basis[static_cast<size_t>(k)];
  return P;
}

VectorXd to_vector(const ScaledLmi& s, const MatrixXd& P_scaled) {
  VectorXd x(s.m);
  for (int j = 0; j < s.n; ++j)
    for (int i = 0; i <= j; ++i) x(entry_index(i, j)) = 0.5 * (P_scaled(i, j) + P_scaled(j, i));
  return x;
}

MatrixXd scaled_lmi_matrix(const ScaledLmi& s, int v, const MatrixXd& P_scaled) {
  const MatrixXd& Ah = s.shifted[static_cast<size_t>(v)];
  return Ah.transpose() * P_scaled + P_scaled * Ah;
}

AffineBlocks center_blocks(const ScaledLmi& s) {
  AffineBlocks b;
  b.num_vars = s.m;
  b.constant.push_back(MatrixXd::Zero(s.n, s.n));
  b.coefficient.push_back(s.basis);
  for (size_t v = 0; v < s.shifted.size(); ++v) {
    b.constant.push_back(MatrixXd::Zero(s.n, s.n));
    std::vector<MatrixXd> coeff;
    for (const MatrixXd& E : s.basis) coeff.push_back(-scaled_lmi_matrix(s, static_cast<int>(v), E));
    b.coefficient.push_back(coeff);
  }
  return b;
}

AffineBlocks phase1_blocks(const ScaledLmi& s) {
  AffineBlocks b = center_blocks(s);
  b.num_vars = s.m + 1;
  b.coefficient[0].push_back(MatrixXd::Zero(s.n, s.n));
  for (size_t j = 1; j < b.coefficient.size(); ++j)
    b.coefficient[j].push_back(MatrixXd::Identity(s.n, s.n));
  return b;
}

MatrixXd to_physical(const ScaledLmi& s, const MatrixXd& P_scaled) {
  const VectorXd Tinv = s.T.cwiseInverse();
  MatrixXd P = Tinv.asDiagonal() * P_scaled * Tinv.asDiagonal();
  return 0.5 * (P + P.transpose());
}

std::string normalization_text(const ScaledLmi& s) {
  std::string t = "trace(T' P T) = 1, T = diag(";
  for (int i = 0; i < s.n; ++i) {
    if (i > 0) t += ", ";
    t += format_number(s.T(i));
  }
  return t + ")";
}

bool problem_is_well_formed(const LmiProblem& problem, std::string& reason) {
  if (problem.vertices.empty()) {
    reason = "the LMI problem has no vertex matrices";
    return false;
  }
  const Eigen::Index n = problem.vertices.front().rows();
  if (n < 1) {
    reason = "the vertex matrices are empty";
    return false;
  }
  for (const MatrixXd& A : problem.vertices)
    if (A.rows() != n || A.cols() != n || !A.allFinite()) {
      reason = "every vertex matrix must be finite and " + std::to_string(n) + "x" + std::to_string(n);
      return false;
    }
  if (problem.state_scale.size() != n || !problem.state_scale.allFinite() ||
      problem.state_scale.minCoeff() <= 0.0) {
    reason = "state_scale must have " + std::to_string(n) + " finite positive entries";
    return false;
  }
  if (!std::isfinite(problem.time_scale_per_s) || problem.time_scale_per_s <= 0.0) {
    reason = "time_scale_per_s must be finite and positive";
    return false;
  }
  if (!std::isfinite(problem.alpha_per_s)) {
    reason = "alpha must be finite";
    return false;
  }
  return true;
}

std::vector<double> block_min_eigenvalues(const ScaledLmi& s, const VectorXd& x) {
  const MatrixXd P = to_matrix(s, x);
  std::vector<double> out{min_eigenvalue(P)};
  for (size_t v = 0; v < s.shifted.size(); ++v)
    out.push_back(-max_eigenvalue(scaled_lmi_matrix(s, static_cast<int>(v), P)));
  return out;
}

MatrixXd trace_plane_basis(const ScaledLmi& s) {
  const int dim = s.m - 1;
  MatrixXd N = MatrixXd::Zero(s.m, dim);
  N.topRows(dim).setIdentity();
  N.row(s.m - 1) = -s.trace_row.head(dim).transpose();  // x_last = 1 - Σ other diagonal entries
  return N;
}

double centering_decrement2(const ScaledLmi& s, const VectorXd& x) {
  if (s.m == 1) return 0.0;  // the plane is a single point
  const BarrierEval e = evaluate_barrier(center_blocks(s), x, 2);
  if (!e.in_domain) return std::numeric_limits<double>::infinity();
  // In tangent coordinates: no cancellation between the gradient's large normal component
  // (the multiplier of trace P̃ = 1) and the tangent step.
  const MatrixXd N = trace_plane_basis(s);
  const VectorXd gz = N.transpose() * e.gradient;
  Eigen::LLT<MatrixXd> llt(N.transpose() * e.hessian * N);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return gz.dot(llt.solve(gz));
}

namespace {

// phase1 with the blocks given, or built here when needed (given == nullptr).
FeasibilityResult phase1_impl(const ScaledLmi& s, const AffineBlocks* given, Phase1Goal goal,
                              const MatrixXd* warm_start, Phase1Workspace& ws) {
  FeasibilityResult result;
  const int m = s.m;
  // Start: the warm start if it is a valid normalised P̃ ≻ 0, else P̃ = I/n.
  VectorXd x = s.trace_row / static_cast<double>(s.n);
  if (warm_start != nullptr && warm_start->rows() == s.n && warm_start->cols() == s.n) {
    const VectorXd xw = to_vector(s, *warm_start);
    if (xw.allFinite() && std::fabs(s.trace_row.dot(xw) - 1.0) < 1e-12 && min_eigenvalue(to_matrix(s, xw)) > 0.0)
      x = xw;
  }
  double worst = -std::numeric_limits<double>::infinity();
  const MatrixXd P0 = to_matrix(s, x);
  for (size_t v = 0; v < s.shifted.size(); ++v)
    worst = std::max(worst, max_eigenvalue(scaled_lmi_matrix(s, static_cast<int>(v), P0)));
  result.max_eig = worst;
  result.P_scaled = P0;
  result.conclusive = true;
  if (worst < 0.0 && goal == Phase1Goal::AnyPoint) {
    result.feasible = true;
    result.message = "the starting P is strictly feasible";
    return result;
  }
  if (m == 1) {
    // n = 1: trace P̃ = 1 leaves the single point P̃ = 1.
    result.feasible = worst < 0.0;
    result.message = result.feasible ? "P = T^-T T^-1 is strictly feasible (n = 1)"
                                     : "no P exists (n = 1 and the only normalised point fails)";
    return result;
  }

  AffineBlocks built;
  if (given == nullptr) built = phase1_blocks(s);
  const AffineBlocks& blocks = given != nullptr ? *given : built;
  const double nu = static_cast<double>(blocks.barrier_degree());
  const double delta = worst < 0.0 ? 0.5 * std::fabs(worst) : 0.5 * (1.0 + std::fabs(worst));
  VectorXd& y = ws.y;
  y.resize(m + 1);
  y.head(m) = x;
  y(m) = worst + delta;
  // Start with the s-gradient of the barrier balanced against t.
  double t = static_cast<double>(s.n * static_cast<int>(s.shifted.size())) / delta;
  VectorXd& a = ws.a;
  a.setZero(m + 1);
  a.head(m) = s.trace_row;

  BarrierEval& e = ws.e;
  BarrierEval& et = ws.et;
  // The deep point by Eigen's kernels (its rounding reaches the solvers' answers and the
  // golden headers), the feasibility tests by the unrolled ones.
  const bool deep = goal == Phase1Goal::DeepPoint;
  auto evaluate = [&](const VectorXd& yy, int order, BarrierEval& out) {
    return deep ? evaluate_barrier(blocks, yy, order, out, ws.barrier)
                : evaluate_barrier_unrolled(blocks, yy, order, out, ws.barrier);
  };
  VectorXd& d = ws.d;
  VectorXd& trial = ws.trial;
  // DeepPoint: the first strictly feasible point met (eigenvalue-checked). Near ᾱ the feasible
  // set is so thin that centering deeper breaks down numerically (singular Newton system, step
  // limit); a point already proven strictly feasible is then still a valid start.
  VectorXd fallback;
  auto use_fallback = [&] {
    if (goal != Phase1Goal::DeepPoint || fallback.size() == 0) return false;
    const std::vector<double> mins = block_min_eigenvalues(s, fallback.head(m));
    result.feasible = true;
    result.conclusive = true;
    result.P_scaled = to_matrix(s, fallback.head(m));
    result.max_eig = -*std::min_element(mins.begin() + 1, mins.end());
    result.message = "phase 1 found a strictly feasible P (near the boundary: " + result.message + ")";
    return true;
  };
  auto note_feasible = [&](const VectorXd& yy) {
    if (goal != Phase1Goal::DeepPoint || fallback.size() != 0 || !(yy(m) < 0.0)) return;
    const std::vector<double> mins = block_min_eigenvalues(s, yy.head(m));
    if (*std::min_element(mins.begin(), mins.end()) > 0.0) fallback = yy;
  };
  auto finish_feasible = [&](const VectorXd& yy) {
    const VectorXd xx = yy.head(m);
    const std::vector<double> mins = block_min_eigenvalues(s, xx);
    if (*std::min_element(mins.begin(), mins.end()) <= 0.0) return false;  // eigen check disagrees
    result.feasible = true;
    result.P_scaled = to_matrix(s, xx);
    result.max_eig = -*std::min_element(mins.begin() + 1, mins.end());
    result.message = "phase 1 found a strictly feasible P";
    return true;
  };

  while (result.iterations < kNewtonMaxSteps) {
    // Centering for the current t: equality-constrained damped Newton on t·s + φ(x, s).
    while (result.iterations < kNewtonMaxSteps) {
      if (!evaluate(y, 2, e)) {
        result.conclusive = false;
        result.message = "phase 1 left the barrier's domain";
        use_fallback();
        return result;
      }
      e.value += t * y(m);
      e.gradient(m) += t;
      if (!(deep ? newton_direction(e.hessian, e.gradient, a, d)
                 : newton_direction_unrolled(e.hessian, e.gradient, a, ws, d))) {
        result.conclusive = false;
        result.message = "phase 1 Newton system is singular";
        use_fallback();
        return result;
      }
      const double decrement2 = -e.gradient.dot(d);
      if (decrement2 / 2.0 <= kCenteringTol) break;
      double step = 1.0;
      bool accepted = false;
      for (int b = 0; b < kMaxBacktracks; ++b, step *= kBacktrack) {
        trial = y + step * d;
        if (evaluate(trial, 0, et) &&
            et.value + t * trial(m) <= e.value - kArmijo * step * decrement2) {
          y = trial;
          accepted = true;
          break;
        }
      }
      ++result.iterations;
      if (!accepted) break;  // no progress possible at this t: treat as centered
      note_feasible(y);
      if (goal == Phase1Goal::AnyPoint && y(m) < 0.0 && finish_feasible(y)) return result;
    }
    result.max_eig = y(m);
    result.P_scaled = to_matrix(s, y.head(m));
    const double gap = nu / t;
    if (goal == Phase1Goal::DeepPoint && y(m) < 0.0 && kGapSafety * gap <= kDeepGapRel * std::fabs(y(m)) &&
        finish_feasible(y))
      return result;
    if (y(m) - kGapSafety * gap > 0.0) {
      result.min_max_eig_lower = y(m) - kGapSafety * gap;
      result.message = "no P exists: phase 1 proves min_P max_v lambda_max(scaled LMI) > 0";
      return result;
    }
    if (gap < kPhase1GapTol * (1.0 + std::fabs(y(m)))) {
      result.message = "no strictly feasible P: phase 1 optimum is within " + format_number(kPhase1GapTol) +
                       " of 0 (boundary of the feasible set)";
      use_fallback();
      return result;
    }
    t *= kBarrierGrowth;
  }
  result.conclusive = false;
  result.message = "phase 1 reached its Newton step limit";
  use_fallback();
  return result;
}

}  // namespace

FeasibilityResult phase1(const ScaledLmi& s, Phase1Goal goal, const MatrixXd* warm_start) {
  Phase1Workspace ws;
  return phase1_impl(s, nullptr, goal, warm_start, ws);
}

FeasibilityResult phase1(const ScaledLmi& s, const AffineBlocks& blocks, Phase1Goal goal,
                         const MatrixXd* warm_start, Phase1Workspace& ws) {
  return phase1_impl(s, &blocks, goal, warm_start, ws);
}

namespace {

bool same_problem(const LmiProblem& a, const LmiProblem& b) {
  if (a.vertices.size() != b.vertices.size() || a.alpha_per_s != b.alpha_per_s ||
      a.time_scale_per_s != b.time_scale_per_s || a.state_scale.size() != b.state_scale.size() ||
      a.state_scale != b.state_scale)
    return false;
  for (size_t v = 0; v < a.vertices.size(); ++v)
    if (a.vertices[v].rows() != b.vertices[v].rows() || a.vertices[v].cols() != b.vertices[v].cols() ||
        a.vertices[v] != b.vertices[v])
      return false;
  return true;
}

// The phase-1 deep point of the last problem this thread started: Ipopt and the NLopt
// cross-check solve the same problem from the same start, which is computed once.
const FeasibilityResult& deep_start(const LmiProblem& problem, const ScaledLmi& s) {
  thread_local LmiProblem cached_problem;
  thread_local FeasibilityResult cached;
  thread_local bool valid = false;
  if (!valid || !same_problem(problem, cached_problem)) {
    valid = false;
    cached = phase1(s, Phase1Goal::DeepPoint);
    cached_problem = problem;
    valid = true;
  }
  return cached;
}

}  // namespace

CenterStart start_center_solve(const LmiProblem& problem, const std::string& solver_name) {
  CenterStart c;
  c.t0_ns = now_ns();
  c.sol.solver.name = solver_name;
  std::string reason;
  if (!problem_is_well_formed(problem, reason)) {
    c.sol.message = reason;
    c.sol.solver.status = "not run";
    c.done = true;
    return c;
  }
  c.s = make_scaled_lmi(problem);
  c.sol.normalization = normalization_text(c.s);
  const FeasibilityResult& start = deep_start(problem, c.s);
  c.sol.solver.phase1_iterations = start.iterations;
  if (!start.feasible) {
    c.sol.status = start.conclusive ? LmiStatus::Infeasible : LmiStatus::SolverFailure;
    c.sol.message = start.message;
    c.sol.solver.status = "not run (phase 1)";
    c.sol.solver.time_s = seconds_since(c.t0_ns);
    c.done = true;
    return c;
  }
  c.x0 = to_vector(c.s, start.P_scaled);
  if (c.s.m == 1) {
    // n = 1: trace P̃ = 1 fixes P̃ = 1, no degrees of freedom are left for a solver.
    c.sol.status = LmiStatus::Solved;
    c.sol.solver.status = "closed form (n = 1)";
    c.sol.message = "analytic center found";
    finish_solution(problem, c.s, c.x0, c.sol);
    c.sol.solver.time_s = seconds_since(c.t0_ns);
    c.done = true;
  }
  return c;
}

}  // namespace boostdesign::detail
