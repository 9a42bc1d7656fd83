// settle/solver: event bookkeeping and the sliding field, shared by every integration mode.
//
// The modes. Nothing sliding: one mode, `sides`. k roots sliding (set_): 2^k vertex modes vs_,
// every sliding root at +-1 by the bits of the vertex index and every other root with its own
// side per vertex (solver/hybrid.hpp, docs/sliding.md). The field, the quadratures and the
// observers' rows are the product-weight combinations of the vertex modes; CVODES watches
// every root at every vertex, so a saturation edge that only one sign of a switch crosses is
// located in that vertex alone.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "solver/driver.hpp"
#include "solver/internal.hpp"

namespace settle::solver {

Recorder::Recorder(HybridSystem& sys, const Options& opts, Observer* obs)
    : sys_(sys), opts_(opts), obs_(obs) {}

// --------------------------------------------------------------------------- modes ------

bool Recorder::in_set(std::size_t j) const {
  return std::find(set_.begin(), set_.end(), static_cast<int>(j)) != set_.end();
}

bool Recorder::masked(std::size_t j, const int* s) const {
  const RootSpec& r = sys_.roots()[j];
  return (r.latched && s[j] == r.latch_side) || (held && !r.plant);
}

bool Recorder::can_slide(std::size_t j) const {
  const RootSpec& r = sys_.roots()[j];
  if (r.latched || r.terminal || r.restart_only || r.hold) return false;
  // Continuous mode: any surface. Sampled-data: the plant's own surfaces between samples
  // (Coulomb friction sticks whatever the controller holds); the controller's switches take
  // their branches from the state at the samples. Fixed-step: none (Simulink without
  // zero-crossing detection).
  if (opts_.mode == Mode::Continuous) return !held;
  if (opts_.mode == Mode::Sampled) return held && r.plant;
  return false;
}

void Recorder::sync_sides() {
  for (std::size_t j = 0; j < nr_; ++j) sides[j] = vs(0)[j];
  for (int j : set_) sides[static_cast<std::size_t>(j)] = 0;
}

std::vector<double> Recorder::mode_weights(double t) {
  // (Where the weights cannot be solved, the plain mean of the vertex modes.)
  std::vector<double> w(static_cast<std::size_t>(nv_), 1.0 / nv_);
  if (!set_.empty() && prepare(t, x.data()) && sol_.weights.size() == nv_)
    for (int v = 0; v < nv_; ++v) w[static_cast<std::size_t>(v)] = sol_.weights[v];
  return w;
}

ModeView Recorder::view(const std::vector<int>& s, const std::vector<int>& modes, const std::vector<double>& w) const {
  ModeView m;
  m.sides = s.data();
  m.vertices = static_cast<int>(w.size());
  m.vertex_sides = modes.data();
  m.weights = w.data();
  m.roots = nr_;
  return m;
}

void Recorder::record(double t, std::size_t j, int old_side, int new_side, bool located, int direction, int vertex) {
  Event e;
  e.t = t;
  e.root = static_cast<int>(j);
  e.direction = direction;
  e.located = located;
  e.side = new_side;
  e.old_side = old_side;
  e.vertex = vertex;
  if (opts_.record_event_states) e.x = x;
  summary.events.push_back(std::move(e));
  ++summary.stats.events_by_kind[event_kind(sys_.roots()[j], summary.events.back())];
  if (!located) record_unlocated(t);
  if (static_cast<long>(summary.events.size()) >= opts_.max_events && summary.status == Status::Ok) {
    summary.status = Status::EventLimit;
    summary.message = "event limit of " + std::to_string(opts_.max_events) + " reached at t = " +
                      std::to_string(t) + " (last: " + sys_.roots()[j].kind + ")";
  }
}

void Recorder::record_unlocated(double t) {
  // A burst of branch changes that no root located: in continuous mode a jump follows a
  // located discontinuity, a few surfaces at a time; a hundred within a microsecond means
  // the modes are being decided by round-off (SOLVER.md item 3, issue 12).
  if (opts_.mode != Mode::Continuous) return;
  recent_unlocated_.push_back(t);
  while (recent_unlocated_.size() > static_cast<std::size_t>(opts_.zeno_events)) recent_unlocated_.pop_front();
  if (recent_unlocated_.size() == static_cast<std::size_t>(opts_.zeno_events) &&
      recent_unlocated_.back() - recent_unlocated_.front() <= 1e3 * opts_.zeno_window) {
    suspect("unlocated_burst", t,
            std::to_string(opts_.zeno_events) + " branch changes without a located crossing within " +
                std::to_string(recent_unlocated_.back() - recent_unlocated_.front()) +
                " s: the modes follow round-off, not the field");
    recent_unlocated_.clear();
  }
}

bool Recorder::switch_all(double t, std::size_t j, int s, bool located, int direction) {
  bool any = false;
  for (int v = 0; v < nv_; ++v) any = any || vs(v)[j] != s;
  if (!any) return false;
  const int old = vs(0)[j];
  for (int v = 0; v < nv_; ++v) vs(v)[j] = s;
  sync_sides();
  sol_valid_ = false;
  record(t, j, old, s, located, direction, -1);
  return true;
}

void Recorder::suspect(const char* kind, double t, const std::string& detail) {
  for (auto& s : summary.suspicions) {
    if (s.kind == kind) { ++s.count; return; }
  }
  summary.suspicions.push_back({kind, 1, t, detail});
}

// ------------------------------------------------------------------------- start --------

void Recorder::start(double t0) {
  t0_ = t0;
  k_out_ = 1;
  nr_ = sys_.roots().size();
  nx_ = sys_.num_states();
  x.assign(nx_, 0.0);
  q.assign(sys_.num_quadratures(), 0.0);
  sys_.initial_state(t0, x.data());
  sides.assign(nr_, 0);
  skip_.assign(nr_, 0);
  set_.clear();
  nv_ = 1;
  sol_valid_ = false;
  set_inexact_ = false;
  coupled_flagged_ = false;
  recent_.clear();
  recent_unlocated_.clear();
  summary = Summary{};
  summary.options = opts_;
  sides_from_state(sys_, t0, x.data(), sides, g_);
  vs_ = sides;
  // A root exactly on its surface at the start (q' = 0 at rest with Coulomb friction, s = 0
  // for a baseline that starts on its surface) has no side yet: it slides when both sides
  // point into the surface, else it takes the side the flow goes to.
  sys_.root_values(t0, x.data(), vs(0), g_.data());
  const std::vector<double> g0 = g_;
  for (std::size_t i = 0; i < nr_; ++i) {
    if (g0[i] != 0.0 || masked(i, vs(0)) || in_set(i) || sys_.roots()[i].hold) continue;
    if (can_slide(i) && try_slide(t0, {static_cast<int>(i)})) continue;
    bool consistent[2];
    side_consistency(t0, i, consistent);
    const int to = consistent[0] && !consistent[1] ? 1 : (consistent[1] && !consistent[0] ? -1 : vs(0)[i]);
    for (int v = 0; v < nv_; ++v) vs(v)[i] = to;  // the initial mode, not an event
    sync_sides();
    sol_valid_ = false;
  }
  settle_all(t0);
  // A start inside an arrival band (on the reference, with the integral states at 0).
  sys_.root_values(t0, x.data(), vs(0), g_.data());
  const std::vector<double> g1 = g_;
  for (std::size_t i = 0; i < nr_; ++i)
    if (sys_.roots()[i].hold && g1[i] < 0.0 && vs(0)[i] > 0) try_hold(t0, i);
  // A start already beyond a divergence bound has diverged: no crossing would ever say so.
  for (std::size_t i = 0; i < nr_ && summary.status == Status::Ok; ++i) {
    const RootSpec& r = sys_.roots()[i];
    if (r.diverges && g1[i] >= 0.0) {
      summary.status = Status::Diverged;
      summary.message = diverged_message(r, t0, true);
    }
  }
}

// ------------------------------------------------------------------ arrival holds -------

Recorder::Snapshot Recorder::snapshot() const {
  return {x, sides, set_, nv_, vs_, summary.events.size(), summary.stats, summary.suspicions, set_inexact_};
}

void Recorder::restore(const Snapshot& s) {
  x = s.x;
  sides = s.sides;
  set_ = s.set;
  nv_ = s.nv;
  vs_ = s.vs;
  summary.events.resize(s.events);
  summary.stats = s.stats;
  summary.suspicions = s.suspicions;
  set_inexact_ = s.inexact;
  sol_valid_ = false;
}

bool Recorder::try_hold(double t, std::size_t j) {
  if (opts_.mode != Mode::Continuous || held) return false;
  const Snapshot before = snapshot();
  if (!sys_.arrive(static_cast<int>(j), t, x.data())) return false;
  for (int v = 0; v < nv_; ++v) vs(v)[j] = -1;
  sync_sides();
  sol_valid_ = false;
  settle_all(t);  // the group's switches slide on their held functions
  // Consistent when the held field keeps the state in the band to t_final, to first order:
  // g + g' (t_f - t) <= 0, with g' the system's exact right derivative along the field
  // (hold_rate), else a forward difference (g is a norm of the group's arguments, all 0
  // here, so a central one would see no slope).
  bool ok = vs(0)[j] < 0;
  if (ok) {
    std::vector<double> F(nx_);
    ok = rhs(t, x.data(), F.data()) == 0;
    if (ok) {
      gtmp_.resize(nr_);
      sys_.root_values(t, x.data(), vs(0), gtmp_.data());
      const double g0 = gtmp_[j];
      double rate = sys_.hold_rate(static_cast<int>(j), t, x.data(), vs(0), F.data());
      if (std::isnan(rate)) {
        double fn = 0.0;
        for (double v : F) fn = std::max(fn, std::abs(v));
        const double d = 1e-8 / (1.0 + fn);
        xt_.resize(nx_);
        for (std::size_t i = 0; i < nx_; ++i) xt_[i] = x[i] + d * F[i];
        sys_.root_values(t + d, xt_.data(), vs(0), gtmp_.data());
        rate = (gtmp_[j] - g0) / d;
      }
      ok = std::isfinite(rate) && g0 + std::max(0.0, rate) * (opts_.t_final - t) <= 0.0;
    }
  }
  if (!ok) {
    restore(before);
    return false;
  }
  Event e;
  e.t = t;
  e.root = static_cast<int>(j);
  e.direction = -1;
  e.side = -1;
  e.old_side = 1;
  if (opts_.record_event_states) e.x = x;
  summary.events.insert(summary.events.begin() + static_cast<std::ptrdiff_t>(before.events), std::move(e));
  ++summary.stats.events_by_kind[sys_.roots()[j].kind];
  ++summary.stats.arrivals;
  return true;
}

// ----------------------------------------------------------------- the sliding field ----

double Recorder::difference_rate(double t, const double* xs, const int* s, std::size_t j, const double* f) {
  // d/dt g_j(t, x(t)) along f by a central difference: O(d^2) accurate, with d small against
  // the time scale of x and below the 100 Hz period of any disturbance the models have.
  double xn = 0.0, fn = 0.0;
  for (std::size_t i = 0; i < nx_; ++i) {
    xn = std::max(xn, std::abs(xs[i]));
    fn = std::max(fn, std::abs(f[i]));
  }
  const double d = std::min(1e-7, 1e-5 * (1.0 + xn) / (1.0 + fn));
  xt_.resize(nx_);
  gtmp_.resize(nr_);
  for (std::size_t i = 0; i < nx_; ++i) xt_[i] = xs[i] + d * f[i];
  sys_.root_values(t + d, xt_.data(), s, gtmp_.data());
  const double gp = gtmp_[j];
  for (std::size_t i = 0; i < nx_; ++i) xt_[i] = xs[i] - d * f[i];
  sys_.root_values(t - d, xt_.data(), s, gtmp_.data());
  return (gp - gtmp_[j]) / (2.0 * d);
}

void Recorder::vertex_rates(double t, const double* xs, const std::vector<int>& set, const std::vector<int>& modes,
                            int nv, std::vector<double>& rates, std::vector<double>* fields, bool* inexact) {
  const std::size_t k = set.size();
  rates.assign(static_cast<std::size_t>(nv) * k, 0.0);
  if (fields) fields->resize(static_cast<std::size_t>(nv) * nx_);
  std::vector<double> fbuf(fields ? 0 : nx_);
  rtmp_.resize(nr_);
  for (int v = 0; v < nv; ++v) {
    const int* s = modes.data() + static_cast<std::size_t>(v) * nr_;
    double* f = fields ? fields->data() + static_cast<std::size_t>(v) * nx_ : fbuf.data();
    if (sys_.rhs(t, xs, s, f) != 0) {
      std::fill(rates.begin(), rates.end(), std::numeric_limits<double>::quiet_NaN());
      return;
    }
    std::fill(rtmp_.begin(), rtmp_.end(), std::numeric_limits<double>::quiet_NaN());
    sys_.root_rates(t, xs, s, rtmp_.data());
    for (std::size_t a = 0; a < k; ++a) {
      const auto j = static_cast<std::size_t>(set[a]);
      double r = rtmp_[j];
      if (!std::isfinite(r)) {
        r = difference_rate(t, xs, s, j, f);
        if (inexact) *inexact = true;
      }
      rates[static_cast<std::size_t>(v) * k + a] = r;
    }
  }
}

SlideResult Recorder::solve_rates(double t, const double* xs, const std::vector<int>& set, const int* last_mode) {
  // g' = -kappa g on the surfaces (drift stabilisation; g is at round-off where the run
  // entered them, and stays there). A sliding root's g is the same in every vertex mode; the
  // last one evaluated is the system's cached point.
  gtmp_.resize(nr_);
  sys_.root_values(t, xs, last_mode, gtmp_.data());
  double target[kMaxSliding];
  for (std::size_t a = 0; a < set.size(); ++a) target[a] = -opts_.sliding_stabilisation * gtmp_[static_cast<std::size_t>(set[a])];
  ++summary.stats.sliding_solves;
  return solve_sliding(static_cast<int>(set.size()), rv_.data(), target);
}

SlideResult Recorder::solve_at(double t, const std::vector<int>& set, const std::vector<int>& modes, bool* inexact) {
  const int nv = 1 << set.size();
  vertex_rates(t, x.data(), set, modes, nv, rv_, nullptr, inexact);
  return solve_rates(t, x.data(), set, modes.data() + static_cast<std::size_t>(nv - 1) * nr_);
}

bool Recorder::prepare(double t, const double* xs) {
  if (set_.empty()) return true;
  if (sol_valid_ && sol_t_ == t && std::equal(xs, xs + nx_, sol_x_.begin())) return sol_ok_;
  vertex_rates(t, xs, set_, vs_, nv_, rv_, &fv_, nullptr);
  sol_ = solve_rates(t, xs, set_, vs(nv_ - 1));
  sol_ok_ = sol_.status == SlideSolve::Solved;
  if (set_.size() >= 2 && sol_ok_ && !coupled_flagged_) coupled_check(t);
  sol_valid_ = true;
  sol_t_ = t;
  sol_x_.assign(xs, xs + nx_);
  return sol_ok_;
}

void Recorder::coupled_check(double t) {
  // With two or more switches sliding, the field is unique only where it is affine in their
  // signs: then any chattering with the marginal duty cycles gives the same mean field.
  // Where a piecewise function (a saturated input at some vertices) couples two signs, the
  // mean field depends on how their chattering correlates, which the continuous model
  // cannot know: product weights assume it independent (docs/sliding.md). The interaction
  // terms are the Walsh coefficients of the vertex fields over sets of two or more signs.
  const int k = static_cast<int>(set_.size());
  double scale = 0.0, inter = 0.0;
  for (double v : fv_) scale = std::max(scale, std::abs(v));
  for (int S = 1; S < nv_; ++S) {
    if (__builtin_popcount(static_cast<unsigned>(S)) < 2) continue;
    for (std::size_t i = 0; i < nx_; ++i) {
      double c = 0.0;
      for (int v = 0; v < nv_; ++v) {
        int sgn = 1;
        for (int a = 0; a < k; ++a)
          if ((S >> a) & 1) sgn *= vertex_side(v, a);
        c += sgn * fv_[static_cast<std::size_t>(v) * nx_ + i];
      }
      inter = std::max(inter, std::abs(c) / nv_);
    }
  }
  if (inter > 1e-6 * scale) {
    coupled_flagged_ = true;
    suspect("sliding_coupled", t,
            std::to_string(k) + " switches slide at once and their vertex fields are not affine in the signs (interaction " +
                std::to_string(inter / scale) + " of the field): the mean field depends on how their chattering correlates; "
                "product weights assume it independent");
  }
}

int Recorder::rhs(double t, const double* xs, double* xdot) {
  if (set_.empty()) return sys_.rhs(t, xs, vs(0), xdot);
  if (!prepare(t, xs)) return 1;
  std::fill(xdot, xdot + nx_, 0.0);
  for (int v = 0; v < nv_; ++v) {
    const double w = sol_.weights[v];
    const double* f = fv_.data() + static_cast<std::size_t>(v) * nx_;
    for (std::size_t i = 0; i < nx_; ++i) xdot[i] += w * f[i];
  }
  return 0;
}

int Recorder::quadrature(double t, const double* xs, double* qdot) {
  if (set_.empty()) return sys_.quadrature_rhs(t, xs, vs(0), qdot);
  if (!prepare(t, xs)) return 1;
  const std::size_t nq = q.size();
  std::fill(qdot, qdot + nq, 0.0);
  qv_.resize(nq);
  for (int v = 0; v < nv_; ++v) {
    const int r = sys_.quadrature_rhs(t, xs, vs(v), qv_.data());
    if (r != 0) return r;
    for (std::size_t i = 0; i < nq; ++i) qdot[i] += sol_.weights[v] * qv_[i];
  }
  return 0;
}

void Recorder::cv_roots(double t, const double* xs, double* g) {
  const bool solved = prepare(t, xs);
  gtmp_.resize(nr_);
  for (int v = 0; v < nv_; ++v) {
    const int* s = vs(v);
    sys_.root_values(t, xs, s, gtmp_.data());
    double* gv = g + static_cast<std::size_t>(v) * nr_;
    for (std::size_t j = 0; j < nr_; ++j) {
      const RootSpec& r = sys_.roots()[j];
      if (r.latched && s[j] == r.latch_side) gv[j] = r.latch_side;
      else if ((held && !r.plant) || in_set(j)) gv[j] = 1.0;
      else gv[j] = gtmp_[j];
    }
  }
  // A sliding root leaves where its weight reaches 0 or 1 (or cannot be solved).
  for (std::size_t a = 0; a < set_.size(); ++a)
    g[static_cast<std::size_t>(nv_) * nr_ + a] = solved ? 1.0 - std::abs(sol_.lambda[static_cast<int>(a)]) : -1.0;
}

// ------------------------------------------------------------------ sliding set ---------

bool Recorder::settle_mode(double t, int* s, const std::vector<int>& set, bool keep_on_zero, bool skip_plant,
                           std::vector<char>* changed) {
  const auto& specs = sys_.roots();
  g_.resize(nr_);
  auto sliding = [&](std::size_t j) { return std::find(set.begin(), set.end(), static_cast<int>(j)) != set.end(); };
  // A root may depend on other sides (saturation on the Theta/Xi branches): iterate to the
  // fixed point; the dependencies are acyclic, so nr + 1 passes suffice.
  for (std::size_t pass = 0; pass <= nr_ + 1; ++pass) {
    sys_.root_values(t, x.data(), s, g_.data());
    bool any = false;
    for (std::size_t j = 0; j < nr_; ++j) {
      if (sliding(j) || masked(j, s) || skip_[j] || specs[j].hold) continue;
      if (skip_plant && specs[j].plant) continue;
      // A switch on its surface (to atol) takes its side from the flow (settle_by_flow),
      // not from the round-off sign of g.
      if (specs[j].filippov && can_slide(j) && std::abs(g_[j]) <= opts_.atol) continue;
      if (keep_on_zero && g_[j] == 0.0) continue;  // on the surface: keep the side it came from
      const int ns = side_of(specs[j], g_[j]);
      if (ns == s[j]) continue;
      s[j] = ns;
      any = true;
      if (changed) (*changed)[j] = 1;
    }
    if (!any) return true;
  }
  return false;  // still changing after every pass: the sides decide one another in a cycle
}

void Recorder::settle(double t, bool keep_on_zero, bool skip_plant) {
  const std::vector<int> before = vs_;
  bool fixed = true;
  for (int v = 0; v < nv_; ++v) fixed = settle_mode(t, vs(v), set_, keep_on_zero, skip_plant, nullptr) && fixed;
  if (!fixed) {
    ++summary.stats.side_cycles;
    suspect("side_cycle", t, "the sides of the roots decide one another in a cycle: no mode agrees with its own root values");
  }
  if (vs_ == before) return;
  sol_valid_ = false;
  // One event per root that moved in every vertex mode alike, else one per vertex.
  for (std::size_t j = 0; j < nr_; ++j) {
    int moved = 0;
    bool alike = true;
    for (int v = 0; v < nv_; ++v) {
      const std::size_t i = static_cast<std::size_t>(v) * nr_ + j;
      if (vs_[i] != before[i]) ++moved;
      alike = alike && vs_[i] == vs_[j] && before[i] == before[j];
    }
    if (moved == 0) continue;
    if (moved == nv_ && alike) {
      record(t, j, before[j], vs_[j], false, vs_[j], -1);
      continue;
    }
    for (int v = 0; v < nv_; ++v) {
      const std::size_t i = static_cast<std::size_t>(v) * nr_ + j;
      if (vs_[i] != before[i]) record(t, j, before[i], vs_[i], false, vs_[i], v);
    }
  }
  sync_sides();
}

void Recorder::side_consistency(double t, std::size_t j, bool consistent[2]) {
  // With root j at +1 (then -1) in every vertex mode, its dependent sides settled, and the
  // current sliding set at its weights: does the field move g_j into that side?
  const std::vector<double> w = mode_weights(t);
  for (int c = 0; c < 2; ++c) {
    const int cand = c == 0 ? 1 : -1;
    std::vector<int> modes = vs_;
    for (int v = 0; v < nv_; ++v) {
      int* s = modes.data() + static_cast<std::size_t>(v) * nr_;
      s[j] = cand;
      settle_mode(t, s, set_, true, false, nullptr);
    }
    std::vector<double> r;
    vertex_rates(t, x.data(), {static_cast<int>(j)}, modes, nv_, r, nullptr, nullptr);
    double rate = 0.0;
    for (int v = 0; v < nv_; ++v) rate += w[static_cast<std::size_t>(v)] * r[static_cast<std::size_t>(v)];
    consistent[c] = cand * rate > 0.0;
  }
}

double Recorder::side_rate_sum(int a, int k, int side) const {
  double r = 0.0;
  const int nv = 1 << k;
  for (int v = 0; v < nv; ++v)
    if (vertex_side(v, a) == side) r += rv_[static_cast<std::size_t>(v * k + a)];
  return r;
}

bool Recorder::points_in(int a, int k) const { return side_rate_sum(a, k, +1) < 0.0 && side_rate_sum(a, k, -1) > 0.0; }

bool Recorder::try_slide(double t, const std::vector<int>& add, const std::vector<int>* dirs, bool flag_failure) {
  if (add.empty()) return false;
  for (int j : add)
    if (in_set(static_cast<std::size_t>(j)) || !can_slide(static_cast<std::size_t>(j))) return false;
  std::vector<int> set = set_;
  set.insert(set.end(), add.begin(), add.end());
  const int k = static_cast<int>(set.size());
  if (k > kMaxSliding) {
    suspect("sliding_limit", t, "more than " + std::to_string(kMaxSliding) +
                                    " surfaces would slide at once; the extra ones cross instead");
    return false;
  }
  const int nv = 1 << k;
  // The enlarged vertex modes: vertex v extends old vertex (v mod nv_) by the new roots at
  // the sides of its high bits; every other root then takes its side from its value there
  // (tau_c jumps with the sign, so a saturation edge can be crossed at one vertex only).
  std::vector<int> modes(static_cast<std::size_t>(nv) * nr_);
  std::vector<std::vector<char>> changed(static_cast<std::size_t>(nv), std::vector<char>(nr_, 0));
  for (int v = 0; v < nv; ++v) {
    int* s = modes.data() + static_cast<std::size_t>(v) * nr_;
    std::copy(vs(v % nv_), vs(v % nv_) + nr_, s);
    for (std::size_t b = 0; b < add.size(); ++b)
      s[static_cast<std::size_t>(add[b])] = vertex_side(v, static_cast<int>(set_.size() + b));
    settle_mode(t, s, set, true, false, &changed[static_cast<std::size_t>(v)]);
  }
  bool inexact = false;
  const SlideResult res = solve_at(t, set, modes, &inexact);
  if (!res.attractive()) {
    // Each new surface attracts on its own (its + side pushes g down and its - side up, the
    // others at their current weights) but no consistent weights exist: the run will cross
    // where it should slide.
    // (A rank-deficient set whose surfaces contradict each other has no joint sliding: the
    // roots cross, correctly. A solve that failed numerically is the doubtful case.)
    if (flag_failure && failed_numerically(res.status)) {
      bool all_in = true;
      for (std::size_t b = 0; b < add.size(); ++b) all_in = all_in && points_in(static_cast<int>(set_.size() + b), k);
      if (all_in)
        suspect("sliding_unsolved", t,
                std::string("the fields on both sides point into the surface(s) but the sliding weights are ") +
                    to_string(res.status) + " (" + sys_.roots()[static_cast<std::size_t>(add[0])].kind + ")");
    }
    sol_valid_ = false;
    return false;
  }
  // Commit: the new roots slide; the sides that moved at the new vertices are jumps.
  std::vector<int> old_side(add.size());
  for (std::size_t b = 0; b < add.size(); ++b) old_side[b] = vs(0)[static_cast<std::size_t>(add[b])];
  set_ = set;
  nv_ = nv;
  vs_ = std::move(modes);
  sol_valid_ = false;
  for (std::size_t b = 0; b < add.size(); ++b) {
    record(t, static_cast<std::size_t>(add[b]), old_side[b], 0, true, dirs ? (*dirs)[static_cast<std::size_t>(add[b])] : 0, -1);
    ++summary.stats.sliding_entries;
  }
  for (int v = 0; v < nv; ++v)
    for (std::size_t j = 0; j < nr_; ++j)
      if (changed[static_cast<std::size_t>(v)][j]) record(t, j, -vs(v)[j], vs(v)[j], false, vs(v)[j], v);
  if (inexact && !set_inexact_) {
    set_inexact_ = true;
    suspect("rate_by_difference", t,
            "a surface without an exact rate slides (" + sys_.roots()[static_cast<std::size_t>(add[0])].kind +
                "): its weights come from difference quotients");
  }
  sync_sides();
  return true;
}

void Recorder::leave(double t, std::size_t a, int to, bool located) {
  const auto j = static_cast<std::size_t>(set_[a]);
  const int nvn = nv_ / 2;
  std::vector<int> modes(static_cast<std::size_t>(nvn) * nr_);
  for (int v = 0; v < nv_; ++v) {
    if (vertex_side(v, static_cast<int>(a)) != to) continue;
    const int low = v & ((1 << a) - 1), high = (v >> (a + 1)) << a;
    std::copy(vs(v), vs(v) + nr_, modes.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(low | high) * nr_));
  }
  set_.erase(set_.begin() + static_cast<std::ptrdiff_t>(a));
  nv_ = nvn;
  vs_ = std::move(modes);
  for (int v = 0; v < nv_; ++v) vs(v)[j] = to;
  skip_[j] = 1;  // g is still at round-off: keep the side it leaves to at this instant
  sol_valid_ = false;
  set_inexact_ = false;
  sync_sides();
  record(t, j, 0, to, located, to, -1);
}

