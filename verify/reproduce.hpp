// settle/verify: the reproduction of the paper's Sections 4 and 5 (reproduce.cpp), as a
// library beside verify: the experiments, the typed outcome of each verified run, the
// tables, the verdicts per paper figure and the index page. `settle reproduce`
// (app/reproduce_cmd.cpp) runs the experiments through verify, writes the files and prints.
#pragma once

#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "verify/verify.hpp"

namespace settle::reproduce {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------
// The experiments.
struct Experiment {
  std::string id;          // directory under --out, e.g. "case1/afnitsmc/continuous"
  std::string group;       // "fig3", "fig4", "case1", "case2"
  std::string label;       // the law or controller, as the figures name it
  std::string scenario;    // file under data/scenarios
  std::vector<std::string> overrides;
  std::string mode;        // continuous, sampled, rk4
};

// Every experiment, in the order they run; `quick` stops the arm runs at t = 2 s.
std::vector<Experiment> experiments(bool quick);

// ---------------------------------------------------------------------------------------
// What one verified run gave.
struct Outcome {
  Experiment e;
  int rc = 0;
  std::string error;                     // why it did not run
  std::string status;                    // the primary run's solver status
  double wall = 0.0;
  std::map<std::string, std::string> checks;  // id -> pass / fail / warn / n/a
  std::map<std::string, nlohmann::json> check_json;
  int pass = 0, fail = 0, warn = 0, na = 0;
  std::vector<double> iae, itae, isv_m, isv_c;
  // arm
  double settle_e1 = kNaN, settle_s = kNaN;  // latest settling time over the joints (inf: never)
  double overshoot = kNaN;                   // largest |e1| after its first zero crossing
  double hf = kNaN;                          // chattering: largest fraction of power above f_hz
  // approach law
  double t_reach = kNaN;   // s reaches 0 (sign_slide) or the second-order set (sta_hold)
  double t_exact = kNaN;   // exact quadrature (Delta = 0)
  double t_conv = kNaN;    // first output row with |s| <= kConvLevel
  double s_band = kNaN;    // max |s| over the second half of the run
  bool ran() const { return error.empty(); }
  // A check's status, "–" when the run has no such check.
  std::string check(const std::string& id) const {
    const auto it = checks.find(id);
    return it == checks.end() ? "–" : it->second;
  }
};

// What the verified run of `o.e` gave, from verify's report (o.e set by the caller).
void extract(const verify::Report& r, Outcome& o);
// The run reached its end (ok or terminated).
bool complete(const Outcome& o);
// The outcome of one experiment, nullptr when it is missing or did not complete.
const Outcome* find(const std::vector<Outcome>& all, const std::string& group, const std::string& label,
                    const std::string& mode = "continuous");

// A table of the index page, also written as CSV and Markdown.
struct Table {
  std::string name, title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};
Table index_table(const std::vector<Outcome>& all, const std::string& group, const std::string& title);
Table approach_table(const std::vector<Outcome>& all);
// The fair comparison's ranking (tools/fair_compare.py's ranking.csv); throws std::runtime_error.
Table fair_table(const std::string& path);
std::string to_csv(const Table& t);
std::string to_markdown(const Table& t);
std::string to_html(const Table& t);

// Verdicts: each paper figure, its claim, and what the verified runs say.
struct Verdict {
  std::string paper, figures, what, claim;
  std::string verdict;  // supported, partly supported, not supported, not checked
  std::vector<std::string> evidence;
};
// The verdict on every paper figure's claim, from the outcomes.
std::vector<Verdict> verdicts(const std::vector<Outcome>& all, bool quick);

// The gain keys each controller reads: its declaration's tunable keys.
std::vector<std::string> gain_keys(const std::string& label);

// A map of where a claim holds (a campaign's adaptive grid, drawn by the reproduction).
struct MapSection {
  std::string title;    // what is mapped
  std::string figure;   // its PNG, relative to the page ("" = not drawn)
  std::string summary;  // what the map found, computed from its points
  std::string command;  // the fine map, one command
  std::string note;     // why it is missing ("" = drawn)
};

// Everything index.html shows.
struct IndexPage {
  const std::vector<Outcome>& outcomes;
  const std::vector<Verdict>& verdicts;
  const std::vector<Table>& tables;
  const std::vector<std::pair<std::string, std::string>>& figures;  // name -> file (png), relative to the page
  const std::string& figure_note;                                   // why figures are missing ("" = none)
  bool quick = false;
  double seconds = 0.0;                                             // the reproduction's wall time
  std::string scenario_dir;                                         // the shipped scenarios (their annotated gains)
  std::vector<MapSection> maps = {};                                // "where the paper's claims hold"
};
std::string index_html(const IndexPage& p);

// --- the reproduction's directory ----------------------------------------------------------
// Everything goes into a fresh directory beside the output that replaces it only when
// complete: an interrupted or failed reproduction leaves the previous one untouched.
struct Directory {
  std::string out;      // the output directory, absolute and normalised
  std::string parent;   // its parent
  std::string partial;  // the directory written, beside it
};
// Checks `given` (never ., .. or /; an existing directory is replaced only when it is empty or
// an earlier reproduction) and creates the partial directory. Throws data::InputError for a
// bad --out (the message names it), std::runtime_error when it cannot be created.
Directory open_directory(const std::string& given);
// Removes the partial directory.
void abandon(const Directory& d);
// Moves the partial directory into place, the old one going only once the new one is in.
// Throws std::runtime_error (the partial directory is left for abandon()).
void publish(const Directory& d);

// The manifest the figure script reads: every experiment, its status and its measures.
nlohmann::json manifest(const std::vector<Outcome>& all, bool quick);
// Writes the tables (CSV, Markdown) and the manifest into dir, and with `figures` renders the
// paper's figures from the runs (tools/reproduce_figs.py) into dir/figures. Returns the figures
// (name, file relative to dir); `note` says why there are none ("" = rendered). Throws
// std::runtime_error when a file cannot be written.
std::vector<std::pair<std::string, std::string>> write_tables_and_figures(const std::string& dir, const std::vector<Table>& tables,
                                                                           const nlohmann::json& manifest, bool figures,
                                                                           std::string* note, bool* failed);

}  // namespace settle::reproduce
