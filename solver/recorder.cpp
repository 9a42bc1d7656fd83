// settle/solver: event bookkeeping shared by every integration mode.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/internal.hpp"

namespace settle::solver {

Recorder::Recorder(HybridSystem& sys, const Options& opts, Observer* obs)
    : sys_(sys), opts_(opts), obs_(obs) {}

void Recorder::start(double t0) {
  t0_ = t0;
  k_out_ = 1;
  x.assign(sys_.num_states(), 0.0);
  q.assign(sys_.num_quadratures(), 0.0);
  sys_.initial_state(t0, x.data());
  sides.assign(sys_.roots().size(), 0);
  sliding_.clear();
  skip_.assign(sys_.roots().size(), 0);
  lam_.assign(sys_.roots().size(), 0.0);
  lam_good_.assign(sys_.roots().size(), 0.0);
  lam_valid_ = false;
  sides_from_state(sys_, t0, x.data(), sides, g_);
  summary = Summary{};
  summary.options = opts_;
  resolve_zero_sides(t0);
  settle_all(t0);
}

void Recorder::resolve_zero_sides(double t0) {
  // A root exactly on its surface at the start (q' = 0 at rest with Coulomb friction) has no
  // side yet: take the side the flow goes to, by a short trial step with each candidate.
  const auto& specs = sys_.roots();
  sys_.root_values(t0, x.data(), sides.data(), g_.data());
  std::vector<double> f(x.size()), xt(x.size()), gt(specs.size());
  const double dt = 1e-8 * std::max(1.0, std::abs(t0));
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (g_[i] != 0.0 || (specs[i].latched && sides[i] == specs[i].latch_side)) continue;
    if (specs[i].filippov && try_slide(t0, {static_cast<int>(i)})) {  // starts on the surface, held there
      switch_side(t0, i, 0, true, 0);
      rebuild_sliding();
      ++summary.stats.sliding_entries;
      continue;
    }
    for (int cand : {+1, -1}) {
      std::vector<int> trial = sides;
      trial[i] = cand;
      if (sys_.rhs(t0, x.data(), trial.data(), f.data()) != 0) continue;
      for (std::size_t k = 0; k < x.size(); ++k) xt[k] = x[k] + dt * f[k];
      sys_.root_values(t0 + dt, xt.data(), trial.data(), gt.data());
      if ((gt[i] > 0.0 ? 1 : -1) == cand && gt[i] != 0.0) { sides[i] = cand; break; }
    }
    // Neither side is consistent: the flow holds the surface (sticking) or does not leave
    // it (a frozen ball): the tie side stays.
  }
}

void Recorder::rebuild_sliding() {
  sliding_.clear();
  const auto& specs = sys_.roots();
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (specs[i].filippov && sides[i] == 0) sliding_.push_back(static_cast<int>(i));
  lam_valid_ = false;
}

bool Recorder::solve_lambda(double t, const double* xs, const std::vector<int>& set) {
  const bool ok = solve_lambda_raw(t, xs, set);
  // On failure the system keeps the last solved values, never a probe's.
  if (ok) lam_good_ = lam_;
  else sys_.set_sliding_values(lam_good_);
  return ok;
}

