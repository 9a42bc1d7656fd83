// settle/campaign: running a campaign, its results table, its statistics and campaign.h5
// (issue 16; layout in docs/campaign.md).
//
// Each sample is one simulation of the base scenario with the inputs at the sample's values,
// with |e1| and |s| levels located by roots. What is recorded per sample is a function of
// (campaign, i) alone: the same campaign gives the same table on any number of threads, as
// merged shards, and resumed after an interrupt. A sample whose run fails, hits a limit or
// whose scenario cannot be built is recorded with its status and message; it never stops the
// campaign, and it fails every claim except the ones that do not apply.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "campaign/spec.hpp"

namespace settle::campaign {

// A sample's status: a solver::Status (0 ok, ...), or kNotRun / kBuildError.
constexpr std::int8_t kNotRun = -1;
constexpr std::int8_t kBuildError = 100;  // the scenario could not be built or the run threw
std::string status_name(std::int8_t s);

// The measure columns, one list: name, per joint or one per sample, unit, description.
struct MeasureInfo {
  const char* name;
  bool per_joint;
  const char* unit;
  const char* doc;
};
const std::vector<MeasureInfo>& measures();
// The column of measures() named `name` (std::logic_error when there is none).
std::size_t measure_column(std::string_view name);
// The bytes one sample takes in the results table (Results): its unit point and inputs, every
// measure, the robustness of every claim, the wall time, the status and the done flag.
double bytes_per_sample(std::size_t inputs, std::size_t joints, std::size_t claims);
// What one sample costs at the peak of a run: the table and the copy a checkpoint writes from
// (bytes_per_sample and its message string each), and the file's fixed-length message
// column at its widest. A campaign's declared sampling.max_memory_mb is checked against it.
double table_bytes_per_sample(std::size_t inputs, std::size_t joints, std::size_t claims);

// A recorded sample whose run the wall clock stopped: it decides no claim (its numbers would
// depend on the machine's speed), and its measures are NaN.
bool undecided_status(std::int8_t s);

// Claim statistics over the decided samples.
struct ClaimStats {
  std::size_t evaluated = 0, failures = 0;  // decided samples whose robustness is a number; of those, < 0
  std::size_t undecided = 0;                // samples the wall clock stopped (undecided_status)
  double fraction = NAN;                    // failures / evaluated
  double lower = NAN, upper = NAN;          // two-sided Clopper-Pearson interval at the confidence (decided samples)
  double upper_one_sided = NAN;             // one-sided upper bound on the failure probability (decided samples)
  double upper_if_failed = NAN;             // the same bound with every undecided sample counted as a failure
  double worst = NAN;                       // the smallest robustness
  std::int64_t worst_sample = -1;           // and where (-1: none)
};
// Exact (Clopper-Pearson) bounds on a binomial proportion with `failures` of `n` at `confidence`.
void clopper_pearson(std::size_t failures, std::size_t n, double confidence, double* lower, double* upper,
                     double* upper_one_sided);

struct Results {
  std::size_t n = 0, d = 0, joints = 0, claims = 0;
  std::vector<double> u, x;                 // n x d: unit points and input values
  std::vector<std::int8_t> status;          // n
  std::vector<std::string> message;         // n ("" when ok)
  std::vector<std::vector<double>> measure; // per measures() entry: n x joints or n
  std::vector<double> robustness;           // n x claims
  std::vector<double> wall;                 // n: wall time [s] (not part of the compared table)
  std::vector<std::uint8_t> done;           // n: recorded
  Results() = default;
  Results(const Spec& spec);
  std::size_t completed() const;
  // The table without the wall times, for determinism comparisons.
  bool same_table(const Results& o) const;
};

struct Shard {
  std::size_t k = 0, of = 1;  // this is shard k of `of` (0 <= k < of): samples i with i % of == k
  bool mine(std::size_t i) const { return i % of == k; }
  std::string text() const;  // "k/of"
};

struct RunOptions {
  int threads = 0;                     // 0: every core
  Shard shard;
  std::size_t max_samples = 0;         // run at most this many samples now (0: all); the rest on --resume
  double checkpoint_seconds = 10;      // write the file at least this often while running
  const std::vector<std::uint8_t>* want = nullptr;  // only these samples (an adaptive grid's level)
  std::string finished_state = "complete";           // the file's state once every wanted sample is in
  std::function<void(const std::string&)> progress;  // progress lines
  // A progress line at most every progress_seconds, and (when progress_fraction > 0) at every
  // further fraction of the samples done; the last line always. A terminal gets one every 2 s,
  // a log every 30 s or 10 % (settle campaign decides which).
  double progress_seconds = 2.0;
  double progress_fraction = 0.0;
};

// Run the samples of `shard` that `results` does not hold yet (an adaptive grid: level by level,
// each level refining the cells whose corners disagree on the map's claim), writing `out` (campaign.h5) at
// checkpoints and at the end. Returns "complete", "partial" (max_samples reached) or
// "interrupted" (SIGINT / SIGTERM); the samples that finished are kept either way, and the
// file is complete and resumable.
std::string run(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt);

// The statistics of every claim over the recorded samples.
std::vector<ClaimStats> claim_stats(const Spec& spec, const Results& r);

// --- campaign.h5 -------------------------------------------------------------------------------
// Written complete or not at all (temporary name, then rename). `state` is "running",
// "complete" or "interrupted".
void write_file(const std::string& path, const Spec& spec, const Results& r, const Shard& shard, const std::string& state);
struct Loaded {
  std::string campaign_text, campaign_path, base_toml, state, shard;
  Results results;
};
// Throws data::InputError for a file that is not a settle campaign file.
Loaded read_file(const std::string& path);
// The results of a file written for `spec` (the same campaign text and base scenario; InputError
// naming the file otherwise), for --resume and merge.
Results results_for(const Spec& spec, const Loaded& f, const std::string& path);

// Merge shard files of one campaign into one table (InputError when they are not the same
// campaign, or when two hold the same sample).
Results merge(const Spec& spec, const std::vector<std::string>& paths);

// The figures of a campaign file (tools/plot_campaign.py): STEM.map (two-input grids), STEM.ecdf,
// STEM.hist, each PNG + SVG. Returns the PNGs written; `error` gets the script's last line
// when it fails.
std::vector<std::string> plot_file(const std::string& path, const std::string& stem, std::string* error);

// The terminal summary: the claims with their statistics, the worst cases, the status counts.
std::string summary_table(const Spec& spec, const Results& r);

}  // namespace settle::campaign
