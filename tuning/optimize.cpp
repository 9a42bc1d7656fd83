// settle/tuning: NLopt and Ceres drivers (optimize.hpp).
#include "tuning/optimize.hpp"

#include <ceres/ceres.h>
#include <glog/logging.h>
#include <fmt/core.h>
#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <optional>

#include "solver/hybrid.hpp"
#include "verify/verify.hpp"

namespace settle::tuning {
namespace {

nlopt::algorithm nlopt_of(Algorithm a) {
  switch (a) {
    case Algorithm::LnBobyqa: return nlopt::LN_BOBYQA;
    case Algorithm::LnSbplx: return nlopt::LN_SBPLX;
    case Algorithm::LnCobyla: return nlopt::LN_COBYLA;
    case Algorithm::GnIsres: return nlopt::GN_ISRES;
    case Algorithm::GnCrs2Lm: return nlopt::GN_CRS2_LM;
    case Algorithm::GnDirectL: return nlopt::GN_DIRECT_L;
    default: break;
  }
  throw std::logic_error("not an NLopt algorithm");
}

std::string nlopt_reason(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS: return "NLOPT_SUCCESS";
    case nlopt::STOPVAL_REACHED: return "NLOPT_STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "NLOPT_FTOL_REACHED (ftol_rel)";
    case nlopt::XTOL_REACHED: return "NLOPT_XTOL_REACHED (xtol_rel)";
    case nlopt::MAXEVAL_REACHED: return "NLOPT_MAXEVAL_REACHED (max_evaluations)";
    case nlopt::MAXTIME_REACHED: return "NLOPT_MAXTIME_REACHED";
    case nlopt::FAILURE: return "NLOPT_FAILURE";
    case nlopt::INVALID_ARGS: return "NLOPT_INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY: return "NLOPT_OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED: return "NLOPT_ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "NLOPT_FORCED_STOP";
    default: return fmt::format("NLopt result {}", static_cast<int>(r));
  }
}

}  // namespace

int nlopt_algorithm(Algorithm a) { return static_cast<int>(nlopt_of(a)); }
std::string nlopt_result_text(int result) { return nlopt_reason(static_cast<nlopt::result>(result)); }

namespace {

// One point, evaluated once: NLopt calls the objective and then each constraint at the same
// point, and the constraints reuse the objective's evaluation.
// It also holds the phase to its budget: some algorithms (GN_CRS2_LM) overrun maxeval.
struct BudgetReached {};

class PointCache {
 public:
  PointCache(Evaluator& ev, std::size_t end) : ev_(ev), end_(end) {}
  const Evaluation& at(const double* z, std::size_t n) {
    std::vector<double> v(z, z + n);
    if (!last_ || last_->z != v) {
      if (ev_.history().size() >= end_) throw BudgetReached{};
      last_ = ev_.evaluate(v);
    }
    return *last_;
  }

