// settle/data: simulate a validated scenario and collect its trajectory, events and metrics.
#include <algorithm>
#include <chrono>
#include <memory>
#include <cmath>
#include <stdexcept>

#include "data/run.hpp"
#include "models/approach_law.hpp"
#include "models/closed_loop.hpp"

namespace settle::data {

const Channel* Trajectory::find(const std::string& name) const {
  for (const auto& c : states) if (c.name == name) return &c;
  for (const auto& c : signals) if (c.name == name) return &c;
  return nullptr;
}

namespace {

// Keeps the rows in a Trajectory (simulate() without a sink).
class MemorySink final : public RowSink {
 public:
  explicit MemorySink(Trajectory& tr) : tr_(tr) {}
  void begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) override {
    tr_.states = states;
    tr_.signals = signals;
  }
  void row(double t, std::int8_t kind, const double* x, const double* sig) override {
    tr_.t.push_back(t);
    tr_.kind.push_back(kind);
    for (auto* group : {&tr_.states, &tr_.signals}) {
      const double* v = group == &tr_.states ? x : sig;
      for (auto& c : *group) {
        c.data.insert(c.data.end(), v, v + c.width());
        v += c.width();
      }
    }
  }

 private:
  Trajectory& tr_;
};

// Passes the rows on to another sink and keeps the channels (without data) in a Trajectory.
class ChannelsOnly final : public RowSink {
 public:
  ChannelsOnly(RowSink& to, Trajectory& tr) : to_(to), tr_(tr) {}
  void begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) override {
    tr_.states = states;
    tr_.signals = signals;
    to_.begin(states, signals);
  }
  void row(double t, std::int8_t kind, const double* x, const double* sig) override { to_.row(t, kind, x, sig); }

 private:
  RowSink& to_;
  Trajectory& tr_;
};

std::vector<Channel> channels_of(const models::Layout& layout) {
  std::vector<Channel> out;
  for (const auto& b : layout.blocks()) out.push_back({b.name, b.rows, b.cols, b.unit, b.description, {}});
  return out;
}

// A row into the sink. A failure of the sink (a full disk under -o) is not the model's: it
// passes the solver's model-exception handlers as it was thrown (solver::NotTheModel).
void write_row(RowSink& sink, double t, int kind, const double* x, const double* sig) {
  try {
    sink.row(t, static_cast<std::int8_t>(kind), x, sig);
  } catch (const std::exception& e) {
    throw solver::NotTheModel(e.what(), std::current_exception());
  }
}

// Records every output row: the states as integrated and every declared signal, and the
// peak |tau_c| over the rows.
class TrajectoryRecorder final : public solver::Observer {
 public:
  TrajectoryRecorder(models::ClosedLoop& loop, RowSink& sink, std::vector<double>& peak_tau_c)
      : loop_(loop), sink_(sink), peak_(peak_tau_c) {
    sink_.begin(channels_of(loop.state_layout()), channels_of(loop.signal_layout()));
    sig_.resize(loop.signal_layout().size());
    vsig_.resize(sig_.size());
    if (const models::Block* b = loop.signal_layout().find("tau_c")) {
      tau_c_ = b->offset;
      peak_.assign(b->size(), 0.0);
    }
  }
  void on_row(double t, const double* x, const double*, const solver::ModeView& mode, int kind) override {
    // While switches slide, every signal is its mean over the vertex modes (the torque a
    // sampled loop applies on average as h -> 0, sign(s) as its weight lambda).
    std::fill(sig_.begin(), sig_.end(), 0.0);
    for (int v = 0; v < mode.vertices; ++v) {
      loop_.signals(t, x, mode.vertex(v), vsig_.data());
      const double w = mode.weight(v);
      for (std::size_t i = 0; i < sig_.size(); ++i) sig_[i] += w * vsig_[i];
    }
    // The layout's blocks are contiguous in x and in the signal vector, in declaration order.
    write_row(sink_, t, kind, x, sig_.data());
    if (tau_c_ >= 0)
      for (std::size_t i = 0; i < peak_.size(); ++i) peak_[i] = std::max(peak_[i], std::abs(sig_[tau_c_ + i]));
  }

 private:
  models::ClosedLoop& loop_;
  RowSink& sink_;
  std::vector<double>& peak_;
  int tau_c_ = -1;
  std::vector<double> sig_, vsig_;
};

