// settle/solver internal: what the CVODES driver and the fixed-step loop share: the current
// state, the modes (sides, and the vertex modes of a sliding set), event bookkeeping
// (re-detection, jumps, Zeno guard), the sliding field and output rows.
#pragma once

#include <exception>
#include <stdexcept>

#include <deque>
#include <vector>

#include "solver/hybrid.hpp"
#include "solver/sliding.hpp"

namespace settle::solver {

class Recorder {
 public:
  Recorder(HybridSystem& sys, const Options& opts, Observer* obs);

  std::vector<double> x, q;  // current state and quadratures
  std::vector<int> sides;    // every root's side (0: sliding); for a root whose side differs
                             // between the vertex modes, vertex 0's
  bool held = false;         // sampled-data mode: controller surfaces are not monitored
  Summary summary;

  // Initialise state, quadratures and sides at t0.
  void start(double t0);

  // --- what the integrator evaluates -----------------------------------------------------
  // The field and the quadrature integrands in the current mode: the system's own while
  // nothing slides, else the Filippov combination of the vertex modes. 0 on success, 1 when
  // the sliding weights cannot be solved at (t, xs) (the caller retries a smaller step),
  // the system's code otherwise.
  int rhs(double t, const double* xs, double* xdot);
  int quadrature(double t, const double* xs, double* qdot);
  // CVODES' root functions: every root at every vertex mode (latched roots, held controller
  // roots and the sliding roots themselves masked by constants), then 1 - |lambda_a| per
  // sliding root (it leaves where its weight reaches 0 or 1).
  std::size_t num_cv_roots() const { return static_cast<std::size_t>(nv_) * nr_ + set_.size(); }
  void cv_roots(double t, const double* xs, double* g);
  bool any_sliding() const { return !set_.empty(); }

  // Apply the roots CVODES reported (found[i] != 0 for the cv_roots() that crossed, in the
  // direction of its sign); record events, switch sides, reconcile the other sides and the
  // sliding set, check the Zeno guard and terminal roots. Returns true when any side changed.
  bool handle_roots(double t, const int* found);
  // Sampled-data: the controller's sides from the state, then the system's sample().
  void do_sample(double t, double h);
  // Fixed-step modes: re-derive the sides from the state after a step and count changes
  // as unlocated events.
  void update_sides_fixed_step(double t);

  double next_output_time() const;
  void emit_output(double t);  // a uniform output row at t (advances the output clock)
  void emit(double t, int kind);
  void finish(double t, bool row = true);  // row: emit the end row (not after the model threw)

 private:
  // --- modes -------------------------------------------------------------------------------
  int* vs(int v) { return vs_.data() + static_cast<std::size_t>(v) * nr_; }
  const int* vs(int v) const { return vs_.data() + static_cast<std::size_t>(v) * nr_; }
  bool in_set(std::size_t j) const;
  bool masked(std::size_t j, const int* s) const;  // a latched root done, or a held controller root
  bool can_slide(std::size_t j) const;             // may this root become a sliding surface here?
  void sync_sides();                                // sides from the vertex modes
  // The weights of the vertex modes at (t, x): the solved ones, or their plain mean where
  // they cannot be solved (one weight of 1 when nothing slides).
  std::vector<double> mode_weights(double t);
  // An observer's view of modes `modes` (one vertex per weight) with sides `s`.
  ModeView view(const std::vector<int>& s, const std::vector<int>& modes, const std::vector<double>& w) const;
  // Record a change of root j's side (in every vertex, or in one) as an event.
  void record(double t, std::size_t j, int old_side, int new_side, bool located, int direction, int vertex);
  // Root j to side s in every vertex mode (not a sliding root). False if it already was.
  bool switch_all(double t, std::size_t j, int s, bool located, int direction);
  void record_unlocated(double t);