bool Recorder::solve_lambda_raw(double t, const double* xs, const std::vector<int>& set) {
  const std::size_t nr = sys_.roots().size(), k = set.size();
  if (lam_good_.size() != nr) lam_good_.assign(nr, 0.0);
  trial_sides_ = sides;
  for (int i : set) trial_sides_[static_cast<std::size_t>(i)] = 0;
  lam_.assign(nr, 0.0);
  r0_.assign(nr, 0.0);
  rj_.assign(nr, 0.0);
  B_.assign(k * k, 0.0);
  ++summary.stats.sliding_solves;
  // g' is affine in lambda: g'(lambda) = r0 + B lambda, B's column j = g'(e_j) - g'(0).
  sys_.set_sliding_values(lam_);
  sys_.root_rates(t, xs, trial_sides_.data(), r0_.data());
  for (std::size_t j = 0; j < k; ++j) {
    lam_[static_cast<std::size_t>(set[j])] = 1.0;
    sys_.set_sliding_values(lam_);
    sys_.root_rates(t, xs, trial_sides_.data(), rj_.data());
    lam_[static_cast<std::size_t>(set[j])] = 0.0;
    for (std::size_t a = 0; a < k; ++a) {
      const auto ia = static_cast<std::size_t>(set[a]);
      B_[a * k + j] = rj_[ia] - r0_[ia];
    }
  }
  // B lambda = -r0 by Gaussian elimination with partial pivoting (k is the joint count).
  std::vector<double> A = B_, b(k);
  double scale = 0.0;
  for (double v : A) scale = std::max(scale, std::abs(v));
  // g' = -kappa g on the surface (drift stabilisation; g is at round-off where the run
  // entered the surface, and stays there).
  std::vector<double> gs;
  if (opts_.sliding_stabilisation > 0) {
    gs.assign(nr, 0.0);
    sys_.set_sliding_values(lam_);
    sys_.root_values(t, xs, trial_sides_.data(), gs.data());
  }
  for (std::size_t a = 0; a < k; ++a) {
    const auto ia = static_cast<std::size_t>(set[a]);
    b[a] = -r0_[ia] - (gs.empty() ? 0.0 : opts_.sliding_stabilisation * gs[ia]);
  }
  if (!(scale > 0.0) || !std::isfinite(scale)) return false;
  for (std::size_t c = 0; c < k; ++c) {
    std::size_t p = c;
    for (std::size_t r = c + 1; r < k; ++r)
      if (std::abs(A[r * k + c]) > std::abs(A[p * k + c])) p = r;
    if (!(std::abs(A[p * k + c]) > 1e-13 * scale)) return false;
    if (p != c) {
      for (std::size_t j = 0; j < k; ++j) std::swap(A[c * k + j], A[p * k + j]);
      std::swap(b[c], b[p]);
    }
    for (std::size_t r = c + 1; r < k; ++r) {
      const double m = A[r * k + c] / A[c * k + c];
      for (std::size_t j = c; j < k; ++j) A[r * k + j] -= m * A[c * k + j];
      b[r] -= m * b[c];
    }
  }
  for (std::size_t c = k; c-- > 0;) {
    double v = b[c];
    for (std::size_t j = c + 1; j < k; ++j) v -= A[c * k + j] * b[j];
    b[c] = v / A[c * k + c];
  }
  for (std::size_t a = 0; a < k; ++a) {
    if (!std::isfinite(b[a])) return false;
    lam_[static_cast<std::size_t>(set[a])] = b[a];
  }
  sys_.set_sliding_values(lam_);
  return true;
}

bool Recorder::prepare(double t, const double* xs) {
  if (sliding_.empty()) return true;
  const std::size_t nx = x.size();
  if (lam_valid_ && lam_t_ == t && std::equal(xs, xs + nx, lam_x_.begin())) return true;
  lam_valid_ = false;
  if (!solve_lambda(t, xs, sliding_)) return false;
  lam_valid_ = true;
  lam_t_ = t;
  lam_x_.assign(xs, xs + nx);
  return true;
}

bool Recorder::try_slide(double t, const std::vector<int>& add) {
  if (opts_.mode != Mode::Continuous || held || add.empty()) return false;
  std::vector<int> set = sliding_;
  set.insert(set.end(), add.begin(), add.end());
  lam_valid_ = false;
  const std::size_t k = set.size();
  bool ok = solve_lambda(t, x.data(), set);
  // Attractive on both sides (dg'/dlambda < 0: the + side pushes down, the - side up) and
  // the equivalent value strictly inside (-1, 1) for every root of the set.
  for (std::size_t a = 0; ok && a < k; ++a) {
    ok = B_[a * k + a] < 0.0 && std::abs(lam_[static_cast<std::size_t>(set[a])]) < 1.0;
  }
  if (!ok) {
    lam_valid_ = false;
    prepare(t, x.data());  // the old set's values again
    return false;
  }
  lam_valid_ = false;  // the caller switches the side; the set is rebuilt and re-solved
  return true;
}

void Recorder::side_consistency(double t, std::size_t i, bool consistent[2]) {
  // For sign(g_i) = +1 and -1 (others at their current sides and last solved values):
  // does the field move g into that side?
  std::vector<double> r(sys_.roots().size(), 0.0);
  for (int c = 0; c < 2; ++c) {
    const int cand = c == 0 ? 1 : -1;
    trial_sides_ = sides;
    trial_sides_[i] = cand;
    sys_.set_sliding_values(lam_good_);
    sys_.root_rates(t, x.data(), trial_sides_.data(), r.data());
    consistent[c] = cand * r[i] > 0.0;
  }
  sys_.set_sliding_values(lam_good_);
}

