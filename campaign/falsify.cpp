// settle/campaign: falsification (falsify.hpp).
#include "campaign/falsify.hpp"

#include <nlopt.hpp>

#include <boost/math/distributions/normal.hpp>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "campaign/internal.hpp"
#include "data/h5base.hpp"
#include "data/run.hpp"
#include "solver/hybrid.hpp"
#include "tuning/evaluate.hpp"
#include "tuning/optimize.hpp"

namespace settle::campaign {
namespace {

void record(SearchTrace& t, const Row& row, double r, std::int8_t phase) {
  t.u.insert(t.u.end(), row.u.begin(), row.u.end());
  t.x.insert(t.x.end(), row.x.begin(), row.x.end());
  t.robustness.push_back(r);
  t.status.push_back(row.status);
  t.phase.push_back(phase);
  const std::size_t k = t.size() - 1;
  if (!std::isnan(r) && (t.worst == SearchTrace::kNone || r < t.robustness[t.worst])) t.worst = k;
  if (r < 0 && t.first_violation == SearchTrace::kNone) t.first_violation = k;
}

// The box of the search in the unit cube: [0, 1] for bounded inputs, mean +- 3 sd for a normal.
void unit_box(const Spec& spec, std::vector<double>* lo, std::vector<double>* hi) {
  const double tail = boost::math::cdf(boost::math::normal_distribution<double>(0, 1), -3.0);
  for (const auto& in : spec.inputs) {
    const bool normal = in.distribution == Distribution::Normal;
    lo->push_back(normal ? tail : 0.0);
    hi->push_back(normal ? 1 - tail : 1.0);
  }
}


}  // namespace

Falsification falsify(const Spec& spec, int threads, const std::function<void(const std::string&)>& progress) {
  if (!spec.falsify.present) throw data::InputError(spec.path + ": falsify: missing (the [falsify] table says which claim to falsify)");
  const Falsify& F = spec.falsify;
  const std::size_t d = spec.inputs.size(), c = F.claim;
  Falsification out;
  SearchTrace& s = out.search;
  s.d = d;
  s.method = tuning::to_string(F.algorithm) + std::string(F.polish ? std::string(" + ") + tuning::to_string(F.polish_algorithm) : "");
  std::vector<double> lo, hi;
  unit_box(spec, &lo, &hi);
  // The robustness as NLopt sees it: -inf (a run that failed) a large negative number, NaN (the
  // claim does not apply) a large positive one.
  // NLopt's C++ wrapper turns any other exception of the objective into NLOPT_FAILURE: a stop
  // is nlopt::forced_stop, with its reason kept here.
  std::string why;
  auto stop = [&](const char* reason) {
    why = reason;
    throw nlopt::forced_stop();
  };
  auto objective = [&](const std::vector<double>& u, std::int8_t phase) {
    if (s.size() >= F.budget) stop("the simulation budget");
    if (solver::stop_requested()) {
      out.interrupted = true;
      stop("interrupted");
    }
    std::vector<double> uu(u);
    for (std::size_t j = 0; j < d; ++j) uu[j] = std::clamp(uu[j], lo[j], hi[j]);
    const Row row = evaluate_at(spec, uu);
    if (row.interrupted) {
      out.interrupted = true;
      stop("interrupted");
    }
    const double r = row.robustness[c];
    record(s, row, r, phase);
    if (progress && s.size() % 10 == 0)
      progress(fmt::format("falsify: {}/{} simulations, worst robustness {:.6g}", s.size(), F.budget, s.robustness[s.worst]));
    if (F.stop_at_violation && r < 0) stop("a violation (stop_at_violation)");
    return std::isnan(r) ? 1e6 : std::max(r, -1e6);
  };
  nlopt::srand(spec.seed);
  const auto global_budget = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::round(static_cast<double>(F.budget) * (F.polish ? 1 - F.polish_share : 1.0))));
  std::vector<double> start(d);
  for (std::size_t j = 0; j < d; ++j) start[j] = 0.5 * (lo[j] + hi[j]);
  auto run_phase = [&](tuning::Algorithm a, std::size_t until, std::vector<double> x0, std::int8_t phase) {
    nlopt::opt opt(static_cast<nlopt::algorithm>(tuning::nlopt_algorithm(a)), static_cast<unsigned>(d));
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_maxeval(static_cast<int>(until - std::min(until, s.size())));
    if (phase == 1) {
      std::vector<double> step(d);
      for (std::size_t j = 0; j < d; ++j) step[j] = 0.05 * (hi[j] - lo[j]);
      opt.set_initial_step(step);
    }
    const std::size_t stop_at = until;
    std::function<double(const std::vector<double>&)> fn = [&](const std::vector<double>& u) {
      if (s.size() >= stop_at) stop(stop_at >= F.budget ? "the simulation budget" : "the global phase's share of the budget");
      return objective(u, phase);
    };
    opt.set_min_objective(
        [](unsigned n, const double* x, double*, void* data) {
          return (*static_cast<std::function<double(const std::vector<double>&)>*>(data))(std::vector<double>(x, x + n));
        },
        &fn);
    double best = 0;
    why.clear();
    try {
      const nlopt::result r = opt.optimize(x0, best);
      s.stop_reason = tuning::nlopt_result_text(static_cast<int>(r));
    } catch (const nlopt::forced_stop&) {
      s.stop_reason = why.empty() ? "forced stop" : why;
    } catch (const std::runtime_error& e) {
      s.stop_reason = std::string("NLopt: ") + e.what();
    }
  };
  run_phase(F.algorithm, global_budget, start, 0);
  const bool go_on = !out.interrupted && !(F.stop_at_violation && s.first_violation != SearchTrace::kNone);
  if (F.polish && go_on && s.worst != SearchTrace::kNone && s.size() < F.budget) {
    const std::vector<double> from(s.u.begin() + static_cast<std::ptrdiff_t>(s.worst * d),
                                   s.u.begin() + static_cast<std::ptrdiff_t>((s.worst + 1) * d));
    run_phase(F.polish_algorithm, F.budget, from, 1);
  }

  // Monte Carlo on the same budget (as many simulations as the search ran).
  SearchTrace& m = out.monte_carlo;
  m.d = d;
  m.method = "monte_carlo";
  Spec mc = spec;
  mc.sampler = Sampler::MonteCarlo;
  mc.samples = std::max<std::size_t>(1, s.size());
  const Design design(mc);
  std::vector<Row> rows(mc.samples);
  tuning::parallel_for(mc.samples, threads, [&](std::size_t i) { rows[i] = evaluate(mc, design, i); });
  for (const Row& row : rows) {
    if (row.interrupted) {
      out.interrupted = true;
      break;
    }
    record(m, row, row.robustness[c], 0);
  }
  m.stop_reason = out.interrupted ? "interrupted" : "the simulation budget";
  return out;
}

