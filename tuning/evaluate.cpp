// settle/tuning: evaluations, their parallel simulation and replay (evaluate.hpp).
#include "tuning/evaluate.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "solver/hybrid.hpp"
#include "verify/view.hpp"

namespace settle::tuning {

bool Evaluation::feasible(double tol) const {
  if (status != EvalStatus::Ok) return false;
  for (double c : constraints)
    if (!(c <= tol)) return false;
  return true;
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  std::size_t workers = threads > 0 ? static_cast<std::size_t>(threads) : std::max(1u, std::thread::hardware_concurrency());
  workers = std::min(workers, n);
  if (workers <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex m;
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w)
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < n; i = next++) {
        try {
          fn(i);
        } catch (...) {
          std::lock_guard<std::mutex> lock(m);
          if (!error) error = std::current_exception();
        }
      }
    });
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

namespace {

// The tracked error and the input of the objective: e1 and tau_m / tau_c for the arm, s and
// the applied law u for the approach-law system.
struct Signals {
  const data::Channel* e = nullptr;
  const data::Channel* u = nullptr;
  const data::Channel* u_sq = nullptr;  // the mean square of u over the sliding modes
};

Signals signals_of(const Spec& spec, const data::RunResult& run) {
  const bool approach = spec.base.model == data::Model::ApproachLaw;
  const std::string u = approach ? "u" : spec.isv_of;
  return {run.trajectory.find(approach ? "s" : "e1"), run.trajectory.find(u), run.trajectory.find(u + "_sq")};
}

const std::vector<double>& metric(const Spec& spec, const data::Metrics& m, const std::string& name) {
  if (name == "iae") return m.iae;
  if (name == "itae") return m.itae;
  return spec.isv_of == "tau_c" && spec.base.model == data::Model::Arm ? m.isv_c : m.isv_m;
}

double part_value(const Spec& spec, const data::Metrics& m, const Part& p) {
  const auto& v = metric(spec, m, p.metric);
  if (p.joint >= 0) return v.at(static_cast<std::size_t>(p.joint));
  double s = 0;
  for (double x : v) s += x;
  return s;
}

// Settling time into |e| <= band, from the located threshold events (|e1| on the arm, |s| on
// the approach-law system). A run that ends outside the band counts as 2 t_f.
double settling_time(const Spec& spec, const data::RunResult& run, const verify::View& view, const Signals& sig, double band) {
  if (!sig.e || run.trajectory.size() == 0) return 2 * run.scenario.solver.t_final;
  const bool arm = spec.base.model == data::Model::Arm;
  const double t = verify::settling_time(view, sig.e->name, arm ? "threshold_e1" : "threshold_s", band);
  return std::isfinite(t) ? t : 2 * run.scenario.solver.t_final;
}

}  // namespace