 private:
  Evaluator& ev_;
  std::size_t end_;
  std::optional<Evaluation> last_;
};

struct NloptContext {
  PointCache* cache;
  std::size_t n;
  std::size_t constraint = 0;
  std::exception_ptr* error;
};

double nlopt_objective(unsigned n, const double* z, double*, void* data) {
  auto* c = static_cast<NloptContext*>(data);
  try {
    return c->cache->at(z, n).objective;
  } catch (...) {
    if (!*c->error) *c->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

double nlopt_constraint(unsigned n, const double* z, double*, void* data) {
  auto* c = static_cast<NloptContext*>(data);
  try {
    return c->cache->at(z, n).constraints.at(c->constraint);
  } catch (...) {
    if (!*c->error) *c->error = std::current_exception();
    throw nlopt::forced_stop();
  }
}

std::string run_nlopt(const Spec& spec, Evaluator& ev, Algorithm alg, std::vector<double>& z, int budget) {
  const std::size_t n = z.size();
  const Settings& st = spec.settings;
  nlopt::opt opt(nlopt_of(alg), static_cast<unsigned>(n));
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  PointCache cache(ev, ev.history().size() + static_cast<std::size_t>(budget));
  std::exception_ptr error;
  NloptContext objective{&cache, n, 0, &error};
  std::vector<NloptContext> cons;
  for (std::size_t k = 0; k < spec.constraints.size(); ++k) cons.push_back({&cache, n, k, &error});
  opt.set_min_objective(nlopt_objective, &objective);
  for (auto& c : cons) opt.add_inequality_constraint(nlopt_constraint, &c, 1e-8);
  opt.set_maxeval(budget);
  // z is unit-scaled: the tolerances are absolute as well as relative on it.
  opt.set_xtol_rel(st.xtol_rel);
  opt.set_xtol_abs(std::vector<double>(n, st.xtol_rel));
  opt.set_ftol_rel(st.ftol_rel);
  if (!is_global(alg)) opt.set_initial_step(std::vector<double>(n, st.initial_step));
  if (st.population > 0 && (alg == Algorithm::GnIsres || alg == Algorithm::GnCrs2Lm))
    opt.set_population(static_cast<unsigned>(st.population));
  nlopt::srand(st.seed);
  double f = 0;
  nlopt::result r = nlopt::FAILURE;
  try {
    r = opt.optimize(z, f);
  } catch (const nlopt::forced_stop&) {
    if (error) {
      try {
        std::rethrow_exception(error);
      } catch (const BudgetReached&) {
        return nlopt_reason(nlopt::MAXEVAL_REACHED);
      }
    }
    throw;
  } catch (const nlopt::roundoff_limited&) {
    r = nlopt::ROUNDOFF_LIMITED;
  } catch (const std::exception& e) {
    if (error) std::rethrow_exception(error);
    return fmt::format("NLopt stopped: {}", e.what());
  }
  if (error) std::rethrow_exception(error);
  return nlopt_reason(r);
}

// The least-squares form: residuals at z, and a central-difference Jacobian (one-sided at a
// bound) whose 2n points are evaluated as one parallel batch.
class LeastSquares final : public ceres::CostFunction {
 public:
  LeastSquares(Evaluator& ev, const Evaluation& first, double h, int budget, std::optional<Stop>* stop,
               std::exception_ptr* error)
      : ev_(ev), n_(first.z.size()), h_(h), budget_(budget), stop_(stop), error_(error), last_(first) {
    const std::size_t m = first.residuals.size();
    set_num_residuals(static_cast<int>(m));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(n_));
  }

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    if (*stop_ || *error_) return false;
    const std::vector<double> z(p[0], p[0] + n_);
    const bool jac = J && J[0];
    std::vector<std::vector<double>> pts = {z};
    std::vector<double> lo(n_), hi(n_);
    if (jac)
      for (std::size_t j = 0; j < n_; ++j) {
        std::vector<double> a = z, b = z;
        a[j] = std::min(1.0, z[j] + h_);
        b[j] = std::max(0.0, z[j] - h_);
        hi[j] = a[j];
        lo[j] = b[j];
        pts.push_back(a);
        pts.push_back(b);
      }
    // The centre point is reused when Ceres asked for it just before (its trial step).
    const bool have_centre = last_ && last_->z == z;
    if (have_centre) pts.erase(pts.begin());
    if (static_cast<int>(ev_.history().size() + pts.size()) > budget_) {
      *stop_ = Stop{"max_evaluations reached"};
      return false;
    }
    std::vector<Evaluation> got;
    try {
      for (const Evaluation* e : ev_.evaluate(pts, true)) got.push_back(*e);
    } catch (const Stop& s) {
      *stop_ = s;
      return false;
    } catch (...) {
      *error_ = std::current_exception();
      return false;
    }
    if (have_centre) got.insert(got.begin(), *last_);
    last_ = got[0];
    const auto& centre = got[0].residuals;
    const std::size_t m = static_cast<std::size_t>(num_residuals());
    if (centre.size() != m) return false;
    std::copy(centre.begin(), centre.end(), r);
    if (jac)
      for (std::size_t j = 0; j < n_; ++j) {
        const auto& a = got[1 + 2 * j].residuals;
        const auto& b = got[2 + 2 * j].residuals;
        const double d = hi[j] - lo[j];
        for (std::size_t i = 0; i < m; ++i) J[0][i * n_ + j] = (a[i] - b[i]) / d;
      }
    return true;
  }

 private:
  Evaluator& ev_;
  std::size_t n_;
  double h_;
  int budget_;
  std::optional<Stop>* stop_;
  std::exception_ptr* error_;
  mutable std::optional<Evaluation> last_;
};

class StopCallback final : public ceres::IterationCallback {
 public:
  StopCallback(std::optional<Stop>* stop, std::exception_ptr* error) : stop_(stop), error_(error) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return *stop_ || *error_ ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  std::optional<Stop>* stop_;
  std::exception_ptr* error_;
};

std::string run_ceres(const Spec& spec, Evaluator& ev, Algorithm alg, std::vector<double>& z, int budget) {
  const std::size_t n = z.size();
  const Evaluation first = ev.evaluate(z, true);
  if (first.status == EvalStatus::Failed || first.residuals.empty())
    throw std::runtime_error("the least-squares form failed at the starting gains: " + first.message);
  std::optional<Stop> stop;
  std::exception_ptr error;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddResidualBlock(new LeastSquares(ev, first, spec.settings.ceres_step, budget, &stop, &error), nullptr, z.data());
  for (std::size_t j = 0; j < n; ++j) {
    problem.SetParameterLowerBound(z.data(), static_cast<int>(j), 0.0);
    problem.SetParameterUpperBound(z.data(), static_cast<int>(j), 1.0);
  }
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = alg == Algorithm::CeresLm ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = spec.settings.ceres_iterations;
  o.function_tolerance = spec.settings.ftol_rel;
  o.parameter_tolerance = spec.settings.xtol_rel;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  // Ceres reports a failed evaluation (our stop, the budget) through glog on stderr; settle
  // says why itself.
  FLAGS_minloglevel = google::GLOG_FATAL;
  StopCallback cb(&stop, &error);
  o.callbacks.push_back(&cb);
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  if (error) std::rethrow_exception(error);
  if (stop && stop->reason != "max_evaluations reached") throw *stop;
  if (stop) return "max_evaluations reached (Ceres stopped by the budget)";
  return fmt::format("Ceres {}: {}", ceres::TerminationTypeToString(summary.termination_type), summary.message);
}

std::string run_phase(const Spec& spec, Evaluator& ev, Algorithm alg, std::vector<double>& z, int budget) {
  if (budget <= 0) return "no evaluations left in the budget";
  return is_ceres(alg) ? run_ceres(spec, ev, alg, z, budget) : run_nlopt(spec, ev, alg, z, budget);
}

std::vector<double> start_z(const Spec& spec) {
  std::vector<double> z;
  for (const auto& p : spec.params) z.push_back(to_unit(p, p.start));
  return z;
}

}  // namespace

