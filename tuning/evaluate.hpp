// settle/tuning: one evaluation of the objective, the history of a run, and its replay.
//
// An evaluation simulates every training case at the parameter vector (in parallel threads),
// takes each objective part (IAE, ITAE, ISV, summed over joints or per joint) from the
// error-controlled quadratures, normalises it by its value at the starting gains on the same
// case, and combines the weighted parts into the case's objective and the cases into the
// mean or the worst. Constraint values are <= 0 when met (normalised by their bound). A
// simulation that fails gives a penalised, recorded evaluation, never an exception.
//
// The History is the run's record; with a replay list (from --resume), an evaluation whose
// index and parameter vector match the recorded one is taken from the record instead of
// being simulated, so a resumed run follows the interrupted one exactly and goes on.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "data/run.hpp"
#include "tuning/spec.hpp"

namespace settle::tuning {

// Ok; Failed: a simulation failed (the objective is the penalty); Suspect: every simulation
// ran, but the solver found a reason not to trust one (Summary::suspicions, verify's
// numerics.trusted): its objective is recorded and seen by the optimiser, but it is never
// chosen as the best.
enum class EvalStatus { Ok = 0, Failed = 1, Suspect = 2 };

struct Evaluation {
  std::vector<double> z;           // scaled parameters in [0, 1]
  std::vector<double> x;           // parameter values
  double objective = 0;
  std::vector<double> raw;         // cases x parts: the unnormalised values
  std::vector<double> constraints; // <= 0 when met
  std::vector<double> residuals;   // Ceres runs only: the least-squares residuals
  EvalStatus status = EvalStatus::Ok;
  std::string message;             // why a simulation failed
  double wall = 0;                 // s
  int phase = 0;                   // 0 main, 1 polish, k + 1: Pareto point k (k = 1..N)
  bool feasible(double tol = 0) const;
};

// What one case gives at one parameter vector.
struct CaseResult {
  bool ok = false;
  std::string message;
  std::vector<double> raw;         // parts
  std::vector<double> constraint;  // per constraint, normalised, <= 0 when met
  std::vector<double> residuals;   // when asked
  std::string suspect;             // "" when the run is trusted, else why not
};

// Simulate one case at x and measure it (thread-safe). The residuals (want_residuals) carry
// weights[p] / start_raw[p] for part p.
CaseResult run_case(const Spec& spec, const Case& c, const std::vector<double>& x, bool want_residuals = false,
                    const std::vector<double>& start_raw = {}, const std::vector<double>& weights = {});

// The objective of raw parts (cases x parts, as Evaluation::raw) each divided by `start` (the
// same shape), weighted, and combined over the cases by the spec's aggregate (mean or worst).
double combine_parts(const Spec& spec, const std::vector<double>& weights, const std::vector<double>& raw,
                     const std::vector<double>& start, std::size_t cases);

// Run fn(i) for i in [0, n) on up to `threads` threads (0: the hardware's).
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

// Raised when an evaluation cannot go on: SIGINT/SIGTERM, the wall-time budget, or a resumed
// run whose next point differs from the record.
struct Stop {
  std::string reason;
  bool wall = false;  // the wall-time budget (algorithm.max_wall): where it ends depends on the machine
};

class Evaluator {
 public:
  Evaluator(const Spec& spec, std::vector<Evaluation> replay = {});

  // The start on every training case (normalisation). Throws std::runtime_error when a
  // starting simulation fails or a part is 0 there.
  void measure_start();
  const std::vector<double>& start_raw() const { return start_raw_; }  // cases x parts

  // Evaluate the points (each in [0,1]^n) in order; their cases run in parallel. The
  // history gets them in order. Throws Stop.
  std::vector<const Evaluation*> evaluate(const std::vector<std::vector<double>>& zs, bool want_residuals);
  const Evaluation& evaluate(const std::vector<double>& z, bool want_residuals = false) {
    return *evaluate(std::vector<std::vector<double>>{z}, want_residuals)[0];
  }

  // Objective of a case's normalised parts at the weights (a Pareto point rescales them).
  double combine(const std::vector<double>& raw_all) const;
  std::vector<double> weights;     // per part; the spec's unless a Pareto sweep sets them
  int phase = 0;

  const std::vector<Evaluation>& history() const { return history_; }
  std::size_t replayed() const { return replayed_; }
  // Wall time of this process's evaluations (the replayed ones not counted: a resumed search
  // gets the whole algorithm.max_wall again).
  double wall_used() const;
  // The best feasible evaluation of the current phase set (nullptr: none yet).
  const Evaluation* best(int from_phase = 0) const;
  // The best feasible evaluation of one phase (a Pareto point).
  const Evaluation* best_in(int phase) const;
  int threads() const { return threads_; }
  std::size_t residual_count() const { return residual_count_; }
  std::function<void()> on_evaluation;  // after each evaluation is recorded (progress, checkpoints)

 private:
  Evaluation finish(const std::vector<double>& z, std::vector<CaseResult>& cases, double wall) const;

  const Spec& spec_;
  std::vector<Evaluation> replay_, history_;
  std::vector<double> start_raw_;
  std::size_t replayed_ = 0;
  std::size_t residual_count_ = 0;
  int threads_ = 1;
  std::chrono::steady_clock::time_point t0_;
  double replay_wall_ = 0;
};

}  // namespace settle::tuning
