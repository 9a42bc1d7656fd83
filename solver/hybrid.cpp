// settle/solver: options, names, the side fixed point and the run summary.
#include "solver/hybrid.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace settle::solver {

namespace {
std::atomic<int> g_stop{0};
static_assert(std::atomic<int>::is_always_lock_free, "the stop flag is set from a signal handler");
std::atomic<WallClock> g_clock{nullptr};
}  // namespace

void set_wall_clock(WallClock clock) { g_clock.store(clock); }
double wall_clock_now() {
  if (const WallClock c = g_clock.load(std::memory_order_relaxed)) return c();
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void request_stop(int signal_number) { g_stop.store(signal_number == 0 ? -1 : signal_number); }
int stop_requested() { return g_stop.load(std::memory_order_relaxed); }
void clear_stop_request() { g_stop.store(0); }

const std::vector<MethodInfo>& methods() {
  static const std::vector<MethodInfo> list = {
      {Method::BDF, "bdf", "CVODES BDF, orders 1-5, Newton (solver.linear_solver: dense difference-quotient Jacobian or matrix-free GMRES)"},
      {Method::Adams, "adams", "CVODES Adams-Moulton, orders 1-12, fixed-point iteration"},
      {Method::BS23, "bs23", "ARKODE explicit Bogacki-Shampine 3(2)"},
      {Method::DP45, "dp45", "ARKODE explicit Dormand-Prince 5(4)"},
      {Method::Verner56, "verner56", "ARKODE explicit Verner 6(5)"},
      {Method::DIRK45, "dirk45", "ARKODE diagonally implicit ARK5(4)8L[2]SA, Newton (solver.linear_solver as for bdf)"},
  };
  return list;
}

const std::vector<LinearSolverInfo>& linear_solvers() {
  static const std::vector<LinearSolverInfo> list = {
      {LinearSolver::Auto, "auto", "dense up to 24 states, gmres above"},
      {LinearSolver::Dense, "dense", "difference-quotient Jacobian (n_x + 1 right-hand sides) and dense LU"},
      {LinearSolver::Gmres, "gmres", "matrix-free GMRES, no preconditioner (one right-hand side per Krylov iteration)"},
  };
  return list;
}

const char* to_string(LinearSolver s) {
  for (const auto& i : linear_solvers())
    if (i.solver == s) return i.name;
  return "?";
}

bool parse_linear_solver(const std::string& s, LinearSolver* out) {
  for (const auto& i : linear_solvers()) {
    if (s == i.name) { *out = i.solver; return true; }
  }
  return false;
}

bool uses_cvodes(Method m) { return m == Method::BDF || m == Method::Adams; }

const char* to_string(Method m) {
  for (const auto& i : methods())
    if (i.method == m) return i.name;
  return "?";
}

const char* to_string(Mode m) {
  switch (m) {
    case Mode::Continuous: return "continuous";
    case Mode::Sampled: return "sampled";
    case Mode::Euler: return "euler";
    case Mode::RK4: return "rk4";
  }
  return "?";
}

bool parse_method(const std::string& s, Method* m) {
  for (const auto& i : methods()) {
    if (s == i.name) { *m = i.method; return true; }
  }
  return false;
}

bool parse_mode(const std::string& s, Mode* m) {
  for (Mode c : {Mode::Continuous, Mode::Sampled, Mode::Euler, Mode::RK4}) {
    if (s == to_string(c)) { *m = c; return true; }
  }
  return false;
}

const char* to_string(Status s) {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::Terminated: return "terminated";
    case Status::SolverFailure: return "solver_failure";
    case Status::Zeno: return "zeno";
    case Status::EventLimit: return "event_limit";
    case Status::StepLimit: return "step_limit";
    case Status::WallLimit: return "wall_limit";
    case Status::Interrupted: return "interrupted";
    case Status::Diverged: return "diverged";
  }
  return "?";
}