void Recorder::reconcile_sliding(double t) {
  // After any switch the sliding set must still slide: solvable, attractive and every
  // |lambda| < 1. A root that fails leaves (to the side its weight reached, or where the
  // field goes), and the rest are checked again.
  for (std::size_t pass = 0; pass <= nr_ && !set_.empty(); ++pass) {
    const int k = static_cast<int>(set_.size());
    const SlideResult res = solve_at(t, set_, vs_, nullptr);
    int worst = -1, to = 1;
    for (int a = 0; a < k && worst < 0; ++a) {
      if (res.status != SlideSolve::Solved) {
        // The field on the side whose rate leaves the surface; both pointing in but no
        // weights: the set cannot be held, and the run says so.
        if (failed_numerically(res.status) && points_in(a, k))
          suspect("sliding_unsolved", t,
                  std::string("a sliding set lost its weights (") + to_string(res.status) + ") while its fields still point in (" +
                      sys_.roots()[static_cast<std::size_t>(set_[static_cast<std::size_t>(a)])].kind + ")");
        worst = a;
        to = side_rate_sum(a, k, +1) >= 0.0 ? 1 : -1;
      } else if (!(std::abs(res.lambda[a]) < 1.0) || !(res.jacobian(a, a) < -1e-8 * res.rate_scale)) {
        worst = a;
        to = res.lambda[a] >= 0.0 ? 1 : -1;
      }
    }
    if (worst < 0) return;
    leave(t, static_cast<std::size_t>(worst), to, false);
  }
}

