// settle/solver: the hybrid integrator's public interface.
//
// The solver integrates a *hybrid system*: smooth vector fields glued along switching
// surfaces. A system declares a fixed list of root (witness) functions g_i(t, x). Each root
// has a *side* s_i in {-1, +1}, the sign of g_i on the side of the surface the trajectory is
// on. The sides are the system's discrete mode: the right-hand side reads its branches from
// the sides (mode-locked, SOLVER.md item 1), never from the sign of the state, so between
// events the vector field is smooth and CVODES' error control works as designed.
//
// When CVODES locates a root of g_i crossed in direction d, the solver sets s_i = d. A root
// whose side is already d is a re-detection of an event just handled (SOLVER.md item 3) and
// is ignored. After an event every other side is checked against the sign of its g at the
// new mode; a side that disagrees (a surface jumped over by a discontinuity of the vector
// field, e.g. tau_c jumping across a saturation edge when Xi switches branch) is switched too
// and recorded as a jump event.
//
// Sliding (SOLVER.md item 4). Where the fields on the two sides of a located surface both
// point into it, the trajectory stays on it (side 0). Its motion is Filippov's: the convex
// combination of the one-sided fields that keeps g on the surface. With several surfaces
// sliding at once the combination runs over the 2^k vertex modes (every sliding root at
// +1 or -1), with product weights w_v = prod_a (1 + v_a lambda_a) / 2, lambda in (-1, 1)^k
// solved so that every sliding g stays on its surface. Each vertex mode carries its own
// sides for every other root: a saturation edge whose tau_c differs between the two signs
// of a switch has one side per vertex, located per vertex. The system is therefore only ever
// evaluated at sides +-1: the sliding value never enters the model, and any piecewise
// function between the switch and the field (saturation, the Theta and Xi branches,
// friction) takes its own branch at each vertex. This is the limit of the sampled-data loop
// as h -> 0: the input chatters between the vertex values with the duty cycles w, so the
// state follows the mean field and a quadrature such as the ISV the mean of the squares
// (docs/sliding.md).
//
// The solver knows nothing about robots: it owns the sides, the event table and the
// statistics, and drives CVODES (continuous and sampled-data modes) or a fixed-step
// Euler/RK4 loop.
#pragma once

#include <exception>
#include <stdexcept>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace settle::solver {

// One declared root (witness) function.
struct RootSpec {
  std::string kind;        // e.g. "theta1", "xi", "sat_upper", "aso_ball", "coulomb"
  int component = -1;      // joint / vector component, -1 when not applicable
  std::string description; // one line, for reports
  // A latched root switches to `latch_side` once and for all: after that its side never
  // changes and it is no longer monitored (the ASO's frozen ball, MODEL.md §8).
  bool latched = false;
  int latch_side = -1;
  // A terminal root stops the run when it fires (e.g. a reaching band for Theorem 2).
  bool terminal = false;
  // A divergence criterion the scenario declares (|e1| above a bound): a terminal root whose
  // firing means the run has lost its reference. The run ends with Status::Diverged at the
  // located instant, a limit that depends on the inputs alone (unlike the wall clock). Its
  // description completes "diverged: ... at t = T" (e.g. "|e1| reached 2 rad").
  bool diverges = false;
  // Monitored between samples in sampled-data mode too: surfaces that do not depend on the
  // held control (Coulomb friction, a reference step, a level of e1). The controller's own
  // surfaces are evaluated at the samples instead.
  bool plant = false;
  // Pure restart roots (zero crossings of fractional-power arguments): the side is recorded
  // but no branch depends on it.
  bool restart_only = false;
  // The side when g is exactly 0: the closed branch of the law (Theta and Xi take their inner
  // branch for |x| <= eps, the ASO is frozen for ||zeta|| <= zeta0, MODEL.md §4, §6, §8).
  int tie_side = +1;
  // A switch (SOLVER.md item 4): the field jumps across g = 0 (a sign() law, Coulomb
  // friction), the system gives g's exact rate in root_rates(), and on its surface (|g| <=
  // atol) the side is taken from the flow, not from the round-off sign of g. Any located
  // root may slide when both one-sided fields point into its surface (see the header); a
  // switch is one that is expected to, and whose rate is exact rather than a difference
  // quotient.
  bool filippov = false;
  // A finite-time arrival (issue 12): g < 0 is a small band around an equilibrium that the
  // system reaches in finite time through non-Lipschitz powers (sig^p, p < 1), where an
  // integrator would crawl with ever smaller steps. The side is a mode the solver decides, not
  // the sign of g: +1 free; -1 held, in which the system evaluates those powers at their
  // value on the equilibrium. When the run enters the band (a located crossing, or a start
  // inside it) the solver asks the system to put the state on the equilibrium (arrive()),
  // and holds if the field there keeps the state inside the band to the end of the run (to
  // first order); it releases when g rises through 0. Continuous mode only.
  bool hold = false;
};