bool Options::IsValid(std::string* error) const {
  auto fail = [&](const char* what) { if (error) *error = what; return false; };
  if (!(std::isfinite(t0) && std::isfinite(t_final))) return fail("t0 and t_final must be finite");
  if (!(t_final > t0)) return fail("t_final must be greater than t0");
  if (!(rtol > 0 && std::isfinite(rtol))) return fail("rtol must be a positive number");
  if (!(atol > 0 && std::isfinite(atol))) return fail("atol must be a positive number");
  if (!(output_dt >= 0 && std::isfinite(output_dt))) return fail("output_dt must be >= 0");
  if (!(step > 0 && std::isfinite(step))) return fail("step must be a positive number");
  if (!(max_step >= 0 && std::isfinite(max_step))) return fail("max_step must be >= 0");
  if (max_steps <= 0) return fail("max_steps must be positive");
  if (max_events <= 0) return fail("max_events must be positive");
  if (zeno_events < 2) return fail("zeno_events must be at least 2");
  if (!(zeno_window > 0)) return fail("zeno_window must be positive");
  if (!(max_wall_seconds >= 0)) return fail("max_wall_seconds must be >= 0");
  if (max_rhs_evals < 0) return fail("max_rhs_evals must be >= 0");
  if (!(sliding_stabilisation >= 0 && std::isfinite(sliding_stabilisation)))
    return fail("sliding_stabilisation must be >= 0");
  if (output_dt > 0 && (t_final - t0) / output_dt > 1e8)
    return fail("output_dt gives more than 1e8 output rows");
  if (mode != Mode::Continuous && (t_final - t0) / step > 1e9)
    return fail("step gives more than 1e9 samples or steps");
  return true;
}

void sides_from_state(HybridSystem& sys, double t, const double* x, std::vector<int>& sides,
                      std::vector<double>& g) {
  const auto& specs = sys.roots();
  const std::size_t nr = specs.size();
  sides.resize(nr, 0);
  g.resize(nr);
  if (nr == 0) return;
  // A root may depend on other sides (saturation on the Theta/Xi branches): iterate. The
  // dependency graph is acyclic in every system here, so nr + 1 passes always suffice.
  for (std::size_t pass = 0; pass <= nr + 1; ++pass) {
    sys.root_values(t, x, sides.data(), g.data());
    bool changed = false;
    for (std::size_t i = 0; i < nr; ++i) {
      if (specs[i].hold) {  // a mode the solver decides (free unless it holds)
        if (sides[i] == 0) { sides[i] = 1; changed = true; }
        continue;
      }
      if (specs[i].latched && sides[i] == specs[i].latch_side) continue;
      const int s = side_of(specs[i], g[i]);
      if (s != sides[i]) { sides[i] = s; changed = true; }
    }
    if (!changed) return;
  }
}

std::string Summary::BriefReport() const {
  std::ostringstream o;
  o << "status " << to_string(status) << " at t = " << t_end << " (" << to_string(options.mode)
    << ", " << to_string(options.method) << ", rtol " << options.rtol << ", atol "
    << options.atol << "): " << stats.steps << " steps, " << stats.rhs_evals << " rhs + "
    << stats.rhs_evals_jac << " jacobian rhs evaluations, " << stats.jac_evals
    << " jacobians, " << stats.newton_conv_fails << " newton failures, "
    << stats.err_test_fails << " error-test failures, " << events.size() << " events, "
    << stats.reinits << " restarts";
  if (!message.empty()) o << "; " << message;
  if (!trusted()) o << "; SUSPECT: " << suspicion_report();
  return o.str();
}

std::string Summary::suspicion_report() const {
  std::ostringstream o;
  for (std::size_t i = 0; i < suspicions.size(); ++i) {
    const auto& s = suspicions[i];
    o << (i ? "; " : "") << s.kind << " (" << s.count << "x, first at t = " << s.t_first << " s: " << s.detail << ")";
  }
  return o.str();
}

}  // namespace settle::solver