bool Recorder::settle_by_flow(double t) {
  // A switch that is not sliding but sits on its surface to within atol (a located crossing,
  // a start on the surface, several crossings at one instant) takes its side from the flow:
  // the side whose field moves g into it; both sides pointing in: slide if it can; both
  // pointing out: keep the side it has.
  bool any = false;
  const auto& specs = sys_.roots();
  for (std::size_t pass = 0; pass <= nr_; ++pass) {
    g_.resize(nr_);
    sys_.root_values(t, x.data(), vs(0), g_.data());
    const std::vector<double> g = g_;
    bool changed = false;
    for (std::size_t j = 0; j < nr_; ++j) {
      if (!specs[j].filippov || in_set(j) || !can_slide(j) || masked(j, vs(0)) || !(std::abs(g[j]) <= opts_.atol)) continue;
      bool consistent[2];  // +1 side, -1 side
      side_consistency(t, j, consistent);
      int to = vs(0)[j];
      if (consistent[0] && !consistent[1]) to = 1;
      else if (consistent[1] && !consistent[0]) to = -1;
      else if (!consistent[0] && !consistent[1] && try_slide(t, {static_cast<int>(j)})) {
        changed = any = true;
        continue;
      }
      if (switch_all(t, j, to, false, to)) changed = any = true;
    }
    if (!changed) return any;
  }
  return any;
}

