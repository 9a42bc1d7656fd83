// settle/solver: event bookkeeping shared by every integration mode.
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
  sides_from_state(sys_, t0, x.data(), sides, g_);
  resolve_zero_sides(t0);
  summary = Summary{};
  summary.options = opts_;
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
    for (int cand : {+1, -1}) {
      std::vector<int> trial = sides;
      trial[i] = cand;
      if (sys_.rhs(t0, x.data(), trial.data(), f.data()) != 0) continue;
      for (std::size_t k = 0; k < x.size(); ++k) xt[k] = x[k] + dt * f[k];
      sys_.root_values(t0 + dt, xt.data(), trial.data(), gt.data());
      if ((gt[i] > 0.0 ? 1 : -1) == cand && gt[i] != 0.0) { sides[i] = cand; break; }
    }
    // Neither side is consistent: the flow holds the surface (sticking, sliding) or does not
    // leave it (a frozen ball): the tie side stays. Filippov sliding is a later extension.
  }
}

void Recorder::masked_roots(double t, const double* xs, double* g) {
  const auto& specs = sys_.roots();
  sys_.root_values(t, xs, sides.data(), g);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].latched && sides[i] == specs[i].latch_side) g[i] = specs[i].latch_side;
    else if (held && !specs[i].plant) g[i] = 1.0;
  }
}

bool Recorder::switch_side(double t, std::size_t i, int s, bool located, int direction) {
  if (sides[i] == s) return false;
  sides[i] = s;
  Event e;
  e.t = t;
  e.root = static_cast<int>(i);
  e.direction = direction;
  e.located = located;
  if (opts_.record_event_states) e.x = x;
  summary.events.push_back(std::move(e));
  ++summary.stats.events_by_kind[sys_.roots()[i].kind];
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
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (found[i] == 0) continue;
    const int d = found[i] > 0 ? 1 : -1;
    if (switch_side(t, i, d, true, d)) {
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
    // Left limit: the state with the old modes.
    obs_->on_row(t, x.data(), q.data(), old_sides.data(), 1);
  }
  // Every other side (and a found one, should another side's switch move its surface) is
  // checked against the new mode.
  settle(t, true, false);
  if (obs_) obs_->on_row(t, x.data(), q.data(), sides.data(), 2);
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
  if (obs_) obs_->on_row(t, x.data(), q.data(), sides.data(), kind);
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
