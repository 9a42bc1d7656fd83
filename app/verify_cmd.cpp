// settle verify: run every check on a scenario or a saved run, write the reports and figures.
#include "app/verify_cmd.hpp"

#include "app/process.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>

#include "data/run.hpp"
#include "solver/hybrid.hpp"
#include "verify/verify.hpp"

namespace settle::app {

namespace {

namespace fs = std::filesystem;

const std::map<std::string, std::string>& captions() {
  static const std::map<std::string, std::string> c = {
      {"tracking", "Joint errors e1 and sliding variables s with the settling bands and the located settling times."},
      {"torque", "Commanded torque τ_c and applied torque τ_m with the ±τ_max limits."},
      {"aso", "Compensator state ‖ζ‖ against the ζ0 ball, and when the compensator acts."},
      {"network", "ARBFNN widths b̂, largest hidden output Φ, and the estimate F̂ against the true lumped uncertainty F_d."},
      {"lyapunov", "V1 with the Theorem 1 bound curve and the reaching bands."},
  };
  return c;
}

// Render the figures from the run file; returns (name, caption) of each figure written and a
// note when figures could not be made.
std::vector<std::pair<std::string, std::string>> render_figures(const std::string& run_file, const std::string& dir,
                                                                const nlohmann::json& plot, std::string* note) {
  std::vector<std::pair<std::string, std::string>> figs;
  const std::string python = python3();
  const std::string script = tool_script("SETTLE_PLOT_SCRIPT", "plot_run.py");
  const fs::path plot_json = fs::path(dir) / ".plot_input.json";
  {
    std::ofstream f(plot_json);
    f << nlohmann::json{{"plot", plot}}.dump() << "\n";
  }
  std::string out;
  const int rc = run_capture({python, script, run_file, dir, "--report", plot_json.string()}, &out);
  std::error_code ec;
  fs::remove(plot_json, ec);
  if (rc != 0) {
    const std::string last = last_line(out);
    *note = fmt::format("Figures were not rendered: {} {} exited with {}{}", python, script, rc, last.empty() ? "" : " (" + last + ")");
    return figs;
  }
  for (const auto& png : written_figures(out)) {
    const std::string name = fs::path(png).stem().string();
    const auto c = captions().find(name);
    figs.emplace_back(name, c == captions().end() ? name : c->second);
  }
  return figs;
}

}  // namespace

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
  {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
      fmt::print(stderr, "settle: --report-dir {}: exists and is not a directory\n", dir);
      return 2;
    }
    fs::create_directories(dir, ec);
    if (ec || access(dir.c_str(), W_OK) != 0) {
      fmt::print(stderr, "settle: --report-dir {}: cannot create or write the directory ({})\n", dir,
                 ec ? ec.message() : std::strerror(errno));
      return 2;
    }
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
  std::string run_file = a.input;
  try {
    if (input.kind == verify::Input::Kind::Scenario) {
      run_file = (fs::path(dir) / "run.h5").string();
      data::write_hdf5(report.located, run_file);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 1;
  }
  // The figures (rendered by Python from the run file) and the report files.
  auto finish = [a, dir, run_file, scenario = input.kind == verify::Input::Kind::Scenario,
                 interrupted](const verify::Report& report) -> int {
    std::vector<std::pair<std::string, std::string>> figures;
    std::string note;
    try {
      if (a.figures) figures = render_figures(run_file, dir, report.plot, &note);
      else note = "Figures were not requested (--no-figures).";
      if (const int rc = interrupted()) return rc;
      if (!note.empty() && a.figures) fmt::print(stderr, "settle: warning: {}\n", note);
      verify::write_reports(report, dir, figures, note);
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return 1;
    }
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
