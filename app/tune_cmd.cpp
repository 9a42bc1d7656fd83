// settle/app: `settle tune TUNING.toml [-o tune.h5] [--resume tune.h5] [--pareto N]`.
#include "app/tune_cmd.hpp"

#include <fmt/core.h>
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "data/process.hpp"
#include "data/run.hpp"
#include "solver/hybrid.hpp"
#include "tuning/history.hpp"
#include "tuning/optimize.hpp"

namespace settle::app {
namespace {

namespace fs = std::filesystem;
using namespace settle::tuning;

std::string duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) return fmt::format("{:.0f}s", s);
  if (s < 3600) return fmt::format("{:.0f}m{:02.0f}s", std::floor(s / 60), std::fmod(s, 60));
  return fmt::format("{:.0f}h{:02.0f}m", std::floor(s / 3600), std::floor(std::fmod(s, 3600) / 60));
}

// The output files beside tune.h5: STEM.best.toml, STEM.summary.md, STEM.convergence.png/.svg.
// How the files beside the record begin (and so how settle knows its own earlier ones).
constexpr const char* kBestMarker = "# Written by settle tune (";
constexpr const char* kSummaryMarker = "# settle tune: ";

std::string beside(const std::string& h5, const std::string& suffix) {
  fs::path p(h5);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

// The mean over cases of each raw part (NaN where a case failed).
std::vector<double> part_means(const std::vector<double>& raw, std::size_t cases, std::size_t parts) {
  std::vector<double> m(parts, 0.0);
  for (std::size_t i = 0; i < cases; ++i)
    for (std::size_t p = 0; p < parts; ++p) m[p] += raw[i * parts + p] / static_cast<double>(cases);
  return m;
}

// The mean over cases of each part divided by its value at the start on the same case (the
// normalised parts the objective combines; NaN where a case failed).
std::vector<double> normalised_means(const Spec& spec, const std::vector<double>& raw, const std::vector<double>& start,
                                     std::size_t cases) {
  const std::size_t P = spec.parts.size();
  std::vector<double> m(P, 0.0);
  for (std::size_t i = 0; i < cases; ++i)
    for (std::size_t p = 0; p < P; ++p) m[p] += raw[i * P + p] / start[i * P + p] / static_cast<double>(cases);
  return m;
}

// Objective of a set's raw parts normalised by the set's own start, at the file's weights.
double set_objective(const Spec& spec, const std::vector<double>& raw, const std::vector<double>& start,
                     std::size_t cases) {
  std::vector<double> w;
  for (const Part& p : spec.parts) w.push_back(p.weight);
  return combine_parts(spec, w, raw, start, cases);
}

// The held-out cases at the start and at the best point (simulated in parallel).
SetSummary validate(const Spec& spec, const std::vector<double>& best_x, int threads) {
  SetSummary s;
  const std::size_t V = spec.validation.size(), P = spec.parts.size();
  s.start.assign(V * P, NAN);
  s.best.assign(V * P, NAN);
  std::vector<CaseResult> res(2 * V);
  parallel_for(2 * V, threads, [&](std::size_t j) {
    res[j] = run_case(spec, spec.validation[j / 2], j % 2 ? best_x : spec.start(), false, {});
  });
  for (std::size_t i = 0; i < V; ++i) {
    s.cases.push_back(spec.validation[i].name);
    for (std::size_t k = 0; k < 2; ++k) {
      const CaseResult& r = res[2 * i + k];
      if (!r.ok) {
        s.failures += fmt::format("{}{} at the {}: {}", s.failures.empty() ? "" : "; ", spec.validation[i].name,
                                  k ? "best point" : "start", r.message);
        continue;
      }
      std::copy(r.raw.begin(), r.raw.end(), (k ? s.best : s.start).begin() + static_cast<long>(i * P));
    }
  }
  if (V) {
    s.start_objective = set_objective(spec, s.start, s.start, V);
    s.best_objective = set_objective(spec, s.best, s.start, V);
  }
  return s;
}

// How many evaluations were suspect runs (EvalStatus::Suspect), and the first of them.
std::pair<std::size_t, const Evaluation*> suspect_evaluations(const Evaluator& ev) {
  std::size_t n = 0;
  const Evaluation* first = nullptr;
  for (const auto& e : ev.history())
    if (e.status == EvalStatus::Suspect && ++n == 1) first = &e;
  return {n, first};
}

std::string summary_table(const Spec& spec, const Summary& sum, const Evaluation& best, std::size_t evaluations) {
  const std::size_t P = spec.parts.size();
  std::string out = fmt::format("{}{}\n\n", kSummaryMarker, spec.name);
  out += fmt::format("Best of {} evaluations ({}{}): objective {:.6g} against {:.6g} at the start ({} over the training "
                     "set; each part is normalised by its value at the start).\n\n",
                     evaluations, to_string(spec.settings.algorithm),
                     spec.settings.polish ? std::string(" + ") + to_string(spec.settings.polish_algorithm) : "",
                     best.objective, sum.training.start_objective, spec.aggregate == Aggregate::Mean ? "mean" : "worst case");
  out += "| parameter | start | best | bounds |\n|---|---|---|---|\n";
  for (std::size_t i = 0; i < spec.params.size(); ++i) {
    const Param& p = spec.params[i];
    out += fmt::format("| {} | {:.6g} | {:.6g} | [{:g}, {:g}] {} |\n", p.name(), p.start, best.x[i], p.lower, p.upper,
                       p.scale == Scale::Log ? "log" : "linear");
  }
  if (!sum.gates.empty()) {
    out += "\nGates (settle verify on the base scenario, best feasible evaluations first):\n\n| evaluation | objective |";
    for (const auto& g : spec.gates) out += " " + g.check + " |";
    out += " chosen |\n|---|---|";
    for (std::size_t k = 0; k <= spec.gates.size(); ++k) out += "---|";
    out += "\n";
    for (const auto& t : sum.gates) {
      out += fmt::format("| {} | {:.6g} |", t.index + 1, t.objective);
      for (const auto& st : t.statuses) out += " " + st + " |";
      out += t.passed ? " yes |\n" : " |\n";
    }
  }
  for (const auto* set : {&sum.training, &sum.validation}) {
    const std::size_t C = set->cases.size();
    if (C == 0) continue;
    out += fmt::format("\n{} set ({} case{}): means over the cases; \"normalised\" is the mean of best / start per case\n\n"
                       "| part | weight | start | best | normalised |\n|---|---|---|---|---|\n",
                       set == &sum.training ? "Training" : "Held-out", C, C == 1 ? "" : "s");
    const auto s0 = part_means(set->start, C, P), s1 = part_means(set->best, C, P);
    const auto nm = normalised_means(spec, set->best, set->start, C);
    for (std::size_t p = 0; p < P; ++p)
      out += fmt::format("| {} | {:g} | {:.6g} | {:.6g} | {:.4f} |\n", spec.parts[p].name(), spec.parts[p].weight, s0[p],
                         s1[p], nm[p]);
    out += fmt::format("| objective | | {:.6g} | {:.6g} | |\n", set->start_objective, set->best_objective);
    out += "\n| case | " ;
    for (std::size_t p = 0; p < P; ++p) out += fmt::format("{} start | {} best | ", spec.parts[p].name(), spec.parts[p].name());
    out += "\n|---|";
    for (std::size_t p = 0; p < 2 * P; ++p) out += "---|";
    out += "\n";
    for (std::size_t i = 0; i < C; ++i) {
      out += "| " + set->cases[i] + " | ";
      for (std::size_t p = 0; p < P; ++p)
        out += fmt::format("{:.6g} | {:.6g} | ", set->start[i * P + p], set->best[i * P + p]);
      out += "\n";
    }
    if (!set->failures.empty()) out += "\nFailed: " + set->failures + "\n";
  }
  return out;
}

std::string best_toml(const Spec& spec, const Evaluation& best, std::size_t index, double start_objective) {
  const data::Scenario sc = spec.scenario({"", {}}, best.x);  // tuning.set is part of the base
  std::string head = fmt::format(
      "{}{}) from {}: the base scenario {} (with tuning.set) and the tuned gains of evaluation {}\n"
      "# (objective {:.6g}; {:.6g} at the start). Run it with settle simulate or settle verify.\n",
      kBestMarker, data::kVersion, spec.path, spec.base_path, index + 1, best.objective, start_objective);
  for (const auto& o : spec.overrides(best.x)) head += "#   " + o + "\n";
  return head + "\n" + sc.resolved_toml;
}

}  // namespace