CaseResult run_case(const Spec& spec, const Case& c, const std::vector<double>& x, bool want_residuals,
                    const std::vector<double>& start_raw, const std::vector<double>& weights) {
  CaseResult out;
  data::Scenario sc;
  try {
    sc = spec.scenario(c, x);
  } catch (const std::exception& e) {
    out.message = e.what();
    return out;
  }
  std::vector<models::Threshold> thresholds;
  for (const auto& k : spec.constraints)
    if (k.kind == Constraint::Kind::SettlingTime) {
      if (sc.model == data::Model::Arm)
        for (int i = 0; i < sc.plant.joints; ++i) thresholds.push_back({"e1", i, k.band});
      else
        thresholds.push_back({"s", 0, k.band});
    }
  data::RunResult run;
  try {
    run = data::simulate(sc, thresholds);
  } catch (const std::exception& e) {
    out.message = fmt::format("case {}: {}", c.name, e.what());
    return out;
  }
  if (!run.summary.ok()) {
    out.message = fmt::format("case {}: {}: {}", c.name, solver::to_string(run.summary.status), run.summary.message);
    return out;
  }
  if (!run.summary.trusted()) out.suspect = fmt::format("case {}: suspect run: {}", c.name, run.summary.suspicion_report());
  for (const Part& p : spec.parts) out.raw.push_back(part_value(spec, run.metrics, p));
  for (double v : out.raw)
    if (!std::isfinite(v)) {
      out.message = fmt::format("case {}: an objective part is not finite", c.name);
      return out;
    }
  const Signals sig = signals_of(spec, run);
  const auto& tr = run.trajectory;
  const verify::View view = verify::make_view(run);
  for (const Constraint& k : spec.constraints) {
    double v = 0;
    switch (k.kind) {
      case Constraint::Kind::PeakError: {
        const double peak = sig.e ? verify::peak_abs_after(view, sig.e->name, k.after) : 0.0;
        v = (peak - k.max) / k.max;
        break;
      }
      case Constraint::Kind::SettlingTime: v = (settling_time(spec, run, view, sig, k.band) - k.max) / k.max; break;
      case Constraint::Kind::SaturatedFraction: {
        double f = 0;
        for (double s : run.metrics.saturated_fraction) f = std::max(f, s);
        v = (f - k.max) / k.max;
        break;
      }
      case Constraint::Kind::Greater:  // parameters only (Evaluator::finish)
      case Constraint::Kind::Part: v = -INFINITY; break;  // needs the start (Evaluator::finish)
    }
    out.constraint.push_back(v);
  }
  if (want_residuals) {
    // Residuals whose squares sum to the case's weighted normalised objective, by the
    // trapezoidal rule on the uniform output rows: sqrt(w |e| dt) for IAE, sqrt(w t |e| dt)
    // for ITAE, and for ISV sqrt(w dt) u and sqrt(w dt (mean(u^2) - u^2)), per joint and row
    // (u is the mean over the sliding modes; the second residual carries the chattering's
    // share of the ISV, 0 where nothing slides).
    std::vector<std::size_t> rows;
    // The uniform rows, with the start and end rows (kinds 0, 3, 4), once per time.
    for (std::size_t r = 0; r < tr.size(); ++r)
      if ((tr.kind[r] == 0 || tr.kind[r] == 3 || tr.kind[r] == 4) && (rows.empty() || tr.t[r] > tr.t[rows.back()]))
        rows.push_back(r);
    if (!sig.e || !sig.u || !sig.u_sq || rows.size() < 2) {
      out.message = fmt::format("case {}: the least-squares form needs uniform output rows (solver.output_rate > 0)", c.name);
      return out;
    }
    const int n = sig.e->width();
    for (std::size_t pi = 0; pi < spec.parts.size(); ++pi) {
      const Part& p = spec.parts[pi];
      const double scale = (weights.empty() ? p.weight : weights[pi]) / start_raw[pi];
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const double dt = 0.5 * (tr.t[rows[std::min(k + 1, rows.size() - 1)]] - tr.t[rows[k == 0 ? 0 : k - 1]]);
        const double t = tr.t[rows[k]];
        for (int i = 0; i < n; ++i) {
          if (p.joint >= 0 && i != p.joint) continue;
          const std::size_t at = rows[k] * static_cast<std::size_t>(n) + static_cast<std::size_t>(i);
          const double e = std::abs(sig.e->data[at]);
          if (p.metric == "iae") out.residuals.push_back(std::sqrt(scale * e * dt));
          else if (p.metric == "itae") out.residuals.push_back(std::sqrt(scale * std::max(t, 0.0) * e * dt));
          else {
            const double u = sig.u->data[at];
            out.residuals.push_back(std::sqrt(scale * dt) * u);
            out.residuals.push_back(std::sqrt(scale * dt * std::max(0.0, sig.u_sq->data[at] - u * u)));
          }
        }
      }
    }
  }
  out.ok = true;
  return out;
}