// The side of a root whose value is g.
inline int side_of(const RootSpec& r, double g) { return g > 0.0 ? 1 : (g < 0.0 ? -1 : r.tie_side); }

// The system the solver integrates. All pointers are arrays of the declared sizes.
class HybridSystem {
 public:
  virtual ~HybridSystem() = default;

  virtual std::size_t num_states() const = 0;
  virtual std::size_t num_quadratures() const = 0;
  virtual const std::vector<RootSpec>& roots() const = 0;

  virtual void initial_state(double t0, double* x) const = 0;
  // Human-readable name of state component i (for failure messages), e.g. "q[1]".
  virtual std::string state_label(std::size_t i) const { return "x[" + std::to_string(i) + "]"; }

  // Mode-locked vector field. Return 0 on success, > 0 for a recoverable failure (CVODES
  // retries with a smaller step), < 0 for an unrecoverable one.
  virtual int rhs(double t, const double* x, const int* sides, double* xdot) = 0;
  // Integrands of the quadrature components (IAE, ITAE, ISV, ...).
  virtual int quadrature_rhs(double t, const double* x, const int* sides, double* qdot) = 0;
  // Root function values for the given sides (a root may depend on other roots' sides).
  virtual void root_values(double t, const double* x, const int* sides, double* g) = 0;

  // --- sliding ---------------------------------------------------------------------
  // The rates g'_i along the field at (t, x, sides) (sides all +-1: one vertex mode). The
  // solver fills gdot with NaN before the call: write the exact rate of every root the system
  // can differentiate (at least every filippov root) and leave the others, for which the
  // solver takes a central difference of root_values() along the field. The default knows none.
  virtual void root_rates(double t, const double* x, const int* sides, double* gdot) {}

  // Finite-time arrival (RootSpec::hold): put x on the equilibrium of hold root `root` at t
  // (the arguments of its powers exactly 0). False when the system cannot.
  virtual bool arrive(int root, double t, double* x) { return false; }
  // How fast hold root `root`'s g grows at (t, x) along the field xdot (the solver's, a
  // sliding combination included) in the mode `sides`: the right derivative of g, which for
  // a norm of the group's arguments at 0 is the norm of their rates. NaN: the solver takes a
  // forward difference of root_values() along xdot instead.
  virtual double hold_rate(int root, double t, const double* x, const int* sides, const double* xdot) {
    return std::numeric_limits<double>::quiet_NaN();
  }

  // A discontinuity in time (a reference step at t_s) is a root t - t_s with a side like
  // any other: CVODES locates it exactly and the right-hand side stays left-continuous.