void Recorder::settle_all(double t) {
  // The other sides, the sliding set and the switches decided by the flow depend on one
  // another: iterate to a fixed point, bounded.
  std::vector<std::pair<std::vector<int>, std::vector<int>>> seen;
  for (std::size_t pass = 0; pass <= 2 * nr_ + 2; ++pass) {
    const auto before = std::make_pair(set_, vs_);
    settle(t, true, false);
    reconcile_sliding(t);
    settle_by_flow(t);
    if (std::make_pair(set_, vs_) == before) return;
    if (std::find(seen.begin(), seen.end(), std::make_pair(set_, vs_)) != seen.end()) break;
    seen.push_back({set_, vs_});
  }
  // No consistent choice of modes at this instant: stop on these, and say the run is suspect.
  ++summary.stats.side_cycles;
  suspect("side_cycle", t, "the modes found no fixed point at an event; the fixed-point guard ended the cycle");
  settle(t, true, false);
  reconcile_sliding(t);
}

void Recorder::stop_at_terminal(double t) {
  if (summary.status != Status::Ok) return;
  const auto& specs = sys_.roots();
  for (auto it = summary.events.rbegin(); it != summary.events.rend(); ++it) {
    const RootSpec& r = specs[static_cast<std::size_t>(it->root)];
    if (!r.terminal) continue;
    if (r.diverges) {
      summary.status = Status::Diverged;
      summary.message = diverged_message(r, t, false);
    } else {
      summary.status = Status::Terminated;
      summary.message = "terminal root " + r.kind + " at t = " + std::to_string(t);
    }
    return;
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
                      sys_.roots()[summary.events.empty() ? 0 : summary.events.back().root].kind + ")";
  }
}