const Evaluation* select_best(const Spec& spec, const Evaluator& ev, std::vector<GateTrial>* trials,
                              const std::function<void(const std::string&)>& progress) {
  if (spec.gates.empty()) return ev.best();
  const auto& h = ev.history();
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i].feasible(1e-6)) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return h[a].objective < h[b].objective; });
  int limit = 0;
  for (const Gate& g : spec.gates) limit = std::max(limit, g.candidates);
  std::vector<std::vector<double>> seen;
  for (std::size_t i : order) {
    if (static_cast<int>(seen.size()) >= limit) break;
    if (std::find(seen.begin(), seen.end(), h[i].x) != seen.end()) continue;
    seen.push_back(h[i].x);
    verify::Input in;
    in.kind = verify::Input::Kind::Scenario;
    in.path = spec.base_path;
    in.scenario = spec.scenario({"", {}}, h[i].x);
    if (progress) progress(fmt::format("verifying evaluation {} (objective {:.6g})", i + 1, h[i].objective));
    const verify::Report rep = verify::verify(in, verify::Tolerances());
    if (rep.interrupted || solver::stop_requested()) throw Stop{fmt::format("interrupted by signal {}", solver::stop_requested())};
    GateTrial t;
    t.index = i;
    t.objective = h[i].objective;
    t.passed = true;
    for (const Gate& g : spec.gates) {
      std::string status = "n/a", why = "the check is not in the report";
      for (const auto& c : rep.checks)
        if (c.id == g.check) {
          status = verify::to_string(c.status);
          why = c.explanation;
        }
      t.statuses.push_back(status);
      t.explanations.push_back(why);
      t.passed = t.passed && (status == "pass" || (g.allow_warn && status == "warn"));
    }
    trials->push_back(t);
    if (t.passed) return &h[i];
  }
  return nullptr;
}

std::vector<double> pareto_weights(const Spec& spec, double lambda) {
  std::vector<double> w;
  for (const Part& p : spec.parts) w.push_back(p.weight * (p.metric == "isv" ? lambda : 1.0 - lambda));
  return w;
}

RunOutcome run_tuning(const Spec& spec, Evaluator& ev, int pareto_points) {
  RunOutcome out;
  const Settings& st = spec.settings;
  auto phase = [&](int id, Algorithm alg, std::vector<double> z, int budget, std::vector<double> lambda) {
    ev.phase = id;
    PhaseResult pr;
    pr.phase = id;
    pr.algorithm = to_string(alg);
    pr.lambda = std::move(lambda);
    const std::size_t before = ev.history().size();
    // The budget of a phase counts from its first evaluation (Ceres counts the history).
    const int cap = static_cast<int>(before) + budget;
    try {
      pr.termination = is_ceres(alg) ? run_phase(spec, ev, alg, z, cap) : run_phase(spec, ev, alg, z, budget);
    } catch (const Stop& s) {
      out.stopped = true;
      out.wall_stopped = s.wall;
      out.stop_reason = s.reason;
      pr.termination = "stopped: " + s.reason;
    }
    pr.evaluations = ev.history().size() - before;
    out.phases.push_back(pr);
    return !out.stopped;
  };
  if (pareto_points > 0) {
    std::vector<double> z = start_z(spec);
    for (int k = 1; k <= pareto_points; ++k) {
      const double lambda = static_cast<double>(k) / (pareto_points + 1);
      ev.weights = pareto_weights(spec, lambda);
      if (!phase(k + 1, st.algorithm, z, st.max_evaluations, {lambda})) break;
      if (const Evaluation* b = ev.best_in(k + 1)) z = b->z;  // warm start of the next point
    }
    ev.weights.clear();
    for (const Part& p : spec.parts) ev.weights.push_back(p.weight);
    return out;
  }
  const int main_budget = st.max_evaluations - (st.polish ? st.polish_evaluations : 0);
  if (!phase(0, st.algorithm, start_z(spec), main_budget, {})) return out;
  if (st.polish) {
    const Evaluation* b = ev.best(0);
    phase(1, st.polish_algorithm, b ? b->z : start_z(spec), st.polish_evaluations, {});
  }
  return out;
}

}  // namespace settle::tuning
