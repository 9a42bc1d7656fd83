// settle verify: run every check on a scenario or a saved run, write the reports and figures.
#include "app/verify_cmd.hpp"

#include <fmt/format.h>

#include "data/run.hpp"
#include "solver/hybrid.hpp"
#include "verify/verify.hpp"

namespace settle::app {

int run_verify(const VerifyArgs& a, verify::Report* keep) {
  verify::Tolerances tol;
  verify::Input input;
  try {
    for (const auto& kv : a.tolerances) tol.set(kv);
    input = verify::load_input(a.input, a.overrides);
  } catch (const data::InputError& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 2;
  }
  const std::string dir = a.report_dir.empty() ? "verify_" + input.scenario.name : a.report_dir;
  if (const std::string why = verify::prepare_report_dir(dir); !why.empty()) {
    fmt::print(stderr, "settle: --report-dir {}: {}\n", dir, why);
    return 2;
  }
  verify::Report report;
  try {
    report = verify::verify(input, tol, [&](const std::string& s) {
      if (!a.quiet) fmt::print(stderr, "{}\n", s);
    });
  } catch (const data::InputError& e) {  // a saved run that does not match its scenario
    fmt::print(stderr, "settle: {}\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "settle: {}: {}\n", a.input, e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: verification failed: {}\n", e.what());
    return 3;
  }
  if (report.interrupted) {
    const int sig = solver::stop_requested();
    fmt::print(stderr, "settle: interrupted by signal {} during verification; no report written\n", sig);
    return 128 + (sig > 0 ? sig : 2);
  }
  // A signal after the runs: still write nothing (docs/verify.md).
  auto interrupted = [&]() -> int {
    const int sig = solver::stop_requested();
    if (sig > 0) fmt::print(stderr, "settle: interrupted by signal {} during verification; no report written\n", sig);
    return sig > 0 ? 128 + sig : 0;
  };
  if (const int rc = interrupted()) return rc;
  std::string run_file;
  try {
    run_file = verify::write_run(input, report, dir);
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 1;
  }
  // The figures (rendered by Python from the run file) and the report files.
  auto finish = [a, dir, run_file, scenario = input.kind == verify::Input::Kind::Scenario,
                 interrupted](const verify::Report& report) -> int {
    verify::Outputs out;
    try {
      out = verify::write_outputs(report, dir, run_file, a.figures, [] { return solver::stop_requested() > 0; });
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
    if (out.stopped) return interrupted();
    if (out.figures_failed) fmt::print(stderr, "settle: warning: {}\n", out.figure_note);
    const auto& figures = out.figures;
    if (a.table) {
      fmt::print("{}", verify::terminal_table(report));
      fmt::print("wrote {}/report.json, report.md, report.html{}{}\n", dir, scenario ? ", run.h5" : "",
                 figures.empty() ? "" : fmt::format(" and {} figures", figures.size()));
    }
    return 0;
  };
  if (a.finish_later) {
    a.finish_later([finish, report]() { return finish(report); });
  } else if (const int rc = finish(report)) {
    return rc;
  }
  const bool failed = report.count(verify::Status::Fail) > 0;
  if (keep) *keep = std::move(report);
  if (const int sig = solver::stop_requested(); sig > 0) return 128 + sig;
  if (a.strict && failed) return 4;
  return 0;
}

}  // namespace settle::app