int Recorder::leaving_side(double t, std::size_t i) {
  // The side the field goes to; when neither (or both) do, the side its last value reached.
  bool consistent[2];
  side_consistency(t, i, consistent);
  if (consistent[0]) return 1;
  if (consistent[1]) return -1;
  return i < lam_good_.size() && lam_good_[i] < 0.0 ? -1 : 1;
}

bool Recorder::settle_filippov_by_flow(double t) {
  // A filippov root that is not sliding but sits on its surface to within atol (a located
  // crossing, a start on the surface, several crossings at one instant) takes its side from
  // the flow, not from the round-off sign of g: the side whose field moves g into it; both
  // sides pointing in: slide if it can; both pointing out: keep the side it has. Continuous
  // mode only: sampled-data and fixed-step runs take every branch from the state.
  if (opts_.mode != Mode::Continuous) return false;
  const auto& specs = sys_.roots();
  g_.resize(specs.size());
  bool any = false;
  for (std::size_t pass = 0; pass <= specs.size(); ++pass) {
    masked_roots(t, x.data(), g_.data());
    bool changed = false;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      if (!specs[i].filippov || sides[i] == 0 || !(std::abs(g_[i]) <= opts_.atol)) continue;
      bool consistent[2];  // +1 side, -1 side
      side_consistency(t, i, consistent);
      int to = sides[i];
      if (consistent[0] && !consistent[1]) to = 1;
      else if (consistent[1] && !consistent[0]) to = -1;
      else if (!consistent[0] && !consistent[1] && try_slide(t, {static_cast<int>(i)})) to = 0;
      if (to == sides[i]) continue;
      if (to == 0) ++summary.stats.sliding_entries;
      switch_side(t, i, to, false, to == 0 ? 0 : to);
      rebuild_sliding();
      changed = any = true;
    }
    if (!changed) return any;
  }
  return any;
}

void Recorder::settle_all(double t) {
  // The other sides, the sliding set and the filippov sides decided by the flow depend on one
  // another (a sign switch moves tau_c across a saturation edge, which changes what the next
  // switch can do): iterate to a fixed point, bounded.
  std::vector<std::vector<int>> seen;
  for (std::size_t pass = 0; pass <= 2 * sys_.roots().size() + 2; ++pass) {
    const std::vector<int> before = sides;
    settle(t, true, false);
    reconcile_sliding(t);
    settle_filippov_by_flow(t);
    if (sides == before) return;
    // A cycle (a sign switch on its surface moving tau_c back and forth across a saturation
    // edge): no consistent choice of sides exists at this instant. Stop on the sides whose
    // continuous switches agree with their root values; the integrator resolves the rest by
    // located crossings.
    if (std::find(seen.begin(), seen.end(), sides) != seen.end()) break;
    seen.push_back(sides);
  }
  ++summary.stats.side_cycles;
  settle(t, true, false);
  reconcile_sliding(t);
}

void Recorder::reconcile_sliding(double t) {
  // After any switch the sliding set must still slide: solvable, attractive (B_ii < 0) and
  // |lambda_i| < 1 for each of its roots. A root that fails leaves (an unlocated event, to
  // the side its value reached, or where the field goes), and the rest are checked again.
  for (std::size_t pass = 0; pass <= sys_.roots().size() && !sliding_.empty(); ++pass) {
    lam_valid_ = false;
    const bool ok = solve_lambda(t, x.data(), sliding_);
    const std::size_t k = sliding_.size();
    std::vector<std::pair<int, int>> leave;  // root, side
    for (std::size_t a = 0; a < k; ++a) {
      const auto i = static_cast<std::size_t>(sliding_[a]);
      if (!ok) leave.emplace_back(sliding_[a], leaving_side(t, i));
      else if (!(B_[a * k + a] < 0.0) || !(std::abs(lam_[i]) < 1.0)) leave.emplace_back(sliding_[a], lam_[i] >= 0.0 ? 1 : -1);
    }
    if (leave.empty()) return;
    for (const auto& [i, to] : leave) switch_side(t, static_cast<std::size_t>(i), to, false, to);
    rebuild_sliding();
  }
}