namespace {

using namespace data::h5;

class Writer : public CampaignWriter {
 public:
  explicit Writer(const std::string& path) : CampaignWriter(path, "falsify: ") {}
  void write(const std::string& tmp, const Spec& spec, const Falsification& f) {
    Handle file = create_file(tmp);
    const hid_t h = file.get();
    provenance(h, spec, "settle-falsification", "1");
    const std::pair<const char*, std::string> strings[] = {
        {"claim", spec.claims[spec.falsify.claim].name},
        {"claim_description", spec.claims[spec.falsify.claim].describe()},
        {"state", f.interrupted ? "interrupted" : "complete"},
    };
    for (const auto& [name, value] : strings) attr_string(h, name, value, "/");
    std::vector<std::string> names;
    for (const auto& in : spec.inputs) names.push_back(in.name());
    write_strings(h, "inputs", names, "/inputs", false);
    for (const auto* t : {&f.search, &f.monte_carlo}) {
      const std::string g = t == &f.search ? "search" : "monte_carlo";
      Handle grp = create_group(h, g.c_str(), "/" + g);
      attr_string(grp.get(), "method", t->method, "/" + g);
      attr_string(grp.get(), "stop_reason", t->stop_reason, "/" + g);
      attr_scalar<std::int64_t>(grp.get(), "worst", t->worst == SearchTrace::kNone ? -1 : static_cast<std::int64_t>(t->worst), "/" + g);
      attr_scalar<std::int64_t>(grp.get(), "first_violation",
                                t->first_violation == SearchTrace::kNone ? -1 : static_cast<std::int64_t>(t->first_violation), "/" + g);
      const std::size_t k = t->size();
      if (k > 0) {
        matrix(grp.get(), "u", {k, t->d}, t->u, "/" + g + "/u", "each simulation's point of the unit cube, in the order run");
        matrix(grp.get(), "x", {k, t->d}, t->x, "/" + g + "/x", "each simulation's input values, in the order of /inputs");
        matrix(grp.get(), "robustness", {k}, t->robustness, "/" + g + "/robustness", "the claim's robustness (< 0 violated)");
        write_vector(grp.get(), "status", t->status, "/" + g + "/status", k > 1);
        write_vector(grp.get(), "phase", t->phase, "/" + g + "/phase", k > 1);
      }
      close(grp, "H5Gclose /" + g);
    }
    finish_file(file);
  }
};

std::string inputs_at(const Spec& spec, const SearchTrace& t, std::size_t k) {
  std::string s;
  for (std::size_t j = 0; j < t.d; ++j) s += fmt::format("{}{} = {:.9g}", j ? ", " : "", spec.inputs[j].name(), t.x[k * t.d + j]);
  return s;
}

}  // namespace

