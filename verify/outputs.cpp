// settle/verify: the files of a verification (verify.hpp): the report directory, the run
// file, the figures (rendered by Python from the run file) and the report files.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "data/process.hpp"
#include "data/run.hpp"
#include "verify/verify.hpp"

namespace settle::verify {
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

}  // namespace

std::string prepare_report_dir(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) return "exists and is not a directory";
  // Only settle's own earlier report is replaced: the run file must be a settle run file, and
  // report files beside it must be those of a settle report.json.
  const fs::path d(dir);
  if (fs::exists(d / "run.h5", ec) && data::settle_file_format((d / "run.h5").string()) != "settle-run")
    return "holds a run.h5 that is not a settle run file; settle replaces only its own earlier report: choose another directory";
  bool own_report = false;
  if (fs::is_regular_file(d / "report.json", ec)) {
    std::ifstream in(d / "report.json");
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    own_report = j.is_object() && j.contains("schema") && j["schema"].is_string() &&
                 j["schema"].get<std::string>().rfind("settle.verify.report/", 0) == 0;
  }
  for (const char* f : {"report.json", "report.md", "report.html"})
    if (!own_report && fs::exists(d / f, ec))
      return fmt::format("holds a {} that is not part of a settle report (no settle report.json); settle replaces only its own "
                         "earlier report: choose another directory", f);
  fs::create_directories(dir, ec);
  if (ec || access(dir.c_str(), W_OK) != 0)
    return fmt::format("cannot create or write the directory ({})", ec ? ec.message() : std::strerror(errno));
  return "";
}

std::string write_run(const Input& input, const Report& r, const std::string& dir) {
  if (input.kind != Input::Kind::Scenario) return input.path;
  const std::string run_file = (fs::path(dir) / "run.h5").string();
  data::write_hdf5(r.located, run_file);
  return run_file;
}

namespace {
// The figure servers of one interpreter and script (their environment names them): a
// reproduction's 27 figure jobs share one Python per job running at once instead of starting
// one each.
data::JobPool& plot_jobs(const std::string& python, const std::string& script) {
  static std::mutex mu;
  static std::map<std::pair<std::string, std::string>, std::unique_ptr<data::JobPool>> pools;
  std::lock_guard<std::mutex> lock(mu);
  auto& p = pools[{python, script}];
  if (!p) p = std::make_unique<data::JobPool>(std::vector<std::string>{python, script, "--serve"}, std::vector<std::string>{python, script});
  return *p;
}
}  // namespace

Outputs write_outputs(const Report& r, const std::string& dir, const std::string& run_file, bool figures,
                      const std::function<bool()>& stop) {
  Outputs o;
  if (figures) {
    const std::string python = data::python3();
    const std::string script = data::tool_script("SETTLE_PLOT_SCRIPT", "plot_run.py");
    const fs::path plot_json = fs::path(dir) / ".plot_input.json";
    std::string out;
    int rc = 0;
    try {
      data::write_file_atomic(plot_json.string(), nlohmann::json{{"plot", r.plot}}.dump() + "\n");
      rc = plot_jobs(python, script).run({run_file, dir, "--report", plot_json.string()}, &out);
    } catch (const std::exception& e) {  // the figures' input: without it, no figures, still the reports
      rc = -1;
      out = e.what();
    }
    std::error_code ec;
    fs::remove(plot_json, ec);
    if (rc != 0) {
      const std::string last = data::last_line(out);
      o.figure_note =
          fmt::format("Figures were not rendered: {} {} exited with {}{}", python, script, rc, last.empty() ? "" : " (" + last + ")");
      o.figures_failed = true;
    } else {
      for (const auto& png : data::written_figures(out)) {
        const std::string name = fs::path(png).stem().string();
        const auto c = captions().find(name);
        o.figures.emplace_back(name, c == captions().end() ? name : c->second);
      }
    }
  } else {
    o.figure_note = "Figures were not requested (--no-figures).";
  }
  if (stop && stop()) {
    o.stopped = true;
    return o;
  }
  write_reports(r, dir, o.figures, o.figure_note);
  return o;
}

}  // namespace settle::verify