Evaluator::Evaluator(const Spec& spec, std::vector<Evaluation> replay)
    : spec_(spec), replay_(std::move(replay)) {
  for (const Part& p : spec.parts) weights.push_back(p.weight);
  threads_ = spec.settings.threads > 0 ? spec.settings.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

void Evaluator::measure_start() {
  const auto x = spec_.start();
  const std::size_t S = spec_.training.size(), P = spec_.parts.size();
  std::vector<CaseResult> res(S);
  parallel_for(S, threads_, [&](std::size_t i) { res[i] = run_case(spec_, spec_.training[i], x, false, {}); });
  if (solver::stop_requested()) throw Stop{fmt::format("interrupted by signal {}", solver::stop_requested())};
  start_raw_.assign(S * P, 0.0);
  for (std::size_t i = 0; i < S; ++i) {
    if (!res[i].ok) throw std::runtime_error("the starting gains fail: " + res[i].message);
    for (std::size_t p = 0; p < P; ++p) {
      if (!(res[i].raw[p] > 0))
        throw std::runtime_error(fmt::format("case {}: objective part {} is {} at the starting gains, so it cannot "
                                             "normalise the objective; give it weight 0", spec_.training[i].name,
                                             spec_.parts[p].name(), res[i].raw[p]));
      start_raw_[i * P + p] = res[i].raw[p];
    }
  }
}

double combine_parts(const Spec& spec, const std::vector<double>& weights, const std::vector<double>& raw,
                     const std::vector<double>& start, std::size_t cases) {
  const std::size_t P = spec.parts.size();
  double mean = 0, worst = -INFINITY;
  for (std::size_t i = 0; i < cases; ++i) {
    double j = 0;
    for (std::size_t p = 0; p < P; ++p) j += weights[p] * raw[i * P + p] / start[i * P + p];
    mean += j / static_cast<double>(cases);
    worst = std::max(worst, j);
  }
  return spec.aggregate == Aggregate::Mean ? mean : worst;
}

double Evaluator::combine(const std::vector<double>& raw) const {
  return combine_parts(spec_, weights, raw, start_raw_, spec_.training.size());
}

Evaluation Evaluator::finish(const std::vector<double>& z, std::vector<CaseResult>& cases, double wall) const {
  Evaluation ev;
  ev.z = z;
  ev.x = spec_.values_at(z);
  ev.wall = wall;
  ev.phase = phase;
  const std::size_t S = cases.size(), P = spec_.parts.size(), C = spec_.constraints.size();
  ev.raw.assign(S * P, NAN);
  ev.constraints.assign(C, -INFINITY);
  bool ok = true;
  for (std::size_t i = 0; i < S; ++i) {
    if (!cases[i].ok) {
      ok = false;
      if (ev.message.empty()) ev.message = cases[i].message;
      continue;
    }
    std::copy(cases[i].raw.begin(), cases[i].raw.end(), ev.raw.begin() + static_cast<long>(i * P));
    for (std::size_t k = 0; k < C; ++k) ev.constraints[k] = std::max(ev.constraints[k], cases[i].constraint[k]);
    ev.residuals.insert(ev.residuals.end(), cases[i].residuals.begin(), cases[i].residuals.end());
  }
  // Part bounds: the part over its start, on every case (the worst) or on their mean.
  for (std::size_t k = 0; k < C && ok; ++k) {
    const Constraint& c = spec_.constraints[k];
    if (c.kind != Constraint::Kind::Part) continue;
    double mean = 0, worst = -INFINITY;
    for (std::size_t i = 0; i < S; ++i) {
      const double r = ev.raw[i * P + c.part_index] / start_raw_[i * P + c.part_index];
      mean += r / static_cast<double>(S);
      worst = std::max(worst, r);
    }
    ev.constraints[k] = (c.every ? worst : mean) - c.max;
  }
  // Parameter conditions: max over components of rhs + margin - lhs (<= 0 when lhs > rhs + margin),
  // on the base scenario at x (failed evaluations keep their violation).
  for (std::size_t k = 0; k < C && ok; ++k) {
    const Constraint& c = spec_.constraints[k];
    if (c.kind != Constraint::Kind::Greater) continue;
    std::vector<double> l, r;
    try {
      l = spec_.values(c.lhs, ev.x);
      r = c.rhs_is_key ? spec_.values(c.rhs, ev.x) : std::vector<double>{c.rhs_value};
    } catch (const std::exception& e) {
      ok = false;
      ev.message = e.what();
      break;
    }
    if (l.empty() || r.empty()) {
      ok = false;
      ev.message = fmt::format("constraint {}: no value", c.name());
      break;
    }
    double worst = -INFINITY;
    for (std::size_t j = 0; j < std::max(l.size(), r.size()); ++j)
      worst = std::max(worst, r[std::min(j, r.size() - 1)] + c.margin - l[std::min(j, l.size() - 1)]);
    ev.constraints[k] = worst;
  }
  for (std::size_t i = 0; i < S && ok; ++i) {
    if (cases[i].suspect.empty()) continue;
    ev.status = EvalStatus::Suspect;
    if (ev.message.empty()) ev.message = cases[i].suspect;
  }
  if (!ok) {
    ev.status = EvalStatus::Failed;
    ev.objective = spec_.penalty;
    for (auto& c : ev.constraints) c = std::max(c, 1.0);
    if (residual_count_ > 0) ev.residuals.assign(residual_count_, std::sqrt(spec_.penalty / static_cast<double>(residual_count_)));
    else ev.residuals.clear();
    return ev;
  }
  ev.objective = combine(ev.raw);
  return ev;
}

std::vector<const Evaluation*> Evaluator::evaluate(const std::vector<std::vector<double>>& zs, bool want_residuals) {
  // The replayed prefix first (in order), then the rest computed together.
  std::vector<std::size_t> todo;
  const std::size_t first = history_.size();
  for (std::size_t k = 0; k < zs.size(); ++k) {
    const std::size_t idx = first + k;
    if (idx < replay_.size() && todo.empty()) {
      const Evaluation& r = replay_[idx];
      if (r.z != zs[k] || r.phase != phase || (want_residuals && r.residuals.empty() && r.status != EvalStatus::Failed))
        throw std::runtime_error(fmt::format(
            "cannot resume: evaluation {} of the record was at another point; the tuning file, its scenarios or "
            "settle have changed since it was written", idx + 1));
      history_.push_back(r);
      ++replayed_;
      if (want_residuals && residual_count_ == 0) residual_count_ = r.residuals.size();
      if (on_evaluation) on_evaluation();
      continue;
    }
    todo.push_back(k);
  }
  if (!todo.empty()) {
    if (solver::stop_requested()) throw Stop{fmt::format("interrupted by signal {}", solver::stop_requested())};
    const double budget = spec_.settings.max_wall;
    if (budget > 0 && wall_used() >= budget)
      throw Stop{fmt::format("max_wall reached ({:g} s of evaluations)", budget), true};
    const double t0 = solver::wall_clock_now();  // the clock a test may inject
    const std::size_t S = spec_.training.size();
    std::vector<std::vector<CaseResult>> res(todo.size(), std::vector<CaseResult>(S));
    parallel_for(todo.size() * S, threads_, [&](std::size_t j) {
      const std::size_t k = todo[j / S], i = j % S;
      const std::vector<double> x = spec_.values_at(zs[k]);
      std::vector<double> start(start_raw_.begin() + static_cast<long>(i * spec_.parts.size()),
                                start_raw_.begin() + static_cast<long>((i + 1) * spec_.parts.size()));
      res[j / S][i] = run_case(spec_, spec_.training[i], x, want_residuals, start, weights);
      // The mean over cases: each case's squares carry 1/S.
      for (double& r : res[j / S][i].residuals) r /= std::sqrt(static_cast<double>(S));
    });
    // An interrupted simulation is not an evaluation: nothing of the batch is recorded.
    if (solver::stop_requested()) throw Stop{fmt::format("interrupted by signal {}", solver::stop_requested())};
    const double wall = (solver::wall_clock_now() - t0) / static_cast<double>(todo.size());
    for (std::size_t j = 0; j < todo.size(); ++j) {
      Evaluation ev = finish(zs[todo[j]], res[j], wall);
      if (want_residuals && ev.status != EvalStatus::Failed) {
        if (residual_count_ == 0) residual_count_ = ev.residuals.size();
        if (ev.residuals.size() != residual_count_) {
          ev.status = EvalStatus::Failed;
          ev.message = fmt::format("{} residuals instead of {} (the output grid changed)", ev.residuals.size(), residual_count_);
          ev.objective = spec_.penalty;
          ev.residuals.assign(residual_count_, std::sqrt(spec_.penalty / static_cast<double>(residual_count_)));
        }
      }
      history_.push_back(std::move(ev));
      if (on_evaluation) on_evaluation();
    }
  }
  std::vector<const Evaluation*> out;
  for (std::size_t k = 0; k < zs.size(); ++k) out.push_back(&history_[first + k]);
  return out;
}

double Evaluator::wall_used() const {
  // This process's evaluations only: a resumed search gets the whole safety net again.
  double w = 0;
  for (std::size_t i = replayed_; i < history_.size(); ++i) w += history_[i].wall;
  return w;
}

const Evaluation* Evaluator::best_in(int phase) const {
  const Evaluation* b = nullptr;
  for (const auto& e : history_)
    if (e.phase == phase && e.feasible(1e-6) && (!b || e.objective < b->objective)) b = &e;
  return b;
}

const Evaluation* Evaluator::best(int from_phase) const {
  const Evaluation* b = nullptr;
  for (const auto& e : history_)
    if (e.phase >= from_phase && e.feasible(1e-6) && (!b || e.objective < b->objective)) b = &e;
  return b;
}

}  // namespace settle::tuning