  // --- sampled-data support (SOLVER.md, "Sampled-data") ---------------------------------
  // A system that supports sampling computes its control at a sample instant from the
  // current state with branches taken from the state (sides passed in), holds it until the
  // next sample, and advances its controller states by one explicit step of length h in x.
  // While `held` is on, rhs() integrates the plant with the held input and zero controller
  // state derivatives, and quadrature_rhs() uses the held input.
  virtual bool supports_sampling() const { return false; }
  // At sample t_k: the control u_k from (x_k, z_k), held until t_{k+1}; the controller's
  // update z_{k+1} = z_k + h f(x_k, z_k) is kept pending, so that z stays z_k in between.
  virtual void sample(double t, double* x, const int* sides, double h) {}
  // Write the pending controller update into x (called at the next sample, and at the end).
  virtual void sample_commit(double* x) {}
  // In sample(), a plant root that slides (Coulomb friction sticking between samples) has
  // side 0: the measured quantity is on its surface (q' = 0), and a digital controller reads
  // sign(0) = 0 there.
  virtual void set_held(bool on) {}
};

// One recorded event.
struct Event {
  double t = 0.0;
  int root = -1;          // index into HybridSystem::roots()
  int direction = 0;      // +1: g rose through 0, -1: g fell through 0
  bool located = true;    // false: a jump (side disagreed after another event), or a
                          // fixed-step branch change (no location)
  int side = 0;           // the side after the event (0: the root now slides)
  int old_side = 0;       // the side before it (0: the root was sliding and left)
  int vertex = -1;        // while roots slide: the vertex mode whose side changed (a
                          // saturation edge of one sign of the switch); -1: every mode
  std::vector<double> x;  // state at the event
};

// The kind an event is reported under: its root's kind, with "_slide" when a root starts to
// slide and "_leave" when it leaves the surface.
inline std::string event_kind(const RootSpec& r, const Event& e) {
  return r.kind + (e.side == 0 ? "_slide" : (e.old_side == 0 ? "_leave" : ""));
}

// The continuous and sampled-data integrators. CVODES: BDF with Newton and a dense
// difference-quotient Jacobian, Adams with fixed-point iteration (linear multistep: they restart
// at order 1 after every event). ARKODE: one-step Runge-Kutta pairs, explicit of orders 3
// (Bogacki-Shampine), 5 (Dormand-Prince) and 6 (Verner), and a diagonally implicit one of
// order 5 (Kennedy-Carpenter ARK5(4)8L[2]SA) with Newton and a dense Jacobian. (ARKODE's
// Fehlberg 8(7) was tried and left out: its errors stall near 1e-6 whatever the tolerance,
// since events and outputs are interpolated by a Hermite polynomial of degree 5 at most.)
enum class Method { BDF, Adams, BS23, DP45, Verner56, DIRK45 };
struct MethodInfo {
  Method method;
  const char* name;         // the scenario's solver.method
  const char* description;  // one line, for docs and reports
};
// Every method, in one list (scenario choices, docs and parsing read it).
const std::vector<MethodInfo>& methods();
bool uses_cvodes(Method m);

enum class Mode { Continuous, Sampled, Euler, RK4 };

// How the implicit methods (bdf, dirk45) solve their Newton systems (issue 15, item 6; measured
// in bench/bench_main.cpp, BM_Run/LinearSolver, and docs/performance.md):
//   dense  the Jacobian by difference quotients, one right-hand side per state and one more,
//          then a dense LU: few Newton iterations, a cost that grows as n_x^2 to n_x^3;
//   gmres  matrix-free GMRES without a preconditioner: each Krylov iteration is one Jacobian-
//          vector product by a difference quotient (one right-hand side), and no matrix is
//          formed; cheaper when the state is large and the Newton matrix close to I;
//   auto   dense for up to kDenseUpToStates states, gmres above (the measured crossover).
enum class LinearSolver { Auto, Dense, Gmres };
struct LinearSolverInfo {
  LinearSolver solver;
  const char* name;         // the scenario's solver.linear_solver
  const char* description;  // one line, for docs and reports
};
const std::vector<LinearSolverInfo>& linear_solvers();
inline constexpr std::size_t kDenseUpToStates = 24;  // measured crossover: 20 to 32 states

