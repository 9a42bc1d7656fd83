// settle/solver internal: what the CVODES driver and the fixed-step loop share: the current
// state, the sides (modes), event bookkeeping (re-detection, jumps, Zeno guard), output rows.
#pragma once

#include <deque>
#include <vector>

#include "solver/hybrid.hpp"

namespace settle::solver {

class Recorder {
 public:
  Recorder(HybridSystem& sys, const Options& opts, Observer* obs);

  std::vector<double> x, q;  // current state and quadratures
  std::vector<int> sides;    // current modes
  bool held = false;         // sampled-data mode: controller surfaces are not monitored
  Summary summary;

  // Initialise state, quadratures and sides at t0.
  void start(double t0);
  // Sides of roots exactly zero at t0, from the direction of the flow.
  void resolve_zero_sides(double t0);
  // Root values as CVODES must see them: latched (done) roots and, in held mode, controller
  // roots are masked by a constant so they never fire.
  void masked_roots(double t, const double* xs, double* g);
  // Apply the roots CVODES reported (directions in found[i]); record events, switch sides,
  // reconcile the other sides, check the Zeno guard and terminal roots. Returns true when any
  // side changed (the integrator must restart).
  bool handle_roots(double t, const int* found);
  // Sampled-data: sides from the state, then the system's sample().
  void do_sample(double t, double h);
  // Fixed-step modes: re-derive the sides from the state after a step and count changes
  // as unlocated events.
  void update_sides_fixed_step(double t);

  // Filippov sliding (SOLVER.md item 4). While some root slides, set the system's
  // equivalent values for (t, xs) before any evaluation there; false when they cannot be
  // solved (the surface lost its transversality: the caller fails the evaluation).
  bool any_sliding() const { return !sliding_.empty(); }
  bool prepare(double t, const double* xs);

  double next_output_time() const;
  void emit_output(double t);  // a uniform output row at t (advances the output clock)
  void emit(double t, int kind);
  void finish(double t);

 private:
  // Switch side i to s as an event at t; records it. Returns false if the side already is s.
  bool switch_side(double t, std::size_t i, int s, bool located, int direction);
  // Switch every side that disagrees with the sign of its root value (with keep_on_zero not
  // those exactly on their surface; with skip_plant not the plant's), recording each switch
  // as an unlocated event.
  void settle(double t, bool keep_on_zero, bool skip_plant);
  void zeno_check(double t);
  // Solve lambda for the roots in `set` at (t, xs) into lam_ (B holds dg'/dlambda); false
  // when singular.
  // On failure the system's values are restored to the last solved ones (lam_good_).
  bool solve_lambda(double t, const double* xs, const std::vector<int>& set);
  bool solve_lambda_raw(double t, const double* xs, const std::vector<int>& set);
  // Filippov roots at a located crossing (or exactly zero at the start): slide if the field
  // on both sides points into the surfaces, jointly with the roots already sliding.
  bool try_slide(double t, const std::vector<int>& add);
  // After sides changed: every sliding root that no longer slides leaves.
  void reconcile_sliding(double t);
  // Filippov roots on their surface (|g| <= atol) but not sliding: the side from the flow.
  bool settle_filippov_by_flow(double t);
  // settle(), reconcile_sliding() and settle_filippov_by_flow() to a fixed point.
  void settle_all(double t);
  // Whether the field moves g_i into the + side (consistent[0]) and the - side (consistent[1]).
  void side_consistency(double t, std::size_t i, bool consistent[2]);
  // The side the field takes a root to when it stops sliding without a usable value.
  int leaving_side(double t, std::size_t i);
  void rebuild_sliding();

  HybridSystem& sys_;
  const Options& opts_;
  Observer* obs_;
  std::vector<double> g_;
  std::deque<double> recent_;
  long k_out_ = 1;
  std::vector<int> sliding_;           // indices of the sliding roots
  std::vector<double> lam_, lam_good_, B_, r0_, rj_;
  std::vector<int> trial_sides_;
  std::vector<char> skip_;             // roots settle() leaves alone (a sliding root just left)
  bool lam_valid_ = false;             // lam_ solved at (lam_t_, lam_x_) for sliding_
  double lam_t_ = 0.0;
  std::vector<double> lam_x_;
  double t0_ = 0.0;
};

Summary integrate_cvodes(HybridSystem& sys, const Options& opts, Observer* obs);
Summary integrate_fixed_step(HybridSystem& sys, const Options& opts, Observer* obs);

}  // namespace settle::solver
