// settle/data: simulate a validated scenario and collect its trajectory, events and metrics.
#include <chrono>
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

// Records every output row: the states as integrated and every declared signal.
class TrajectoryRecorder final : public solver::Observer {
 public:
  TrajectoryRecorder(models::ClosedLoop& loop, Trajectory& tr) : loop_(loop), tr_(tr) {
    for (const auto& b : loop.state_layout().blocks())
      tr_.states.push_back({b.name, b.rows, b.cols, b.unit, b.description, {}});
    for (const auto& b : loop.signal_layout().blocks())
      tr_.signals.push_back({b.name, b.rows, b.cols, b.unit, b.description, {}});
    sig_.resize(loop.signal_layout().size());
    vsig_.resize(sig_.size());
  }
  void on_row(double t, const double* x, const double*, const solver::ModeView& mode, int kind) override {
    tr_.t.push_back(t);
    tr_.kind.push_back(static_cast<std::int8_t>(kind));
    const auto& sb = loop_.state_layout().blocks();
    for (std::size_t k = 0; k < sb.size(); ++k)
      tr_.states[k].data.insert(tr_.states[k].data.end(), x + sb[k].offset, x + sb[k].offset + sb[k].size());
    // While switches slide, every signal is its mean over the vertex modes (the torque a
    // sampled loop applies on average as h -> 0, sign(s) as its weight lambda).
    std::fill(sig_.begin(), sig_.end(), 0.0);
    for (int v = 0; v < mode.vertices; ++v) {
      loop_.signals(t, x, mode.vertex(v), vsig_.data());
      const double w = mode.weight(v);
      for (std::size_t i = 0; i < sig_.size(); ++i) sig_[i] += w * vsig_[i];
    }
    const auto& gb = loop_.signal_layout().blocks();
    for (std::size_t k = 0; k < gb.size(); ++k)
      tr_.signals[k].data.insert(tr_.signals[k].data.end(), sig_.begin() + gb[k].offset,
                                 sig_.begin() + gb[k].offset + gb[k].size());
  }

 private:
  models::ClosedLoop& loop_;
  Trajectory& tr_;
  std::vector<double> sig_, vsig_;
};

// The scalar approach-law system: the state s and the applied law s' at every row.
class ApproachRecorder final : public solver::Observer {
 public:
  ApproachRecorder(models::ApproachLawSystem& sys, Trajectory& tr) : sys_(sys), tr_(tr) {
    tr_.states.push_back({"s", 1, 1, "", "sliding variable s of s' = sat(u(s)) + Delta(t) (MODEL.md §12)", {}});
    if (sys_.twisting())
      tr_.states.push_back({"v", 1, 1, "1/s", "super-twisting integral state v, v' = -k2 sign(s)", {}});
    tr_.signals.push_back({"s_dot", 1, 1, "1/s", "s' = sat(u) + Delta (eq 44, after the output limit)", {}});
    tr_.signals.push_back({"u", 1, 1, "1/s", "applied law sat(u(s)) (the output limit on the branch of the mode; its mean over the sliding modes)", {}});
    tr_.signals.push_back({"delta", 1, 1, "1/s", "disturbance Delta(t)", {}});
    tr_.signals.push_back({"u_sq", 1, 1, "1/s^2", "u^2, the ISV integrand (its mean over the sliding modes: the chattering law's mean square)", {}});
    tr_.signals.push_back({"sign_s", 1, 1, "", "value of sign(s): the side, or its mean over the sliding modes (the weight lambda) while s slides", {}});
  }
  void on_row(double t, const double* x, const double*, const solver::ModeView& mode, int kind) override {
    tr_.t.push_back(t);
    tr_.kind.push_back(static_cast<std::int8_t>(kind));
    for (std::size_t i = 0; i < tr_.states.size(); ++i) tr_.states[i].data.push_back(x[i]);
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
    tr_.signals[0].data.push_back(sdot);
    tr_.signals[1].data.push_back(u);
    tr_.signals[2].data.push_back(sys_.delta(t));
    tr_.signals[3].data.push_back(u_sq);
    tr_.signals[4].data.push_back(sign);
  }

 private:
  models::ApproachLawSystem& sys_;
  Trajectory& tr_;
};

void record_events(const solver::Summary& summary, const std::vector<solver::RootSpec>& specs,
                   std::vector<EventRow>& out) {
  for (const auto& e : summary.events)
    // A Filippov root's entry into sliding and its exit are events of their own kind.
    out.push_back({e.t, solver::event_kind(specs[e.root], e), specs[e.root].component, e.direction, e.located});
}

RunResult simulate_approach(const Scenario& sc) {
  RunResult run;
  run.scenario = sc;
  models::ApproachParams ap = sc.approach;
  if (ap.sta_hold == 0.0) ap.sta_hold = 1e3 * ap.k2 * sc.solver.atol;  // the resolvable level
  models::ApproachLawSystem sys(ap);
  ApproachRecorder rec(sys, run.trajectory);
  run.summary = solver::integrate(sys, sc.solver, &rec);
  run.quadrature_names = {"IAE_s", "ISV_u"};
  record_events(run.summary, sys.roots(), run.events);
  const auto& q = run.summary.quad_end;
  run.metrics.iae.push_back(q.size() > 0 ? q[0] : 0.0);
  run.metrics.isv_m.push_back(q.size() > 1 ? q[1] : 0.0);  // the applied law is the input
  return run;
}

}  // namespace

RunResult simulate(const Scenario& sc, const std::vector<models::Threshold>& thresholds) {
  const auto wall0 = std::chrono::steady_clock::now();
  if (sc.model == Model::ApproachLaw) {
    if (!thresholds.empty())
      throw std::invalid_argument("thresholds are defined for the closed loop only");
    RunResult run = simulate_approach(sc);
    run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    return run;
  }
  RunResult run;
  run.scenario = sc;
  models::LoopOptions lo;
  lo.power_zero_events = sc.power_zero_events;
  lo.thresholds = thresholds;
  if (sc.arrival) lo.arrival_level = sc.arrival_level > 0 ? sc.arrival_level : 1e3 * sc.solver.atol;
  models::ClosedLoop loop(sc.plant, sc.reference, sc.disturbance,
                          models::make_controller(sc.controller, sc.plant.joints, lo), lo);
  TrajectoryRecorder rec(loop, run.trajectory);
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
  m.peak_tau_c.assign(n, 0.0);
  if (const Channel* tc = run.trajectory.find("tau_c")) {
    for (std::size_t k = 0; k < run.trajectory.size(); ++k)
      for (int i = 0; i < n; ++i)
        m.peak_tau_c[i] = std::max(m.peak_tau_c[i], std::abs(tc->data[k * n + i]));
  }
  run.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return run;
}

}  // namespace settle::data