int tune_main(const TuneArgs& a) {
  Spec spec;
  try {
    spec = load_spec(a.tuning);
  } catch (const data::InputError& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 2;
  }
  if (a.pareto > 0 && (!spec.gates.empty() || spec.settings.polish)) {
    fmt::print(stderr, "settle: {}: --pareto runs the main algorithm only: remove {} (a front has no single best point "
                       "to verify or polish)\n", a.tuning, !spec.gates.empty() ? "the verify constraints" : "algorithm.polish");
    return 2;
  }
  const std::string out = !a.out.empty() ? a.out : !a.resume.empty() ? a.resume : "tune.h5";
  // The record to resume is read first: what is wrong with it is said as such.
  auto check_output = [&] {
    if (const std::string why = data::output_path_problem(out, a.tuning, "tuning", "settle-tune"); !why.empty()) {
      fmt::print(stderr, "settle: -o {}: cannot write the tuning record there ({})\n", out, why);
      return false;
    }
    for (const auto& [suffix, marker] : {std::pair{".best.toml", kBestMarker}, std::pair{".summary.md", kSummaryMarker}})
      if (const std::string why = data::beside_output_problem(beside(out, suffix), marker); !why.empty()) {
        fmt::print(stderr, "settle: -o {}: cannot write beside it ({})\n", out, why);
        return false;
      }
    return true;
  };
  if (a.resume.empty() && !check_output()) return 2;
  std::vector<Evaluation> replay;
  Record rec;
  if (!a.resume.empty()) {
    std::error_code ec;
    if (!std::filesystem::exists(a.resume, ec)) {
      fmt::print(stderr, "settle: --resume {}: no such file: there is nothing to resume (run the tuning without --resume to "
                         "start it)\n", a.resume);
      return 2;
    }
    try {
      rec = read_record(a.resume);
    } catch (const data::InputError& e) {
      fmt::print(stderr, "settle: --resume {}\n", e.what());
      return 2;
    }
    if (rec.tuning_text != spec.text) {
      fmt::print(stderr, "settle: --resume {}: it was written by another tuning file (or {} changed since)\n",
                 a.resume, a.tuning);
      return 2;
    }
    replay = rec.evaluations;
    if (!check_output()) return 2;
  }

  Evaluator ev(spec, replay);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    ev.measure_start();
  } catch (const Stop& s) {
    fmt::print(stderr, "settle: {} while simulating the start; nothing written\n", s.reason);
    return 128 + solver::stop_requested();
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}: {}\n", a.tuning, e.what());
    return 3;
  }
  if (!a.resume.empty() && rec.start_raw != ev.start_raw()) {
    fmt::print(stderr, "settle: --resume {}: the starting simulations differ from the record (a scenario file or "
                       "settle changed)\n", a.resume);
    return 2;
  }

  // Progress: a live line on a terminal, a plain line every 10 s otherwise; a checkpoint of
  // tune.h5 at most every 5 s.
  const bool tty = !a.quiet && ::isatty(fileno(stderr));
  const int budget = a.pareto > 0 ? a.pareto * spec.settings.max_evaluations : spec.settings.max_evaluations;
  // No checkpoint while the record is being replayed: the file being resumed is not
  // overwritten by a shorter one.
  auto last_print = t0, last_save = std::chrono::steady_clock::now();
  RunOutcome partial;
  std::string checkpoint_error;
  ev.on_evaluation = [&] {
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    if (ev.history().size() > replay.size() && std::chrono::duration<double>(now - last_save).count() >= 5.0) {
      last_save = now;
      try {
        write_record(out, spec, ev, partial, "running", {});
      } catch (const std::exception& e) {
        checkpoint_error = e.what();
      }
    }
    if (a.quiet) return;
    const bool plain_due = std::chrono::duration<double>(now - last_print).count() >= 10.0;
    if (!tty && !plain_due) return;
    last_print = now;
    const std::size_t done = ev.history().size();
    const std::size_t fresh = done - ev.replayed();
    const double per = fresh ? elapsed / static_cast<double>(fresh) : NAN;
    std::string parts;
    const Evaluation* b = ev.phase >= 2 ? ev.best_in(ev.phase) : ev.best();  // a Pareto point, or main + polish
    if (b) {
      const auto r = normalised_means(spec, b->raw, ev.start_raw(), spec.training.size());
      for (std::size_t p = 0; p < spec.parts.size(); ++p) parts += fmt::format(" {} {:.4g}", spec.parts[p].name(), r[p]);
    }
    const std::string line = fmt::format(
        "tune: {}/{} evaluations{}  best {}{}  elapsed {}  remaining ~{}", done, budget,
        ev.replayed() ? fmt::format(" ({} replayed)", ev.replayed()) : "", b ? fmt::format("{:.6g}", b->objective) : "-",
        parts.empty() ? "" : " (" + parts.substr(1) + ")", duration(elapsed),
        duration(per * static_cast<double>(budget > static_cast<int>(done) ? budget - static_cast<int>(done) : 0)));
    if (tty) fmt::print(stderr, "\r{:<110}", line);
    else fmt::print(stderr, "{}\n", line);
    std::fflush(stderr);
  };

  RunOutcome outcome;
  try {
    outcome = run_tuning(spec, ev, a.pareto);
  } catch (const std::exception& e) {
    if (tty) fmt::print(stderr, "\n");
    fmt::print(stderr, "settle: {}\n", e.what());
    return 1;
  }
  if (tty) fmt::print(stderr, "\n");
  if (!checkpoint_error.empty()) fmt::print(stderr, "settle: warning: a checkpoint failed: {}\n", checkpoint_error);

  // Evaluations the wall clock stopped failed where the machine was slow: say so, since which
  // ones did (and so the search's path) depends on the machine.
  std::size_t walled = 0;
  for (const auto& e : ev.history())
    walled += e.status == EvalStatus::Failed && e.message.find(solver::to_string(solver::Status::WallLimit)) != std::string::npos;
  if (walled > 0)
    fmt::print(stderr, "settle: warning: {} evaluation{} stopped by the wall clock (solver.max_wall_seconds) and penalised as "
                       "failed: which ones depends on the machine, and so may the result; a step budget (solver.max_steps) "
                       "stops them the same way everywhere\n", walled, walled == 1 ? " was" : "s were");
  const int sig = solver::stop_requested();
  if (outcome.stopped && sig > 0) {
    try {
      write_record(out, spec, ev, outcome, "interrupted", {});
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    fmt::print(stderr, "settle: {} after {} evaluations; wrote {}: continue with: settle tune {} --resume {}\n",
               outcome.stop_reason, ev.history().size(), out, a.tuning, out);
    return 128 + sig;
  }
  if (outcome.wall_stopped) {
    // Where a wall budget ends depends on the machine: the best so far is no answer. The
    // record is kept, and a resume (with a larger max_wall, or none) finishes the search.
    try {
      write_record(out, spec, ev, outcome, "stopped", {});
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    fmt::print(stderr, "settle: {} after {} evaluations: the search is unfinished, so no best point is reported (it would "
                       "depend on the machine's speed); wrote {}: continue with: settle tune {} --resume {}\n",
               outcome.stop_reason, ev.history().size(), out, a.tuning, out);
    return 3;
  }
  const std::string status = outcome.stopped ? "stopped" : "complete";

  if (a.pareto > 0) {
    try {
      write_record(out, spec, ev, outcome, status, {});
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    fmt::print("settle tune --pareto: {} points, {} evaluations\n\n  lambda (ISV share)   ", outcome.phases.size(),
               ev.history().size());
    for (const Part& p : spec.parts) fmt::print("{:>12}", p.name() + "/start");
    fmt::print("\n");
    for (const auto& ph : outcome.phases) {
      const Evaluation* b = ev.best_in(ph.phase);
      fmt::print("  {:<21.4f}", ph.lambda.empty() ? NAN : ph.lambda[0]);
      if (b) {
        const auto m = normalised_means(spec, b->raw, ev.start_raw(), spec.training.size());
        for (std::size_t p = 0; p < spec.parts.size(); ++p) fmt::print("{:>12.5f}", m[p]);
      } else {
        fmt::print("  no feasible point");
      }
      fmt::print("\n");
    }
  } else {
    Summary sum;
    const Evaluation* b = nullptr;
    try {
      b = select_best(spec, ev, &sum.gates, [&](const std::string& line) {
        if (!a.quiet) fmt::print(stderr, "tune: {}\n", line);
      });
    } catch (const Stop& s) {
      write_record(out, spec, ev, outcome, "interrupted", {});
      fmt::print(stderr, "settle: {} while verifying the candidates; wrote {}\n", s.reason, out);
      return 128 + solver::stop_requested();
    }
    for (const auto& t : sum.gates) {
      std::string st;
      for (std::size_t k = 0; k < t.statuses.size(); ++k) st += fmt::format(" {} {}", spec.gates[k].check, t.statuses[k]);
      fmt::print("gate: evaluation {} (objective {:.6g}):{}{}\n", t.index + 1, t.objective, st, t.passed ? " -> chosen" : "");
    }
    if (!b) {
      std::string wrote = "wrote " + out;
      try {
        Summary none;
        none.gates = sum.gates;
        write_record(out, spec, ev, outcome, status, none);
      } catch (const std::exception& e) {
        wrote = std::string("the record could not be written: ") + e.what();
      }
      const std::size_t suspect = suspect_evaluations(ev).first;
      fmt::print(stderr, "settle: no evaluation met every constraint{} ({} evaluations{}); {}, no best scenario\n",
                 sum.gates.empty() ? "" : fmt::format(" and gate ({} candidates verified)", sum.gates.size()),
                 ev.history().size(),
                 suspect ? fmt::format(", {} of them suspect runs, which are never chosen", suspect) : "", wrote);
      return 1;
    }
    const Evaluation best = *b;
    const std::size_t index = static_cast<std::size_t>(b - ev.history().data());
    sum.present = true;
    sum.best = b;
    for (const auto& c : spec.training) sum.training.cases.push_back(c.name);
    sum.training.start = ev.start_raw();
    sum.training.best = best.raw;
    sum.training.start_objective = set_objective(spec, ev.start_raw(), ev.start_raw(), spec.training.size());
    sum.training.best_objective = best.objective;
    sum.validation = validate(spec, best.x, ev.threads());
    if (solver::stop_requested()) {
      write_record(out, spec, ev, outcome, "interrupted", {});
      fmt::print(stderr, "settle: interrupted while validating; wrote {}\n", out);
      return 128 + solver::stop_requested();
    }
    const std::string md = summary_table(spec, sum, best, ev.history().size());
    try {
      write_record(out, spec, ev, outcome, status, sum);
      data::write_file_atomic(beside(out, ".best.toml"), best_toml(spec, best, index, sum.training.start_objective));
      data::write_file_atomic(beside(out, ".summary.md"), md);
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    fmt::print("{}\n", md);
    for (const auto& ph : outcome.phases)
      fmt::print("phase {} {}: {} evaluations, {}\n", ph.phase, ph.algorithm, ph.evaluations, ph.termination);
    if (outcome.stopped) fmt::print("stopped: {}\n", outcome.stop_reason);
    if (const auto [suspect, first] = suspect_evaluations(ev); suspect > 0)
      fmt::print("warning: {} suspect evaluation{} (recorded, never chosen as the best); first: {}\n", suspect,
                 suspect == 1 ? "" : "s", first->message);
    fmt::print("wrote {}\nwrote {}\nwrote {}\n", out, beside(out, ".best.toml"), beside(out, ".summary.md"));
  }
  if (a.figures) {
    std::string error;
    const auto figures = tuning::plot_record(out, beside(out, a.pareto > 0 ? ".pareto" : ".convergence"), &error);
    if (!error.empty()) fmt::print(stderr, "settle: warning: no figure ({})\n", error);
    for (const auto& f : figures) fmt::print("wrote {} (and .svg)\n", f);
  }
  return 0;
}

int run_tune(const TuneArgs& a) {
  try {
    return tune_main(a);
  } catch (const data::InputError& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    // Anything else (a verification or a write that failed): one line, never a crash.
    fmt::print(stderr, "settle: tune: {}\n", e.what());
    return 1;
  }
}

}  // namespace settle::app
