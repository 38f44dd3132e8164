// Analytic center of the scaled LMI with Ipopt (DESIGN.md §3): a TNLP in the n(n+1)/2
// entries of P̃ with the linear constraint trace P̃ = 1, the log-barrier objective, and its
// exact gradient and Hessian. Outside the barrier's domain eval_f returns false, which makes
// Ipopt cut its step back.
#include <mutex>

#include "IpIpoptApplication.hpp"
#include "IpSolveStatistics.hpp"
#include "IpTNLP.hpp"
#include "lmi.hpp"
#include "lmi_barrier.hpp"
#include "solver_module.hpp"

namespace boostdesign {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt settings (per-unit problem, values O(1)).
constexpr double kIpoptTol = 1e-11;           // overall optimality error
constexpr double kIpoptAcceptableTol = 1e-8;  // accepted if Ipopt stalls below this
constexpr int kIpoptMaxIter = 200;
constexpr int kMumpsMemPercent = 10;

// Ipopt 3.11 calls MUMPS (sequential build, global MPI stub state), which is not reentrant:
// concurrent Ipopt runs (set-up, solve and tear-down) are serialised by this mutex.
// Nothing else in the module shares state.
std::mutex& mumps_mutex() {
  static std::mutex m;
  return m;
}

const char* return_status_text(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "unknown";
}

class AnalyticCenterTnlp : public Ipopt::TNLP {
 public:
  // A new problem of the same size (the structure Ipopt may reuse is n, m and the sparsity).
  void reset(const detail::ScaledLmi& s, const VectorXd& start) {
    scaled_ = s;
    blocks_ = detail::center_blocks(s);
    start_ = start;
    solution_ = start;
    cached_order_ = -1;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = scaled_.m;
    m = 1;
    nnz_jac_g = scaled_.n;  // d trace / dx: one per diagonal entry
    nnz_h_lag = scaled_.m * (scaled_.m + 1) / 2;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (Index k = 0; k < n; ++k) {
      x_l[k] = -kNoBound;
      x_u[k] = kNoBound;
    }
    g_l[0] = 1.0;  // trace P̃ = 1
    g_u[0] = 1.0;
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number*, Number*, Index,
                          bool init_lambda, Number*) override {
    if (!init_x || init_z || init_lambda) return false;
    for (Index k = 0; k < n; ++k) x[k] = start_(k);
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj_value) override {
    if (!update(n, x, 0)) return false;
    obj_value = eval_.value;
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad_f) override {
    if (!update(n, x, 1)) return false;
    for (Index k = 0; k < n; ++k) grad_f[k] = eval_.gradient(k);
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index, Number* g) override {
    g[0] = 0.0;
    for (Index k = 0; k < n; ++k) g[0] += scaled_.trace_row(k) * x[k];
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    for (int i = 0; i < scaled_.n; ++i) {
      if (values == nullptr) {
        iRow[i] = 0;
        jCol[i] = detail::entry_index(i, i);
      } else {
        values[i] = 1.0;
      }
    }
    return true;
  }

  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    // The constraint is linear: the Lagrangian's Hessian is obj_factor · ∇²φ (lower triangle).
    Index idx = 0;
    if (values == nullptr) {
      for (Index k = 0; k < n; ++k)
        for (Index l = 0; l <= k; ++l, ++idx) {
          iRow[idx] = k;
          jCol[idx] = l;
        }
      return true;
    }
    if (!update(n, x, 2)) return false;
    for (Index k = 0; k < n; ++k)
      for (Index l = 0; l <= k; ++l, ++idx) values[idx] = obj_factor * eval_.hessian(k, l);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*,
                         Index, const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    solution_ = Eigen::Map<const VectorXd>(x, n);
  }

  const VectorXd& solution() const { return solution_; }

 private:
  static constexpr double kNoBound = 1e20;  // beyond nlp_{lower,upper}_bound_inf = ±1e19

  // Evaluates the barrier at x up to the given derivative order, reusing the last result
  // when x is unchanged.
  bool update(Index n, const Number* x, int order) {
    const Eigen::Map<const VectorXd> xv(x, n);
    if (cached_order_ < order || cached_x_.size() != n || cached_x_ != xv) {
      detail::evaluate_barrier(blocks_, xv, order, eval_, ws_);
      cached_x_ = xv;
      cached_order_ = order;
    }
    return eval_.in_domain;
  }

  detail::ScaledLmi scaled_;
  detail::AffineBlocks blocks_;
  VectorXd start_;
  VectorXd solution_;
  detail::BarrierEval eval_;
  detail::BarrierWorkspace ws_;
  VectorXd cached_x_;
  int cached_order_ = -1;
};

// One Ipopt application and TNLP per thread, reused across solves of the same size with
// ReOptimizeTNLP (which requires the same TNLP object): registering Ipopt's options and
// setting up MUMPS would otherwise cost more than the solve. Per-thread, so no state is
// shared between threads; its tear-down calls MUMPS, hence the lock.
struct IpoptRunner {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<AnalyticCenterTnlp> tnlp;
  int size = -1;         // n of the problem the TNLP was first optimised with
  bool optimized = false;