  // --- the sliding field -------------------------------------------------------------------
  // Vertex fields, rates and weights of the current set at (t, xs), cached; false when the
  // weights cannot be solved there.
  bool prepare(double t, const double* xs);
  // The rates of roots `set` under each vertex mode of `modes` (nv x nr sides) at (t, xs);
  // rates (nv x k) and, when fields != nullptr, the vertex fields (nv x nx). Exact where the
  // system gives them, a central difference along the vertex field otherwise (and then
  // *inexact = true).
  void vertex_rates(double t, const double* xs, const std::vector<int>& set, const std::vector<int>& modes,
                    int nv, std::vector<double>& rates, std::vector<double>* fields, bool* inexact);
  double difference_rate(double t, const double* xs, const int* s, std::size_t j, const double* f);
  // Solve the weights of `set` under `modes` at the current state (rates into rv_).
  SlideResult solve_at(double t, const std::vector<int>& set, const std::vector<int>& modes, bool* inexact);
  // The weights of `set` from the rates in rv_, with the stabilisation target from the root
  // values at (t, xs) in last_mode.
  SlideResult solve_rates(double t, const double* xs, const std::vector<int>& set, const int* last_mode);
  // The sum of sliding root a's rates in rv_ (k roots) over the vertices where it is at `side`,
  // and whether the fields on both of its sides point into its surface.
  double side_rate_sum(int a, int k, int side) const;
  bool points_in(int a, int k) const;
  // A weight solve that failed for numerical reasons, not because no sliding exists.
  static bool failed_numerically(SlideSolve s) { return s == SlideSolve::NoConvergence || s == SlideSolve::NonFinite; }
  // Settle the sides of every non-sliding root of one vertex mode from its root values (a
  // surface jumped over); fills changed with the roots that moved. keep_on_zero: a root at
  // exactly 0 keeps its side; skip_plant: the plant's roots are CVODES' (sampled-data).
  // False when the sides found no fixed point (they decide one another in a cycle).
  bool settle_mode(double t, int* s, const std::vector<int>& set, bool keep_on_zero, bool skip_plant,
                   std::vector<char>* changed);
  // Try to add the roots `add` to the sliding set at the current state: slide when the
  // fields on both sides point into every surface of the enlarged set (the weights solve
  // strictly inside). Commits and returns true when they do.
  // dirs (per root, optional): the crossing directions the slide events record;
  // flag_failure: a numerical failure of the weights is a suspicion (not for the joint try
  // of several crossings at once, which is followed by one-by-one tries).
  bool try_slide(double t, const std::vector<int>& add, const std::vector<int>* dirs = nullptr, bool flag_failure = true);
  // Whether, with the current set at its weights, the field on root j's + side moves g_j up
  // (consistent[0]) and on its - side down (consistent[1]).
  void side_consistency(double t, std::size_t j, bool consistent[2]);
  // Remove sliding root a (index into set_) to side `to`: the vertex modes of that face stay.
  void leave(double t, std::size_t a, int to, bool located);
  // Every sliding root that no longer slides leaves.
  void reconcile_sliding(double t);
  // Filippov roots on their surface (|g| <= atol) but not sliding: the side from the flow.
  bool settle_by_flow(double t);
  // settle(), reconcile_sliding() and settle_by_flow() to a fixed point.
  void settle_all(double t);
  void settle(double t, bool keep_on_zero, bool skip_plant);
  void zeno_check(double t);
  // A terminal root has fired at t: the run ends, Diverged for a divergence criterion
  // (RootSpec::diverges), Terminated otherwise, named by the latest terminal event.
  void stop_at_terminal(double t);
  void suspect(const char* kind, double t, const std::string& detail);
  // Finite-time arrival (RootSpec::hold): put the state on the equilibrium, hold, settle;
  // kept only if the held field keeps the state in the band to t_final, else undone.
  bool try_hold(double t, std::size_t j);
  struct Snapshot {
    std::vector<double> x;
    std::vector<int> sides, set;
    int nv;
    std::vector<int> vs;
    std::size_t events;
    Statistics stats;
    std::vector<Suspicion> suspicions;
    bool inexact;
  };
  Snapshot snapshot() const;
  void restore(const Snapshot& s);

  HybridSystem& sys_;
  const Options& opts_;
  Observer* obs_;
  std::size_t nr_ = 0, nx_ = 0;
  std::vector<double> g_;
  std::deque<double> recent_, recent_unlocated_;
  long k_out_ = 1;
  double t0_ = 0.0;
  std::vector<char> skip_;  // roots settle() leaves alone at this instant (a sliding root just left)

  std::vector<int> set_;    // the sliding roots (bit a of a vertex index is set_[a]'s side)
  int nv_ = 1;              // 2^|set_|
  std::vector<int> vs_;     // nv_ x nr_: the vertex modes; vs(0) == sides when nothing slides
  bool set_inexact_ = false;  // a root of the set has no exact rate
  bool coupled_flagged_ = false;
  void coupled_check(double t);
  // The cached solve of the set at (sol_t_, sol_x_).
  bool sol_valid_ = false, sol_ok_ = false;
  double sol_t_ = 0.0;
  std::vector<double> sol_x_;
  SlideResult sol_;
  std::vector<double> fv_, rv_, qv_, gtmp_, rtmp_, xt_;
};

Summary integrate_fixed_step(HybridSystem& sys, const Options& opts, Observer* obs);

// The one line that says what a model callback threw at t: call it in a catch block. An
// exception never crosses the integrator's C frames, nor leaves the solver: it ends the run as
// a solver failure with this message.
std::string model_exception_message(double t);
// The runs' limits, in one wording for every driver: the right-hand-side budget reached at t
// (status StepLimit), the wall clock's safety net at t (WallLimit, undecided), and a divergence
// root r that fired at t (Diverged; `at_start` when the run started beyond it).
std::string rhs_budget_message(const Options& o, double t);
std::string wall_limit_message(const Options& o, double t);
std::string diverged_message(const RootSpec& r, double t, bool at_start);
// In the catch-all of a driver's loop: the model threw at t, so the run ends as a solver
// failure, whose message is `known` (a callback's own record of it) or model_exception_message.
void fail_with_model_exception(Recorder& rec, double t, const std::string& known = {});
// rec.finish(t), with the model's exceptions as model_exception_message says (a run that
// already stopped keeps its status); errors that are not the model's pass. After the model
// threw (`model_threw`) no end row is emitted: it would evaluate the model where it failed
// (and, at a first sample that never completed, read a held input that does not exist).
void finish_guarded(Recorder& rec, double t, bool model_threw);

}  // namespace settle::solver