// The scalar approach-law system: the state s and the applied law s' at every row.
class ApproachRecorder final : public solver::Observer {
 public:
  ApproachRecorder(models::ApproachLawSystem& sys, RowSink& sink) : sys_(sys), sink_(sink) {
    std::vector<Channel> states = {{"s", 1, 1, "", "sliding variable s of s' = sat(u(s)) + Delta(t) (MODEL.md §12)", {}}};
    if (sys_.twisting())
      states.push_back({"v", 1, 1, "1/s", "super-twisting integral state v, v' = -k2 sign(s)", {}});
    sink_.begin(states, {
        {"s_dot", 1, 1, "1/s", "s' = sat(u) + Delta (eq 44, after the output limit)", {}},
        {"u", 1, 1, "1/s", "applied law sat(u(s)) (the output limit on the branch of the mode; its mean over the sliding modes)", {}},
        {"delta", 1, 1, "1/s", "disturbance Delta(t)", {}},
        {"u_sq", 1, 1, "1/s^2", "u^2, the ISV integrand (its mean over the sliding modes: the chattering law's mean square)", {}},
        {"sign_s", 1, 1, "", "value of sign(s): the side, or its mean over the sliding modes (the weight lambda) while s slides", {}},
    });
  }
  void on_row(double t, const double* x, const double*, const solver::ModeView& mode, int kind) override {
    double sdot = 0.0, u = 0.0, u_sq = 0.0, sign = 0.0;
    for (int v = 0; v < mode.vertices; ++v) {
      const int* sides = mode.vertex(v);
      const double w = mode.weight(v);
      double xd[2] = {0.0, 0.0};
      sys_.rhs(t, x, sides, xd);
      sdot += w * xd[0];
      const double uv = sys_.input(t, x, sides);
      u += w * uv;
      u_sq += w * uv * uv;
      // While super-twisting holds its set, sign(s) is its equivalent value Delta'/k2.
      sign += w * (sys_.held(sides) ? sys_.delta_rate(t) / sys_.params().k2 : sys_.sign_value(sides));
    }
    const double sig[5] = {sdot, u, sys_.delta(t), u_sq, sign};
    write_row(sink_, t, kind, x, sig);  // x: s (and super-twisting's v)
  }

 private:
  models::ApproachLawSystem& sys_;
  RowSink& sink_;
};

void record_events(const solver::Summary& summary, const std::vector<solver::RootSpec>& specs,
                   std::vector<EventRow>& out) {
  for (const auto& e : summary.events)
    // A Filippov root's entry into sliding and its exit are events of their own kind.
    out.push_back({e.t, solver::event_kind(specs[e.root], e), specs[e.root].component, e.direction, e.located});
}

RunResult simulate_approach(const Scenario& sc, const std::vector<models::Threshold>& thresholds, RowSink& sink) {
  RunResult run;
  run.scenario = sc;
  models::ApproachParams ap = sc.approach;
  if (ap.sta_hold == 0.0) ap.sta_hold = 1e3 * ap.k2 * sc.solver.atol;  // the resolvable level
  models::ApproachLawSystem sys(ap, {thresholds, sc.diverge_e1});
  ApproachRecorder rec(sys, sink);
  run.summary = solver::integrate(sys, sc.solver, &rec);
  run.quadrature_names = {"IAE_s", "ISV_u"};
  record_events(run.summary, sys.roots(), run.events);
  const auto& q = run.summary.quad_end;
  run.metrics.iae.push_back(q.size() > 0 ? q[0] : 0.0);
  run.metrics.isv_m.push_back(q.size() > 1 ? q[1] : 0.0);  // the applied law is the input
  return run;
}

}  // namespace

std::unique_ptr<models::ClosedLoop> closed_loop(const Scenario& sc, const models::LoopOptions& lo) {
  const int n = sc.plant.joints;
  return std::make_unique<models::ClosedLoop>(sc.plant, sc.reference.make(n), models::Disturbance(sc.disturbance.terms(n), n),
                                              sc.controller.make(n, lo), lo);
}

RunResult simulate(const Scenario& sc, const std::vector<models::Threshold>& thresholds, RowSink* rows) {
  const auto wall0 = std::chrono::steady_clock::now();
  Trajectory kept;
  MemorySink memory(kept);
  std::unique_ptr<ChannelsOnly> forward;
  if (rows) forward = std::make_unique<ChannelsOnly>(*rows, kept);
  RowSink& sink = rows ? static_cast<RowSink&>(*forward) : memory;
  auto keep = [&](RunResult& run) { run.trajectory = std::move(kept); };
  if (sc.model == Model::ApproachLaw) {
    RunResult run = simulate_approach(sc, thresholds, sink);
    keep(run);
    run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return run;
  }
  RunResult run;
  run.scenario = sc;
  models::LoopOptions lo;
  lo.power_zero_events = sc.power_zero_events;
  lo.thresholds = thresholds;
  lo.diverge_e1 = sc.diverge_e1;
  if (sc.arrival) lo.arrival_level = sc.arrival_level > 0 ? sc.arrival_level : 1e3 * sc.solver.atol;
  const auto owned = closed_loop(sc, lo);
  models::ClosedLoop& loop = *owned;
  TrajectoryRecorder rec(loop, sink, run.metrics.peak_tau_c);
  run.summary = solver::integrate(loop, sc.solver, &rec);
  run.quadrature_names = loop.quadrature_names();

  record_events(run.summary, loop.roots(), run.events);

  const int n = sc.plant.joints;
  const auto& q = run.summary.quad_end;
  Metrics& m = run.metrics;
  const double span = run.summary.t_end - sc.solver.t0;
  for (int i = 0; i < n; ++i) {
    m.iae.push_back(q[i]);
    m.itae.push_back(q[n + i]);
    m.isv_m.push_back(q[2 * n + i]);
    m.isv_c.push_back(q[3 * n + i]);
    m.saturated_fraction.push_back(span > 0 ? q[4 * n + i] / span : 0.0);
  }
  keep(run);
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return run;
}

}  // namespace settle::data