void Recorder::masked_roots(double t, const double* xs, double* g) {
  const auto& specs = sys_.roots();
  const bool solved = prepare(t, xs);
  sys_.root_values(t, xs, sides.data(), g);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].latched && sides[i] == specs[i].latch_side) g[i] = specs[i].latch_side;
    else if (held && !specs[i].plant) g[i] = 1.0;
    // A sliding root leaves when its equivalent value reaches +-1 (or cannot be solved).
    else if (specs[i].filippov && sides[i] == 0) g[i] = solved ? 1.0 - std::abs(lam_[i]) : -1.0;
  }
}

bool Recorder::switch_side(double t, std::size_t i, int s, bool located, int direction) {
  if (sides[i] == s) return false;
  lam_valid_ = false;  // the sliding values depend on every side
  Event e;
  e.old_side = sides[i];
  e.side = s;
  sides[i] = s;
  e.t = t;
  e.root = static_cast<int>(i);
  e.direction = direction;
  e.located = located;
  if (opts_.record_event_states) e.x = x;
  summary.events.push_back(std::move(e));
  ++summary.stats.events_by_kind[event_kind(sys_.roots()[i], summary.events.back())];
  if (static_cast<long>(summary.events.size()) >= opts_.max_events && summary.status == Status::Ok) {
    summary.status = Status::EventLimit;
    summary.message = "event limit of " + std::to_string(opts_.max_events) + " reached at t = " +
                      std::to_string(t) + " (last: " + sys_.roots()[i].kind + ")";
  }
  return true;
}

void Recorder::settle(double t, bool keep_on_zero, bool skip_plant) {
  const auto& specs = sys_.roots();
  g_.resize(specs.size());
  // A root may depend on other sides (saturation on the Theta/Xi branches): iterate to the
  // fixed point; the dependencies are acyclic, so nr + 1 passes suffice.
  for (std::size_t pass = 0; pass <= specs.size() + 1; ++pass) {
    masked_roots(t, x.data(), g_.data());
    bool changed = false;
    for (std::size_t i = 0; i < specs.size(); ++i) {
      if (specs[i].latched && sides[i] == specs[i].latch_side) continue;
      if ((held && !specs[i].plant) || (skip_plant && specs[i].plant)) continue;
      if (specs[i].filippov && (sides[i] == 0 || skip_[i])) continue;  // sliding / just left
      // A filippov root on its surface (to atol) takes its side from the flow, not from the
      // round-off sign of g (settle_filippov_by_flow); only continuous-mode events decide it.
      if (specs[i].filippov && !held && opts_.mode == Mode::Continuous && std::abs(g_[i]) <= opts_.atol) continue;
      if (keep_on_zero && g_[i] == 0.0) continue;  // on the surface: keep the side it came from
      const int s = side_of(specs[i], g_[i]);
      if (s == sides[i]) continue;
      changed = true;
      switch_side(t, i, s, false, s);
    }
    if (!changed) return;
  }
}

void Recorder::zeno_check(double t) {
  recent_.push_back(t);
  while (recent_.size() > static_cast<std::size_t>(opts_.zeno_events)) recent_.pop_front();
  if (recent_.size() == static_cast<std::size_t>(opts_.zeno_events) &&
      recent_.back() - recent_.front() <= opts_.zeno_window) {
    summary.status = Status::Zeno;
    summary.message = "Zeno burst: " + std::to_string(opts_.zeno_events) + " events within " +
                      std::to_string(recent_.back() - recent_.front()) + " s before t = " +
                      std::to_string(t) + " (last: " +
                      sys_.roots()[summary.events.back().root].kind + ")";
  }
}