const char* to_string(Method m);
const char* to_string(Mode m);
bool parse_method(const std::string& s, Method* m);
bool parse_mode(const std::string& s, Mode* m);
const char* to_string(LinearSolver s);
bool parse_linear_solver(const std::string& s, LinearSolver* out);

// Integration options (Ceres style: documented defaults, validated beside their definition).
struct Options {
  Mode mode = Mode::Continuous;
  Method method = Method::BDF;     // see Method
  // Sampled-data mode: the integrator of the plant between samples. The controller is held
  // there, so the field is smooth and a one-step method of higher order takes one step per
  // period (docs/performance.md); `method` is not used in that mode.
  Method hold_method = Method::DP45;
  LinearSolver linear_solver = LinearSolver::Auto;  // bdf and dirk45 only; see LinearSolver
  double t0 = 0.0;
  double t_final = 10.0;
  double rtol = 1e-8;              // CVODES relative tolerance (states and quadratures)
  double atol = 1e-10;             // CVODES absolute tolerance (states and quadratures)
  double output_dt = 1e-3;         // uniform output spacing (dense interpolation); <= 0: none
  double step = 1e-3;              // sample period (sampled) or fixed step (euler, rk4)
  double max_step = 0.0;           // CVODES maximum step; 0 = unlimited
  long max_steps = 50000000;       // total internal steps over the run (CVODES mxstep is
                                   // set to what remains of it before every call)
  long max_events = 200000;        // total located events over the run
  int zeno_events = 100;           // this many events ...
  double zeno_window = 1e-9;       // ... within this time span is a Zeno burst: stop
  long max_rhs_evals = 0;          // right-hand sides over the run (Jacobians' included); 0 = none
  // A safety net only: a run it stops is undecided (its numbers would depend on the machine's
  // speed), never a result. Deterministic limits are max_steps, max_rhs_evals and a declared
  // divergence root (RootSpec::diverges).
  double max_wall_seconds = 0.0;   // 0 = unlimited
  // Filippov sliding holds g' = -sliding_stabilisation * g instead of g' = 0, so that the
  // integration error cannot make a sliding root drift off its surface (Baumgarte; the exact
  // solution has g = 0, where the two agree) [1/s]; 0 = none.
  double sliding_stabilisation = 100.0;
  bool record_event_states = true; // keep the state vector in each Event

  bool IsValid(std::string* error) const;
  // The integrator a run of these options uses: hold_method in sampled-data mode, else method
  // (the fixed-step modes use none).
  Method integrator() const { return mode == Mode::Sampled ? hold_method : method; }
  // The linear solver a system of n_x states gets: linear_solver, with auto decided.
  LinearSolver linear_solver_for(std::size_t n_x) const {
    if (linear_solver != LinearSolver::Auto) return linear_solver;
    return n_x <= kDenseUpToStates ? LinearSolver::Dense : LinearSolver::Gmres;
  }
};

// An error that is not the model's: a SUNDIALS call that failed, or the observer's (the row
// sink: a full disk). The drivers' model-exception handlers let it pass, as it was thrown
// (`inner`, when set, is the observer's own exception).
class NotTheModel : public std::runtime_error {
 public:
  explicit NotTheModel(const std::string& what, std::exception_ptr inner = nullptr)
      : std::runtime_error(what), inner_(std::move(inner)) {}
  [[noreturn]] void rethrow() const {
    if (inner_) std::rethrow_exception(inner_);
    throw *this;
  }

 private:
  std::exception_ptr inner_;
};

// The values are stored in campaign files: new ones go at the end.
enum class Status { Ok, Terminated, SolverFailure, Zeno, EventLimit, StepLimit, WallLimit,
                    Interrupted, Diverged };
const char* to_string(Status s);
// A run whose end depends on the machine rather than on its inputs (the wall clock, a signal):
// whatever it measured up to its stop is no answer.
inline bool undecided(Status s) { return s == Status::WallLimit || s == Status::Interrupted; }