  IpoptRunner() = default;
  IpoptRunner(const IpoptRunner&) = delete;
  IpoptRunner& operator=(const IpoptRunner&) = delete;
  ~IpoptRunner() {
    std::lock_guard<std::mutex> lock(mumps_mutex());
    tnlp = nullptr;
    app = nullptr;
  }

  // Creates the application on first use (caller holds the lock).
  Ipopt::ApplicationReturnStatus ensure_application() {
    if (Ipopt::IsValid(app)) return Ipopt::Solve_Succeeded;
    // No console journal at all: the library never prints (options below silence the rest).
    app = new Ipopt::IpoptApplication(false);
    Ipopt::SmartPtr<Ipopt::OptionsList> opt = app->Options();
    opt->SetIntegerValue("print_level", 0);
    opt->SetStringValue("sb", "yes");
    opt->SetNumericValue("tol", kIpoptTol);
    opt->SetNumericValue("acceptable_tol", kIpoptAcceptableTol);
    opt->SetIntegerValue("max_iter", kIpoptMaxIter);
    opt->SetStringValue("hessian_approximation", "exact");
    opt->SetStringValue("jac_c_constant", "yes");
    opt->SetStringValue("nlp_scaling_method", "none");
    opt->SetStringValue("linear_solver", "mumps");
    // The KKT matrix is (m+1)×(m+1) (4×4 for n = 2): MUMPS's default 1000 % extra workspace
    // makes every factorization allocate and release far more memory than it uses. Ipopt
    // enlarges it by itself if MUMPS ever reports too little.
    opt->SetIntegerValue("mumps_mem_percent", kMumpsMemPercent);
    // A direct solve of that tiny system needs no routine iterative refinement (Ipopt still
    // refines when the residual test asks for it): each MUMPS call has a fixed overhead.
    opt->SetIntegerValue("min_refinement_steps", 0);
    // "" skips any ipopt.opt in the working directory: results never depend on it.
    const Ipopt::ApplicationReturnStatus rs = app->Initialize("");
    if (rs != Ipopt::Solve_Succeeded) app = nullptr;
    return rs;
  }

  Ipopt::ApplicationReturnStatus solve(const detail::ScaledLmi& s, const VectorXd& x0, VectorXd& x,
                                       int& iterations) {
    std::lock_guard<std::mutex> lock(mumps_mutex());
    Ipopt::ApplicationReturnStatus rs = ensure_application();
    if (rs != Ipopt::Solve_Succeeded) return rs;
    const bool reuse = optimized && size == s.n;
    if (!reuse) {
      tnlp = new AnalyticCenterTnlp();
      size = s.n;
      optimized = false;
    }
    tnlp->reset(s, x0);
    const Ipopt::SmartPtr<Ipopt::TNLP> base(GetRawPtr(tnlp));
    optimized = false;
    try {
      rs = reuse ? app->ReOptimizeTNLP(base) : app->OptimizeTNLP(base);
    } catch (...) {
      // Start from scratch next time: the application may be in any state.
      tnlp = nullptr;
      app = nullptr;
      return Ipopt::NonIpopt_Exception_Thrown;
    }
    optimized = true;
    iterations = Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
    x = tnlp->solution();
    return rs;
  }
};

}  // namespace

LmiSolution solvers::analytic_center_ipopt(const LmiProblem& problem) {
  const detail::CenterStart start = detail::start_center_solve(problem, "ipopt");
  if (start.done) return start.sol;
  LmiSolution sol = start.sol;
  const detail::ScaledLmi& s = start.s;
  const VectorXd& x0 = start.x0;
  const long long t0 = start.t0_ns;

  Ipopt::ApplicationReturnStatus rs = Ipopt::Internal_Error;
  int iterations = 0;
  VectorXd x = x0;
  try {
    thread_local IpoptRunner runner;
    rs = runner.solve(s, x0, x, iterations);
  } catch (...) {
    rs = Ipopt::NonIpopt_Exception_Thrown;
  }
  sol.solver.status = return_status_text(rs);
  sol.solver.iterations = iterations;
  // Ipopt's tolerance is absolute; near ᾱ the barrier's gradient is large and Ipopt may stop
  // with "search direction too small" at the center to machine precision. The acceptance
  // test is therefore the affine-invariant Newton decrement of the barrier at its answer.
  const bool stopped_cleanly = rs == Ipopt::Solve_Succeeded || rs == Ipopt::Solved_To_Acceptable_Level ||
                               rs == Ipopt::Search_Direction_Becomes_Too_Small;
  const bool converged =
      stopped_cleanly && detail::centering_decrement2(s, x) <= detail::kCenteredDecrement2;
  sol.status = converged ? LmiStatus::Solved : LmiStatus::SolverFailure;
  sol.message = converged ? "analytic center found" : std::string("Ipopt stopped: ") + sol.solver.status;
  detail::finish_solution(problem, s, converged ? x : x0, sol);
  sol.solver.time_s = detail::seconds_since(t0);
  return sol;
}

}  // namespace boostdesign
