// settle/data: one simulation run, as recorded and exported.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "data/scenario.hpp"
#include "models/closed_loop.hpp"
#include "solver/hybrid.hpp"

namespace settle::data {

// A named block of columns recorded at every output row (a state or a derived signal).
struct Channel {
  std::string name;         // e.g. "q", "e1", "tau_c", "W_hat"
  int rows = 1, cols = 1;   // shape of one sample (a vector: rows x 1; W_hat: l x n)
  std::string unit;         // SI unit, "" for dimensionless
  std::string description;  // one line, with the equation it comes from
  std::vector<double> data; // row-major: sample k occupies [k*rows*cols, (k+1)*rows*cols)
  int width() const { return rows * cols; }
};

struct Trajectory {
  std::vector<double> t;
  // 0 uniform output, 1 event left limit, 2 event right limit, 3 start, 4 end (see Observer)
  std::vector<std::int8_t> kind;
  std::vector<Channel> states;    // every declared state, by name
  std::vector<Channel> signals;   // every derived signal, by name
  std::size_t size() const { return t.size(); }
  const Channel* find(const std::string& name) const;
};

// One row of the event table.
struct EventRow {
  double t = 0.0;
  std::string kind;          // RootSpec::kind
  int component = -1;
  int direction = 0;
  bool located = true;
};

// Metrics (MODEL.md §10), from the error-controlled quadrature states, per joint.
struct Metrics {
  std::vector<double> iae, itae, isv_m, isv_c;
  std::vector<double> peak_tau_c;        // max |tau_c| over output rows and event points
  std::vector<double> saturated_fraction;  // time fraction with |tau_c| > tau_max
};

struct RunResult {
  Scenario scenario;
  solver::Summary summary;
  Trajectory trajectory;
  std::vector<EventRow> events;
  Metrics metrics;
  std::vector<std::string> quadrature_names;  // names of summary.quad_end entries
  double wall_seconds = 0.0;
};

// Where the trajectory's rows go while a run goes. simulate() keeps them in
// RunResult::trajectory unless it is given a sink; RunFileStream writes them into the run file
// in chunks, so that a run's memory does not grow with its horizon.
class RowSink {
 public:
  virtual ~RowSink() = default;
  // The channels (names, shapes, units; no data), once, before the first row.
  virtual void begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) = 0;
  // One output row: the state and signal values in the channels' order, each channel's
  // values contiguous (row-major within a channel).
  virtual void row(double t, std::int8_t kind, const double* states, const double* signals) = 0;
};

// The closed loop of an arm scenario: its plant, its reference, disturbance and controller
// from their declarations (models/registry.hpp).
std::unique_ptr<models::ClosedLoop> closed_loop(const Scenario& scenario, const models::LoopOptions& opts);

// Simulate a validated scenario (mode, tolerances, etc. from scenario.solver). Thresholds add
// located levels (|e1_i| = tol for settling times, ...) as events of kind "threshold_<signal>".
// With `rows`, the trajectory goes there and RunResult::trajectory holds the channels only.
RunResult simulate(const Scenario& scenario, const std::vector<models::Threshold>& thresholds = {},
                   RowSink* rows = nullptr);

// --- HDF5 (data/h5io.cpp; layout in docs/hdf5_layout.md) ----------------------------------
// Write the run to `path`: written to a temporary name in the same directory and renamed
// when complete, so an existing file of that name is never left half-written. Throws
// std::runtime_error with a one-line message on failure.
void write_hdf5(const RunResult& run, const std::string& path);

// A run file written while the run goes: the rows stream into chunked datasets of a
// temporary file beside `path` (at most a few thousand rows are held in memory), and finish()
// adds everything else and publishes the file onto `path`. Destroyed unfinished (a failure,
// an exception), it removes the temporary and `path` is untouched. The file is the one
// write_hdf5() writes for the same run.
class RunFileStream final : public RowSink {
 public:
  explicit RunFileStream(const std::string& path);
  ~RunFileStream() override;
  RunFileStream(const RunFileStream&) = delete;
  RunFileStream& operator=(const RunFileStream&) = delete;
  void begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) override;
  void row(double t, std::int8_t kind, const double* states, const double* signals) override;
  // Write the rest of `run` (its trajectory is the rows streamed) and publish. Throws
  // std::runtime_error with a one-line message.
  void finish(const RunResult& run);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Publish a finished temporary file: fsync it and rename it over `path` (removed and thrown,
// naming `path`, on failure). Every writer of settle goes through this.
void publish_file(const std::string& tmp, const std::string& path);
// Write `text` to `path` through a temporary file in the same directory and publish_file().
void write_file_atomic(const std::string& path, const std::string& text);

// What a reader gets back (enough for round-trip tests and for `settle verify RUN.h5`).
struct LoadedRun {
  std::map<std::string, std::string> attributes;      // root string attributes
  std::vector<double> t;
  std::vector<std::int8_t> kind;
  std::map<std::string, Channel> states, signals;     // data row-major as written
  std::vector<EventRow> events;
  Metrics metrics;
};
// Throws InputError ("FILE: not a settle run file (...)") for files that are not settle's.
LoadedRun read_hdf5(const std::string& path);

extern const char* const kVersion;
extern const char* const kGitRevision;

}  // namespace settle::data
