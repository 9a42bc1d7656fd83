// settle/tuning: the optimisers over the scaled parameters z in [0, 1]^n.
//
// NLopt's derivative-free local (LN_BOBYQA, LN_SBPLX, LN_COBYLA with constraints) and global
// (GN_ISRES with constraints, GN_CRS2_LM, GN_DIRECT_L, optionally followed by a local polish)
// algorithms minimise the objective; Ceres minimises its least-squares form (residuals whose
// squares sum to the same weighted, normalised IAE / ITAE / ISV) with Levenberg-Marquardt or
// dogleg under the bounds, with central-difference Jacobians whose 2n points are simulated in
// parallel. Every point goes through the Evaluator, so it is recorded (and replayed on resume).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "tuning/evaluate.hpp"

namespace settle::tuning {

struct PhaseResult {
  int phase = 0;
  std::string algorithm;
  std::string termination;     // the algorithm's own reason (NLopt result, Ceres message)
  std::vector<double> lambda;  // Pareto point: the ISV share of the weights
  std::size_t evaluations = 0; // recorded in this phase
};

struct RunOutcome {
  std::vector<PhaseResult> phases;
  bool stopped = false;        // interrupted, wall budget, or nothing left to run
  bool wall_stopped = false;   // by the wall budget: the search is unfinished, its best no result
  std::string stop_reason;
  int signal = 0;              // SIGINT / SIGTERM when interrupted
};

// Run the tuning file's algorithm (and polish) from the start, or, with pareto_points > 0,
// a warm-started sweep of the ISV share lambda_k = k / (N + 1), k = 1..N, each point with the
// whole budget. Evaluator::measure_start() must have run. Throws std::runtime_error for a
// resume that does not match its record.
RunOutcome run_tuning(const Spec& spec, Evaluator& ev, int pareto_points = 0);

// NLopt's own value (nlopt::algorithm) for an NLopt Algorithm, and the text of an NLopt result
// code (nlopt::result), for other drivers of NLopt (the campaign's falsification).
int nlopt_algorithm(Algorithm a);
std::string nlopt_result_text(int result);

// One candidate verified against the tuning file's gates (kind = "verify" constraints).
struct GateTrial {
  std::size_t index = 0;                  // into the history
  double objective = 0;
  std::vector<std::string> statuses;      // per gate: "pass", "warn", "fail", "n/a"
  std::vector<std::string> explanations;  // per gate: the check's one-sentence explanation
  bool passed = false;
};

// The best evaluation: the lowest feasible objective, or with gates the first of the lowest
// (up to the gates' candidates, distinct parameter vectors) whose base scenario passes every
// gate in settle verify. nullptr when none qualifies. Throws Stop when interrupted.
const Evaluation* select_best(const Spec& spec, const Evaluator& ev, std::vector<GateTrial>* trials,
                              const std::function<void(const std::string&)>& progress = {});

// The weights of Pareto point lambda: error parts (IAE, ITAE) x (1 - lambda), ISV x lambda.
std::vector<double> pareto_weights(const Spec& spec, double lambda);

}  // namespace settle::tuning