bool Recorder::handle_roots(double t, const int* found) {
  const auto& specs = sys_.roots();
  const std::vector<int> old_sides = sides;
  bool changed = false, terminal = false;
  // The sliding values at the event, for the exits and the left row (the last solved ones
  // when they cannot be solved here).
  if (!prepare(t, x.data())) lam_ = lam_good_;
  const std::vector<double> lam_event = lam_;
  skip_.assign(specs.size(), 0);
  // Filippov roots crossing at this instant: tried as one set first (two s_i reaching 0
  // together couple through the dynamics), then one by one.
  std::vector<int> crossing;
  for (std::size_t i = 0; i < specs.size(); ++i)
    if (found[i] != 0 && specs[i].filippov && sides[i] != 0) crossing.push_back(static_cast<int>(i));
  std::vector<char> slide(specs.size(), 0);
  if (crossing.size() > 1 && try_slide(t, crossing)) {
    for (int i : crossing) slide[static_cast<std::size_t>(i)] = 1;
  } else {
    for (int i : crossing) slide[static_cast<std::size_t>(i)] = try_slide(t, {i});
  }
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (found[i] == 0) continue;
    int d = found[i] > 0 ? 1 : -1;
    int to = d;
    if (specs[i].filippov && sides[i] == 0) {
      to = std::isfinite(lam_event[i]) && lam_event[i] != 0.0 ? (lam_event[i] > 0.0 ? 1 : -1) : leaving_side(t, i);
      d = to;                             // the direction g = s leaves in
      skip_[i] = 1;                       // g = s is still at round-off: keep that side
    } else if (slide[i]) {
      to = 0;
      ++summary.stats.sliding_entries;
    }
    if (switch_side(t, i, to, true, d)) {
      if (specs[i].filippov) rebuild_sliding();
      changed = true;
      terminal = terminal || specs[i].terminal;
    } else {
      ++summary.stats.ignored_redetections;  // the surface just handled, seen again
    }
  }
  if (!changed) {
    zeno_check(t);  // re-detections count towards a burst too: each one costs a restart
    return false;
  }
  if (obs_) {
    // Left limit: the state with the old modes (and the old sliding values).
    sys_.set_sliding_values(lam_event);
    obs_->on_row(t, x.data(), q.data(), old_sides.data(), 1);
  }
  lam_valid_ = false;
  // Every other side (and a found one, should another side's switch move its surface) is
  // checked against the new mode, and the sliding set against the new sides.
  settle_all(t);
  skip_.assign(specs.size(), 0);
  if (obs_) {
    prepare(t, x.data());
    obs_->on_row(t, x.data(), q.data(), sides.data(), 2);
  }
  zeno_check(t);
  if (terminal && summary.status == Status::Ok) {
    summary.status = Status::Terminated;
    summary.message = "terminal root " + specs[summary.events.back().root].kind + " at t = " +
                      std::to_string(t);
  }
  return true;
}

void Recorder::do_sample(double t, double h) {
  // Branches from the state, as a digital controller computes them; latches persist.
  const bool was_held = held;
  held = false;
  sys_.set_held(false);  // the branches come from the fresh control, not the held one
  sys_.sample_commit(x.data());  // the controller states reach their value at this sample
  // Plant sides are CVODES' (monitored between samples), not re-derived here.
  settle(t, false, true);
  held = was_held;
  sys_.set_held(was_held);
  sys_.sample(t, x.data(), sides.data(), h);
}

void Recorder::update_sides_fixed_step(double t) { settle(t, false, false); }

double Recorder::next_output_time() const {
  if (opts_.output_dt <= 0) return opts_.t_final;
  return std::min(opts_.t_final, t0_ + static_cast<double>(k_out_) * opts_.output_dt);
}

void Recorder::emit_output(double t) {
  if (opts_.output_dt <= 0) return;
  const double tol = 1e-12 * std::max(1.0, std::abs(t));
  if (t + tol < next_output_time()) return;
  if (t < opts_.t_final - tol) emit(t, 0);  // the end row is emitted by finish()
  while (next_output_time() <= t + tol && next_output_time() < opts_.t_final) ++k_out_;
}

void Recorder::emit(double t, int kind) {
  if (!obs_) return;
  prepare(t, x.data());
  obs_->on_row(t, x.data(), q.data(), sides.data(), kind);
}

void Recorder::finish(double t) {
  summary.t_end = t;
  summary.x_end = x;
  summary.quad_end = q;
  summary.sides_end = sides;
  emit(t, 4);
}

Summary integrate(HybridSystem& sys, const Options& opts, Observer* observer) {
  std::string err;
  if (!opts.IsValid(&err)) throw std::invalid_argument("invalid solver options: " + err);
  if (opts.mode == Mode::Euler || opts.mode == Mode::RK4)
    return integrate_fixed_step(sys, opts, observer);
  return integrate_cvodes(sys, opts, observer);
}

}  // namespace settle::solver