bool Recorder::handle_roots(double t, const int* found) {
  const auto& specs = sys_.roots();
  // The left limit's modes and weights, and the weights at the event for the exits.
  const std::vector<int> old_sides = sides, old_vs = vs_;
  const int old_nv = nv_;
  const std::vector<double> old_w = mode_weights(t);
  const SlideVec lam_event = sol_.lambda;
  const std::vector<double> x_left = x;  // an arrival moves the state onto its equilibrium
  skip_.assign(nr_, 0);
  bool changed = false, terminal = false;

  // 1. Roots crossed at every vertex mode (one surface, common to all) and at some only (a
  //    surface of one vertex's own, such as the saturation edge of one sign of a switch).
  std::vector<int> candidates, cand_dir(nr_, 0), arrivals;
  for (std::size_t j = 0; j < nr_; ++j) {
    if (in_set(j)) continue;
    if (specs[j].hold) {
      // Into the band while free: try to hold (after the other roots); out of it while held:
      // release. Anything else is the surface just handled.
      int d = 0;
      for (int v = 0; v < nv_ && d == 0; ++v) d = found[static_cast<std::size_t>(v) * nr_ + j];
      if (d == 0) continue;
      if (d < 0 && vs(0)[j] > 0) arrivals.push_back(static_cast<int>(j));
      else if (d > 0 && vs(0)[j] < 0) { switch_all(t, j, 1, true, 1); changed = true; }
      else ++summary.stats.ignored_redetections;
      continue;
    }
    int nf = 0, dsum = 0;
    for (int v = 0; v < nv_; ++v) {
      const int f = found[static_cast<std::size_t>(v) * nr_ + j];
      if (f != 0) { ++nf; dsum += f > 0 ? 1 : -1; }
    }
    if (nf == 0) continue;
    if (nf == nv_ && std::abs(dsum) == nv_) {
      const int d = dsum > 0 ? 1 : -1;
      bool already = true;
      for (int v = 0; v < nv_; ++v) already = already && vs(v)[j] == d;
      if (already) { ++summary.stats.ignored_redetections; continue; }  // the surface just handled
      if (can_slide(j)) {
        candidates.push_back(static_cast<int>(j));
        cand_dir[j] = d;
        continue;
      }
      switch_all(t, j, d, true, d);
      changed = true;
      terminal = terminal || specs[j].terminal;
      continue;
    }
    for (int v = 0; v < nv_; ++v) {
      const int f = found[static_cast<std::size_t>(v) * nr_ + j];
      if (f == 0) continue;
      const int d = f > 0 ? 1 : -1;
      if (vs(v)[j] == d) { ++summary.stats.ignored_redetections; continue; }
      const int old = vs(v)[j];
      vs(v)[j] = d;
      record(t, j, old, d, true, d, v);
      changed = true;
      terminal = terminal || specs[j].terminal;
    }
    sync_sides();
    sol_valid_ = false;
  }
  // 2. Sliding roots whose weight reached 0 or 1 leave to that side (highest index first:
  //    a leave renumbers the vertices of the bits above it only).
  for (std::size_t a = set_.size(); a-- > 0;) {
    if (found[static_cast<std::size_t>(old_nv) * nr_ + a] == 0) continue;
    const double lam = a < static_cast<std::size_t>(lam_event.size()) ? lam_event[static_cast<int>(a)] : 0.0;
    leave(t, a, std::isfinite(lam) && lam < 0.0 ? -1 : 1, true);
    changed = true;
  }
  // 3. Crossings that may slide: tried as one set first (two s_i reaching 0 together couple
  //    through the dynamics), then one by one; the others cross.
  if (!candidates.empty()) {
    const bool together = candidates.size() > 1 && try_slide(t, candidates, &cand_dir, false);
    for (int j : candidates) {
      if (together || try_slide(t, {j}, &cand_dir)) { changed = true; continue; }
      if (switch_all(t, static_cast<std::size_t>(j), cand_dir[static_cast<std::size_t>(j)], true, cand_dir[static_cast<std::size_t>(j)])) changed = true;
    }
  }
  for (int j : arrivals)
    if (try_hold(t, static_cast<std::size_t>(j))) changed = true;
  if (!changed) {
    zeno_check(t);  // re-detections count towards a burst too: each one costs a restart
    return false;
  }
  if (obs_) obs_->on_row(t, x_left.data(), q.data(), view(old_sides, old_vs, old_w), 1);
  settle_all(t);
  skip_.assign(nr_, 0);
  emit(t, 2);
  zeno_check(t);
  if (terminal) stop_at_terminal(t);
  return true;
}