// The clock that wall-time limits read, in seconds from any fixed origin: the steady clock
// unless a test injects another (a slow clock makes a limit fire where the test wants,
// without timing anything). Set it before runs start; nullptr restores the steady clock.
using WallClock = double (*)();
void set_wall_clock(WallClock clock);
double wall_clock_now();

// Ask every running integration to stop at its next right-hand side or step (from a signal
// handler: only an atomic store). The run ends with Status::Interrupted, keeping what it had.
void request_stop(int signal_number);
// The signal number asked for, 0 when none.
int stop_requested();
void clear_stop_request();

struct Statistics {
  long steps = 0;
  long rhs_evals = 0;          // right-hand sides (integration)
  long rhs_evals_jac = 0;      // right-hand sides spent on difference-quotient Jacobians
  long jac_evals = 0;
  long lin_setups = 0;
  long newton_iters = 0;
  long newton_conv_fails = 0;
  long err_test_fails = 0;
  long root_evals = 0;
  long reinits = 0;
  long ignored_redetections = 0;
  long samples = 0;
  long sliding_entries = 0;    // roots that started to slide
  long sliding_solves = 0;     // sliding weight solves (each costs 2^k vertex evaluations)
  long side_cycles = 0;        // events where the sides found no fixed point (see settle_all)
  long arrivals = 0;           // finite-time arrivals held (RootSpec::hold)
  std::map<std::string, long> events_by_kind;
  double wall_seconds = 0.0;
};

// The mode at an output row: the sides, and while roots slide the vertex modes with their
// weights. A quantity of the run at the row (a torque, a flag) is the weighted mean of its
// values at the vertices; with nothing sliding there is one vertex, of weight 1.
struct ModeView {
  const int* sides = nullptr;         // every root's side; 0 for a sliding root
  int vertices = 1;
  const int* vertex_sides = nullptr;  // vertices x roots, row-major: all +-1
  const double* weights = nullptr;    // vertices, summing to 1
  std::size_t roots = 0;
  const int* vertex(int v) const { return vertex_sides + static_cast<std::size_t>(v) * roots; }
  double weight(int v) const { return weights ? weights[v] : 1.0; }
};

// Receives every output row. kind: 0 = uniform output time, 1 = event (left limit, old
// sides), 2 = event (right limit, new sides), 3 = start, 4 = end.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void on_row(double t, const double* x, const double* quad, const ModeView& mode,
                      int kind) = 0;
};

// Why a run's answer cannot be trusted although it reached t_final (SOLVER.md item 4, issue
// 12): each kind once, with how often and where it happened first.
struct Suspicion {
  std::string kind;    // "sliding_unsolved", "side_cycle", "unlocated_burst", "rate_by_difference", "sliding_limit"
  long count = 0;
  double t_first = 0.0;
  std::string detail;  // one line: what happened first, and what it means
};

struct Summary {
  Status status = Status::Ok;
  std::string message;          // why the run stopped when status != Ok
  double t_end = 0.0;
  std::vector<double> x_end;
  std::vector<double> quad_end;
  std::vector<int> sides_end;
  std::vector<Event> events;
  std::vector<Suspicion> suspicions;  // empty: nothing found that makes the answer suspect
  Statistics stats;
  Options options;

  bool ok() const { return status == Status::Ok || status == Status::Terminated; }
  bool trusted() const { return suspicions.empty(); }
  // One line naming every suspicion ("" when trusted).
  std::string suspicion_report() const;
  std::string BriefReport() const;
};

// Integrate sys over [opts.t0, opts.t_final] in opts.mode. Never throws for numerical
// failure: the Summary says what happened and where.
Summary integrate(HybridSystem& sys, const Options& opts, Observer* observer = nullptr);

// The sides implied by the state: iterate s_i = sign(g_i(x; s)) to a fixed point (a root may
// depend on other sides), respecting latched roots. `sides` holds the current sides on entry
// (used for latches and as the starting point).
void sides_from_state(HybridSystem& sys, double t, const double* x, std::vector<int>& sides,
                      std::vector<double>& g_work);

}  // namespace settle::solver
