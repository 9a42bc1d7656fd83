// settle/tuning: tune.h5, the record of a tuning run (layout: docs/tuning.md).
//
// Every evaluation (parameters, objective and its raw parts per case, constraint values,
// status, wall time, phase; Ceres runs also the residuals), the phases with the algorithm's
// own termination reason, the best point and the start/best summary. The file is written
// complete or not at all (temporary name + rename), at checkpoints during the run and at the
// end, so an interrupted run leaves a complete file marked "interrupted" that --resume reads.
#pragma once

#include <string>
#include <vector>

#include "tuning/optimize.hpp"

namespace settle::tuning {

// The parts of each case at the start and at the best point, raw (cases x parts).
struct SetSummary {
  std::vector<std::string> cases;
  std::vector<double> start, best;  // cases x parts; NaN where a simulation failed
  double start_objective = 0, best_objective = 0;
  std::string failures;             // the simulations that failed, with why ("" = none)
};

struct Summary {
  bool present = false;
  SetSummary training, validation;
  std::vector<GateTrial> gates;     // the candidates verified against the gates, in order
  const Evaluation* best = nullptr; // the chosen best (ev.best() when there are no gates)
};

struct Record {
  std::string status;        // "running" (a checkpoint), "complete", "interrupted", "stopped"
  std::string stop_reason;
  std::string tuning_text;   // the tuning file as it was
  std::string tuning_path;
  std::vector<double> start_raw;
  std::vector<Evaluation> evaluations;
  std::vector<PhaseResult> phases;
};

void write_record(const std::string& path, const Spec& spec, const Evaluator& ev, const RunOutcome& outcome,
                  const std::string& status, const Summary& summary);

// Throws data::InputError for a file that is not a settle tuning record (or is damaged).
Record read_record(const std::string& path);

// The figures of a tuning run (tools/plot_tune.py): the convergence, or the Pareto front, drawn
// from the record at `path` to files starting `prefix`. Returns the PNGs written (each with
// an SVG beside it); `error` gets the script's last line when it fails.
std::vector<std::string> plot_record(const std::string& path, const std::string& prefix, std::string* error);

}  // namespace settle::tuning