// --------------------------------------------------------------- sampled, fixed-step ----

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
  sync_sides();
  sys_.sample(t, x.data(), sides.data(), h);
  sol_valid_ = false;
  // The held input changed: the plant's sliding set and its switches on their surfaces again.
  if (held) settle_all(t);
}

void Recorder::update_sides_fixed_step(double t) {
  const std::size_t before = summary.events.size();
  settle(t, false, false);
  // A divergence criterion whose branch changed in this step ends the run, as a located one
  // does (the other terminal roots keep their fixed-step meaning: a branch, no stop).
  for (std::size_t k = before; k < summary.events.size(); ++k)
    if (sys_.roots()[static_cast<std::size_t>(summary.events[k].root)].diverges) {
      stop_at_terminal(t);
      break;
    }
}

// ------------------------------------------------------------------------- output -------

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
  const std::vector<double> w = mode_weights(t);
  obs_->on_row(t, x.data(), q.data(), view(sides, vs_, w), kind);
}

void Recorder::finish(double t, bool row) {
  summary.t_end = t;
  summary.x_end = x;
  summary.quad_end = q;
  summary.sides_end = sides;
  if (row) emit(t, 4);
}

Summary integrate(HybridSystem& sys, const Options& opts, Observer* observer) {
  std::string err;
  if (!opts.IsValid(&err)) throw std::invalid_argument("invalid solver options: " + err);
  if (opts.mode == Mode::Euler || opts.mode == Mode::RK4)
    return integrate_fixed_step(sys, opts, observer);
  Options o = opts;
  o.method = o.integrator();  // the holds' integrator in sampled-data mode
  auto driver = uses_cvodes(o.method) ? make_cvodes_driver(sys, o, observer) : make_arkode_driver(sys, o, observer);
  return driver->run();
}

}  // namespace settle::solver