void write_falsification(const std::string& path, const Spec& spec, const Falsification& f) {
  write_published(path, [&](const std::string& tmp) { Writer(path).write(tmp, spec, f); });
}

std::string counterexample_toml(const Spec& spec, const Falsification& f) {
  const SearchTrace& t = f.search.worst != SearchTrace::kNone &&
                                 (f.monte_carlo.worst == SearchTrace::kNone ||
                                  f.search.robustness[f.search.worst] <= f.monte_carlo.robustness[f.monte_carlo.worst])
                             ? f.search
                             : f.monte_carlo;
  if (t.worst == SearchTrace::kNone) throw std::runtime_error("falsify: no simulation to write a counterexample from");
  const std::vector<double> x(t.x.begin() + static_cast<std::ptrdiff_t>(t.worst * t.d),
                              t.x.begin() + static_cast<std::ptrdiff_t>((t.worst + 1) * t.d));
  const data::Scenario sc = spec.scenario(x);
  const Claim& c = spec.claims[spec.falsify.claim];
  std::string head = fmt::format("{} for claim \"{}\" ({}) of {}:\n", kCounterexampleMarker, c.name, c.describe(), spec.path);
  head += fmt::format("# robustness {:.9g} ({}), at simulation {} of the {} search, with\n", t.robustness[t.worst],
                      t.robustness[t.worst] < 0 ? "violated" : "not violated", t.worst + 1, t.method);
  head += "#   " + inputs_at(spec, t, t.worst) + "\n";
  head += fmt::format("# on the base scenario {} with the campaign's overrides. Run it with settle simulate or settle verify.\n\n", spec.base_path);
  return head + sc.resolved_toml;
}

std::string falsification_table(const Spec& spec, const Falsification& f) {
  const Claim& c = spec.claims[spec.falsify.claim];
  std::string o = fmt::format("falsify    claim {}: {}\n\n", c.name, c.describe());
  o += fmt::format("{:<26} {:>11} {:>16} {:>22}  {}\n", "search", "simulations", "worst robustness", "first violation (sim)", "stopped by");
  for (const auto* t : {&f.search, &f.monte_carlo}) {
    const std::string worst = t->worst == SearchTrace::kNone ? "-" : fmt::format("{:.6g}", t->robustness[t->worst]);
    const std::string first = t->first_violation == SearchTrace::kNone ? "none" : fmt::format("{}", t->first_violation + 1);
    o += fmt::format("{:<26} {:>11} {:>16} {:>22}  {}\n", t->method, t->size(), worst, first, t->stop_reason);
  }
  for (const auto* t : {&f.search, &f.monte_carlo})
    if (t->worst != SearchTrace::kNone) o += fmt::format("worst of {}: {}\n", t->method, inputs_at(spec, *t, t->worst));
  const bool both = f.search.worst != SearchTrace::kNone && f.monte_carlo.worst != SearchTrace::kNone;
  if (both) {
    const double a = f.search.robustness[f.search.worst], b = f.monte_carlo.robustness[f.monte_carlo.worst];
    o += a < b ? fmt::format("the search found a worse case than Monte Carlo on the same budget ({:.6g} < {:.6g})\n", a, b)
               : a == b ? "the search and Monte Carlo found equally bad cases\n"
                        : fmt::format("Monte Carlo found a worse case than the search on the same budget ({:.6g} < {:.6g})\n", b, a);
  }
  return o;
}

}  // namespace settle::campaign
