// settle/verify: which of a design's claims hold on a scenario, with evidence (issue 3).
//
// verify() simulates the scenario (or takes a saved run), reruns it where a check needs it
// (root-located levels, tighter tolerances, the paper's 1 ms fixed-step settings) and
// evaluates every check of MODEL.md §6-8 and §11. Each check states its inputs, its
// tolerance and, in one sentence, why it passed or failed; a check that cannot be evaluated
// is n/a with the reason, never pass. report.cpp writes the result as JSON, Markdown, HTML
// and a terminal table.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "data/run.hpp"
#include "data/scenario.hpp"

namespace settle::verify {

enum class Status { Pass, Fail, Warn, NA };
const char* to_string(Status s);  // "pass", "fail", "warn", "n/a"

// A number with the text the report shows for it (value NaN: no number; JSON null).
struct Quantity {
  double value = std::numeric_limits<double>::quiet_NaN();
  std::string text;
};

struct CheckResult {
  std::string id;           // stable id, e.g. "reaching.theorem1"
  std::string title;        // what is checked, a few words
  Status status = Status::NA;
  Quantity measured, bound;
  std::string evidence;     // one line: a time, a component
  std::string explanation;  // one sentence: why it passed, failed or is n/a
  nlohmann::json inputs = nlohmann::json::object();   // the values the check used
  nlohmann::json details = nlohmann::json::object();  // everything else it measured
};

// The settable tolerances and thresholds of the checks (--tol key=value).
struct TolInfo {
  const char* key;
  double value;
  const char* doc;
};
const std::vector<TolInfo>& tolerance_schema();

class Tolerances {
 public:
  Tolerances();  // every key at its default
  // "key=value"; throws data::InputError naming the key (and the nearest valid one).
  void set(const std::string& key_value);
  double operator[](const std::string& key) const;  // a schema key
  const std::map<std::string, double>& values() const { return values_; }

 private:
  std::map<std::string, double> values_;
};

// What is verified: a scenario to simulate, or a saved run file with its stored scenario.
struct Input {
  enum class Kind { Scenario, RunFile } kind = Kind::Scenario;
  std::string path;               // the scenario or the run file, as given
  data::Scenario scenario;        // parsed from the file, or from the run's scenario_toml
  std::optional<data::LoadedRun> loaded;  // Kind::RunFile only
};
// Read a scenario (TOML, with --set overrides) or a settle run file (HDF5, by its signature).
// Throws data::InputError.
Input load_input(const std::string& path, const std::vector<std::string>& overrides);

struct Report {
  Input input;
  Tolerances tolerances;
  std::vector<CheckResult> checks;
  // The primary run (simulated, or re-simulated from a run file to locate the levels).
  data::RunResult located;
  // Summary of every simulation verify ran: purpose, mode, status, wall time.
  nlohmann::json simulations = nlohmann::json::array();
  nlohmann::json plot = nlohmann::json::object();  // numbers the figure script draws
  // What the checks measured, typed, for code that reads it (the reproduction); the same
  // numbers are in the checks' details.
  struct Findings {
    std::vector<double> settled_e1, settled_s;  // per joint: located settling time of |e1|, |s| (inf: never); empty: not measured
    std::vector<double> hf_fraction;            // per component of τ_m: power fraction above chattering.f_hz (NaN: not measured)
  } findings;
  bool interrupted = false;
  int count(Status s) const;
};

// The ids of the checks, in the order of Report::checks.
const std::vector<std::string>& check_ids();

// Progress lines ("verify: ...") go to `progress` when it is set.
Report verify(const Input& input, const Tolerances& tol,
              const std::function<void(const std::string&)>& progress = {});

// --- report.cpp ---------------------------------------------------------------------------
nlohmann::json to_json(const Report& r, const std::vector<std::pair<std::string, std::string>>& figures);
// The terminal table: check, status, measured, bound, evidence.
std::string terminal_table(const Report& r);
// &, <, >, " as HTML entities (the reports' and the reproduction index's text).
std::string html_escape(const std::string& s);
// Write report.json, report.md, report.html into dir (each complete or not at all). The
// figures (name, caption) are PNG + SVG files already in dir; the HTML embeds the PNGs.
void write_reports(const Report& r, const std::string& dir,
                   const std::vector<std::pair<std::string, std::string>>& figures,
                   const std::string& figure_note);

// --- outputs.cpp: the files of a verification ----------------------------------------------
// Creates the report directory (and its parents): "" when it can be written, else why not.
std::string prepare_report_dir(const std::string& dir);
// The run file the figures are drawn from: a scenario's run is written to dir/run.h5 (complete
// or not at all); a saved run is its own file. Throws std::runtime_error.
std::string write_run(const Input& input, const Report& r, const std::string& dir);
struct Outputs {
  std::vector<std::pair<std::string, std::string>> figures;  // (name, caption) of each figure written
  std::string figure_note;                                   // why there are none, or fewer ("" = all)
  bool figures_failed = false;                               // the figure script failed (a warning)
  bool stopped = false;                                      // `stop` said stop: no report written
};
// Renders the figures from the run file (Python, tools/plot_run.py) when `figures`, then
// writes report.json, report.md and report.html into dir. `stop` is asked between the two.
// Throws std::runtime_error when a file cannot be written.
Outputs write_outputs(const Report& r, const std::string& dir, const std::string& run_file, bool figures,
                      const std::function<bool()>& stop = {});

}  // namespace settle::verify
