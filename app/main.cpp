// settle: command-line front end.
//
// Exit codes: 0 ok, 2 bad input (scenario, --set values, flags), 3 solver failure (the run
// did not reach t_final), 1 any other error (e.g. the output file cannot be written), 4 verify
// --strict found a failing check.
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <fmt/format.h>

#include <algorithm>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "data/process.hpp"
#include "app/reproduce_cmd.hpp"
#include "app/campaign_cmd.hpp"
#include "app/tune_cmd.hpp"
#include "app/verify_cmd.hpp"
#include "data/plugins.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"

namespace {

using settle::data::RunResult;

void print_summary(const RunResult& r) {
  const auto& sc = r.scenario;
  const auto& st = r.summary.stats;
  fmt::print("scenario   {} ({})\n", sc.name, sc.source_path);
  const bool approach = sc.model == settle::data::Model::ApproachLaw;
  fmt::print("{} {}   mode {}   method {}   rtol {:g}   atol {:g}\n",
             approach ? "model     " : "controller",
             approach ? "approach_law (s' = -rho1 s - rho2 Xi(s), eq 44)" : sc.controller.name(),
             settle::solver::to_string(sc.solver.mode), settle::solver::to_string(sc.solver.integrator()),
             sc.solver.rtol, sc.solver.atol);
  fmt::print("status     {}  (t = {:.9g} of {:g} s)\n", settle::solver::to_string(r.summary.status),
             r.summary.t_end, sc.solver.t_final);
  if (!r.summary.message.empty()) fmt::print("           {}\n", r.summary.message);
  // A run that reached t_final but cannot be trusted says so before any number.
  for (const auto& s : r.summary.suspicions)
    fmt::print("WARNING    suspect run: {} ({} time{}, first at t = {:.9g} s): {}\n", s.kind, s.count,
               s.count == 1 ? "" : "s", s.t_first, s.detail);
  if (r.summary.status == settle::solver::Status::WallLimit) {
    // Where the wall clock stopped the run depends on the machine: its numbers are no answer.
    fmt::print("\nmetrics    not printed: the wall clock stopped the run (undecided; the numbers would depend on the\n"
               "           machine's speed); solver.max_steps, solver.max_rhs_evals or solver.diverge_e1 stop it where\n"
               "           the inputs say\n");
  } else if (approach) {
    fmt::print("\nintegral of |s|  {:.9g} s   integral of u^2  {:.9g} 1/s   s(t_end) = {:.9g}\n",
               r.metrics.iae.at(0), r.metrics.isv_m.at(0),
               r.summary.x_end.empty() ? 0.0 : r.summary.x_end.front());
  } else {
    fmt::print("\nper joint                 ");
    for (std::size_t i = 0; i < r.metrics.iae.size(); ++i) fmt::print("{:>16}", fmt::format("joint {}", i + 1));
    fmt::print("\n");
    auto row = [&](const char* name, const std::vector<double>& v) {
      fmt::print("{:<26}", name);
      for (double x : v) {
        if (std::isfinite(x)) fmt::print("{:>16.9g}", x);
        else fmt::print("{:>16}", "n/a");  // a run that failed before its first step
      }
      fmt::print("\n");
    };
    row("IAE      [rad s]", r.metrics.iae);
    row("ITAE     [rad s^2]", r.metrics.itae);
    row("ISV tau_m [N^2 m^2 s]", r.metrics.isv_m);
    row("ISV tau_c [N^2 m^2 s]", r.metrics.isv_c);
    row("peak |tau_c| rows [N m]", r.metrics.peak_tau_c);  // over output rows and events
    row("time saturated [frac]", r.metrics.saturated_fraction);
  }
  std::size_t located = 0;
  for (const auto& e : r.events) located += e.located ? 1 : 0;
  fmt::print("\nevents     {} located, {} unlocated (branch changes without a located crossing)\n",
             located, r.events.size() - located);
  std::string kinds;
  for (const auto& [k, c] : st.events_by_kind) kinds += fmt::format("  {} {}", k, c);
  fmt::print("           by kind:{}\n", kinds.empty() ? " none" : kinds);
  fmt::print("solver     {} steps, {} rhs + {} jacobian-rhs evaluations, {} jacobians,\n"
             "           {} newton iterations, {} newton failures, {} error-test failures,\n"
             "           {} root evaluations, {} restarts, {} re-detections ignored, {} samples\n",
             st.steps, st.rhs_evals, st.rhs_evals_jac, st.jac_evals, st.newton_iters,
             st.newton_conv_fails, st.err_test_fails, st.root_evals, st.reinits,
             st.ignored_redetections, st.samples);
  if (st.sliding_entries > 0 || st.sliding_solves > 0 || st.arrivals > 0)
    fmt::print("sliding    {} entries onto a surface, {} weight solves, {} finite-time arrivals held{}\n", st.sliding_entries,
               st.sliding_solves, st.arrivals, st.side_cycles ? fmt::format(", {} side cycles at events", st.side_cycles) : "");
  fmt::print("wall time  {:.3f} s (integration {:.3f} s)\n", r.wall_seconds, st.wall_seconds);
}

// SIGINT / SIGTERM: the integrator stops at its next step, the run so far is kept (and
// written, marked incomplete), and settle exits 128 + signal.
extern "C" void on_stop_signal(int sig) { settle::solver::request_stop(sig); }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"settle: high-accuracy offline verification of finite-time sliding-mode controllers"};
  app.footer(
      "Exit codes: 0 ok, 1 other error (after the work, e.g. a write that fails), 2 bad input (before\n"
      "any work, an output path that cannot be written included), 3 the run stopped before its end,\n"
      "4 verify --strict found a failing check, 130 / 143 interrupted by SIGINT / SIGTERM (simulate\n"
      "keeps the run so far, written and marked incomplete; verify writes no report).");
  app.require_subcommand(1);

  auto* sim = app.add_subcommand("simulate", "Simulate a scenario, print its summary, optionally write HDF5");
  std::string scenario_path, out_path, mode, method;
  std::vector<std::string> sets;
  double rtol = 0, atol = 0, step = 0, output_rate = -1, t_final = 0;
  sim->add_option("SCENARIO", scenario_path, "scenario TOML file")->required();
  sim->add_option("-o,--output", out_path, "write the run to this HDF5 file");
  sim->add_option("--mode", mode, "continuous | sampled | rk4 | euler (overrides solver.mode)")
      ->check(CLI::IsMember({"continuous", "sampled", "rk4", "euler"}));
  std::vector<std::string> method_names;
  for (const auto& m : settle::solver::methods()) method_names.push_back(m.name);
  sim->add_option("--method", method,
                  fmt::format("{}: the integrator (overrides solver.method, or solver.hold_method in sampled-data mode)",
                              fmt::join(method_names, " | ")))
      ->check(CLI::IsMember(method_names));
  sim->add_option("--rtol", rtol, "relative tolerance (overrides solver.rtol)")->check(CLI::PositiveNumber);
  sim->add_option("--atol", atol, "absolute tolerance (overrides solver.atol)")->check(CLI::PositiveNumber);
  sim->add_option("--step", step, "sample period / fixed step [s] (overrides solver.step)")
      ->check(CLI::PositiveNumber);
  sim->add_option("--output-rate", output_rate, "uniform output rate [Hz], 0 = events only")
      ->check(CLI::NonNegativeNumber);
  sim->add_option("--t-final", t_final, "final time [s] (overrides solver.t_final)")
      ->check(CLI::PositiveNumber);
  std::vector<std::string> plugins;
  const std::string plugin_help =
      "allow this controller plugin library to be loaded (a scenario's controller.plugin); repeatable. "
      "Plugins in a directory of SETTLE_PLUGIN_PATH are allowed too (docs/plugins.md)";
  sim->add_option("--plugin", plugins, plugin_help)->check(CLI::ExistingFile)->allow_extra_args(false);
  sim->add_option("--set", sets,
                  "override any scenario key, value in TOML syntax: --set controller.a3=[20,20] "
                  "(the flags above win over a --set of the same key)");

  auto* ver = app.add_subcommand(
      "verify", "Check the design's claims on a scenario or a saved run; write report.json/.md/.html and figures");
  settle::app::VerifyArgs va;
  ver->add_option("INPUT", va.input, "scenario TOML file, or a run file written by settle simulate -o")->required();
  ver->add_option("--report-dir", va.report_dir, "directory for the reports and figures (default verify_<scenario name>)");
  ver->add_flag("--strict", va.strict, "exit 4 when any check fails");
  ver->add_option("--tol", va.tolerances, "a check tolerance, key=value (e.g. tracking.e1=0.005); keys in docs/verify.md");
  ver->add_option("--set", va.overrides, "override a scenario key, as for simulate (scenarios only)");
  // The --no-* flags set their own bool (a "!" flag of CLI11 shows its default, {false}, in
  // the help); the options' positive fields are set from them after the parse.
  bool no_figures = false, no_verify = false;
  ver->add_flag("--no-figures", no_figures, "do not render figures");
  ver->add_flag("-q,--quiet", va.quiet, "no progress lines");
  ver->add_option("--plugin", plugins, plugin_help + " (for a run file, only --plugin counts)")->check(CLI::ExistingFile)->allow_extra_args(false);

  auto* rep = app.add_subcommand(
      "reproduce", "Rerun the paper's experiments (Figures 3-16), verify every run, write figures, tables and index.html");
  settle::app::ReproduceArgs ra;
  rep->add_option("--out", ra.out, "output directory, replaced as a whole when the reproduction is complete (default reproduce)");
  rep->add_flag("--quick", ra.quick, "shortened variant for CI: arm experiments to t = 2 s, no per-run figures");
  rep->add_flag("--no-figures", no_figures, "do not render figures");
  rep->add_flag("-q,--quiet", ra.quiet, "no progress lines");
  rep->add_option("--fair", ra.fair, "include this ranking.csv of tools/fair_compare.sh (the fair comparison of the tuned controllers) as a table");

  auto* tun = app.add_subcommand(
      "tune", "Tune gains with NLopt or Ceres to minimise normalised IAE / ITAE / ISV; write tune.h5, STEM.best.toml, a summary and a convergence plot");
  settle::app::TuneArgs ta;
  tun->add_option("TUNING", ta.tuning, "tuning file (TOML; docs/tuning.md)")->required();
  tun->add_option("-o,--output", ta.out, "the tuning record (default tune.h5, or the --resume file); "
                                         "STEM.best.toml, STEM.summary.md and the plot go beside it");
  auto* tun_resume = tun->add_option("--resume", ta.resume,
                                     "continue an interrupted run from this record (default: the -o file; same tuning file)")
                         ->expected(0, 1);
  tun->add_option("--pareto", ta.pareto, "trace the IAE-ISV front: N weight points, warm-started, each with the budget")
      ->check(CLI::Range(1, 1000));
  tun->add_flag("--no-figures", no_figures, "do not render the plot");
  tun->add_flag("-q,--quiet", ta.quiet, "no progress lines");
  tun->add_option("--plugin", plugins, plugin_help)->check(CLI::ExistingFile)->allow_extra_args(false);

  auto* cam = app.add_subcommand(
      "campaign", "Sample a scenario's uncertain inputs, judge the claims on every sample with confidence bounds; write campaign.h5");
  settle::app::CampaignArgs ca;
  cam->add_option("CAMPAIGN", ca.campaign, "campaign file (TOML; docs/campaign.md)")->required();
  cam->add_option("-o,--output", ca.out, "the campaign file written (default campaign.h5)");
  cam->add_option("--threads", ca.threads, "worker threads (default: every core)")->check(CLI::Range(1, 1024));
  cam->add_option("--shard", ca.shard, "k/N: run only the samples i with i mod N = k (0 <= k < N), for job arrays; merge them after");
  cam->add_option("--max-samples", ca.max_samples, "run at most N samples now; the file is resumable (--resume) for the rest")
      ->check(CLI::Range(1L, 100000000L));
  auto* cam_resume = cam->add_option("--resume", ca.resume_from,
                                     "continue this campaign file (default: the -o file): run only the samples it does not hold; "
                                     "written to -o if given, else back to it")
                         ->expected(0, 1);
  cam->add_flag("-q,--quiet", ca.quiet, "no progress lines");
  cam->add_flag("--falsify", ca.falsify, "search the inputs' box for the worst case of the [falsify] claim (NLopt), against Monte Carlo "
                                         "on the same budget; write falsify.h5 (-o), STEM.counterexample.toml and its verify report");
  cam->add_flag("--no-verify", no_verify, "--falsify: do not verify the counterexample");
  cam->add_flag("--no-figures", no_figures, "do not render STEM.map / .ecdf / .hist (PNG and SVG) beside the file");
  cam->add_option("--plugin", plugins, plugin_help)->check(CLI::ExistingFile)->allow_extra_args(false);
  auto* mer = cam->add_subcommand("merge", "merge the shard files of one campaign into one (-o)");
  mer->fallthrough();  // -o and the others belong to campaign, wherever they stand
  mer->add_option("SHARDS", ca.inputs, "the shard files (campaign.h5 of each --shard)")->required()->check(CLI::ExistingFile);
  cam->require_subcommand(0, 1);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other input error, pointing to the help of the command at hand and
    // naming the nearest flag for a misspelled one.
    const CLI::App* at = &app;
    for (bool deeper = true; deeper;) {
      deeper = false;
      for (const CLI::App* s : at->get_subcommands())
        if (s->parsed()) { at = s; deeper = true; break; }
    }
    std::string hint;
    if (dynamic_cast<const CLI::ExtrasError*>(&e)) {
      std::vector<std::string> flags;
      for (const CLI::App* a = at; a; a = a->get_parent())
        for (const CLI::Option* o : a->get_options())
          for (const std::string& l : o->get_lnames()) flags.push_back("--" + l);
      for (int i = 1; i < argc && hint.empty(); ++i) {
        const std::string arg = argv[i];
        if (arg.rfind("--", 0) != 0) continue;
        const std::string name = arg.substr(0, arg.find('='));
        if (std::find(flags.begin(), flags.end(), name) != flags.end()) continue;
        if (const std::string s = settle::data::suggest_key(name, flags); !s.empty()) hint = fmt::format("; {}: {}", name, s);
      }
    }
    const std::string help = at == &app ? "settle --help" : fmt::format("settle {} --help", at->get_name());
    fmt::print(stderr, "settle: {}{} (see {})\n", e.what(), hint, help);
    return 2;
  }
  va.figures = ra.figures = ta.figures = ca.figures = !no_figures;
  ca.verify_counterexample = !no_verify;

  // --resume alone continues the output file, for tune as for campaign.
  ca.resume = cam_resume->count() > 0;
  if (tun_resume->count() > 0 && ta.resume.empty()) ta.resume = ta.out.empty() ? "tune.h5" : ta.out;

  // Loading a plugin runs its code: only the user's command line or environment allows it.
  settle::data::set_plugin_consent(settle::data::plugin_consent(plugins, true));
  if (*ver) {
    install_signal_handlers();
    return settle::app::run_verify(va);
  }
  if (*tun) {
    install_signal_handlers();
    return settle::app::run_tune(ta);
  }
  if (*cam) {
    ca.merge = static_cast<bool>(*mer);
    install_signal_handlers();
    return settle::app::run_campaign(ca);
  }
  if (*rep) {
    try {
      settle::data::shipped_dir();  // the scenarios and scripts it reads, found once, before any thread
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    install_signal_handlers();
    return settle::app::run_reproduce(ra);
  }
  if (*sim) {
    // Flags become overrides, so that one validator checks everything. They come after the
    // --set values, so a flag wins over a --set of the same key.
    std::vector<std::string> ov = sets;
    if (!mode.empty()) ov.push_back("solver.mode=\"" + mode + "\"");
    if (sim->count("--rtol")) ov.push_back(fmt::format("solver.rtol={:.17g}", rtol));
    if (sim->count("--atol")) ov.push_back(fmt::format("solver.atol={:.17g}", atol));
    if (sim->count("--step")) ov.push_back(fmt::format("solver.step={:.17g}", step));
    if (sim->count("--output-rate")) ov.push_back(fmt::format("solver.output_rate={:.17g}", output_rate));
    if (sim->count("--t-final")) ov.push_back(fmt::format("solver.t_final={:.17g}", t_final));
    settle::data::Scenario sc;
    try {
      sc = settle::data::load_scenario(scenario_path, ov);
      if (!method.empty()) {
        // --method names the integrator the run uses: in sampled-data mode the holds'.
        const bool sampled = sc.solver.mode == settle::solver::Mode::Sampled;
        ov.push_back(fmt::format("solver.{}=\"{}\"", sampled ? "hold_method" : "method", method));
        sc = settle::data::load_scenario(scenario_path, ov);
      }
    } catch (const settle::data::InputError& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 2;
    }
    // Check the output path before spending a run on it.
    if (!out_path.empty()) {
      if (const std::string why = settle::data::output_path_problem(out_path, scenario_path, "scenario", "settle-run"); !why.empty()) {
        fmt::print(stderr, "settle: -o {}: cannot write the run there ({})\n", out_path, why);
        return 2;
      }
    }
    RunResult run;
    install_signal_handlers();
    // With -o the rows stream into the run file as they come (memory does not grow with
    // t_final); the file is published only once it is complete.
    std::unique_ptr<settle::data::RunFileStream> stream;
    try {
      if (!out_path.empty()) stream = std::make_unique<settle::data::RunFileStream>(out_path);
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    try {
      run = settle::data::simulate(sc, {}, stream.get());
    } catch (const std::invalid_argument& e) {
      fmt::print(stderr, "settle: {}: {}\n", scenario_path, e.what());
      return 2;
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: simulation failed: {}\n", e.what());
      return 3;
    }
    print_summary(run);
    if (stream) {
      try {
        stream->finish(run);
        fmt::print("wrote      {}\n", out_path);
      } catch (const std::exception& e) {
        fmt::print(stderr, "settle: {}\n", e.what());
        return 1;
      }
    }
    if (const int sig = settle::solver::stop_requested(); sig > 0) {
      // Interrupted during the run (the file holds what was done) or while writing (the file
      // was completed first).
      fmt::print(stderr, "settle: {}\n", run.summary.status == settle::solver::Status::Interrupted
                                              ? run.summary.message
                                              : "interrupted by signal " + std::to_string(sig) +
                                                    " after the run completed");
      return 128 + sig;
    }
    if (!run.summary.ok()) {
      fmt::print(stderr, "settle: solver failure: {}\n", run.summary.message);
      return 3;
    }
    return 0;
  }
  return 0;
}
