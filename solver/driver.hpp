// settle/solver internal: the continuous and sampled-data loop over a SUNDIALS integrator
// (SOLVER.md items 1-3, 5-7), shared by CVODES (BDF, Adams) and ARKODE (explicit and
// diagonally implicit Runge-Kutta). The loop owns the stop times, the output clock, the events
// and the limits; a backend owns one integrator and answers a handful of calls.
#pragma once

#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

#include "solver/internal.hpp"

namespace settle::solver {

// The linear solver of an implicit method's Newton systems for `which` (decided: not Auto): a
// dense matrix (into *A) and its LU, or matrix-free GMRES (*A stays null). Throws NotTheModel
// when SUNDIALS cannot create it.
SUNLinearSolver make_linear_solver(LinearSolver which, N_Vector y, SUNContext ctx, SUNMatrix* A);

class Driver {
 public:
  Driver(HybridSystem& sys, const Options& opts, Observer* obs);
  virtual ~Driver() = default;
  Summary run();

 protected:
  // What advance() returns besides a backend's negative failure flag.
  static constexpr int kReached = 0;  // at the target time or the stop time
  static constexpr int kRoot = 1;     // a root function crossed (root_info() says which)

  // --- the backend ---------------------------------------------------------------------------
  virtual const char* integrator_name() const = 0;  // "CVODES", "ARKODE" (for messages)
  // Create the integrator at t0 from rec_.x and rec_.q.
  virtual void create(double t0) = 0;
  // Start again at t from rec_.x and rec_.q (after an event or a sample).
  virtual void restart(double t) = 0;
  // Watch n root functions (CVODES' and ARKODE's g callback calls cv_roots()).
  virtual void set_roots(std::size_t n) = 0;
  virtual void set_stop(double t_stop, long max_steps) = 0;
  virtual int advance(double t_target, double* tret) = 0;
  // The state (and quadratures) at the time advance() returned into rec_.x, rec_.q.
  virtual void read_state(double t) = 0;
  // After a failure: the time reached and, into rec_, the last good state and quadratures.
  virtual double read_failed_state() = 0;
  virtual void root_info(int* found) = 0;
  virtual long segment_steps() = 0;  // steps since the last create/restart
  // Add the integrator's counters since the last create/restart to rec_.summary.stats.
  virtual void accumulate_stats() = 0;
  virtual bool too_much_work(int flag) const = 0;
  virtual std::string flag_name(int flag) const = 0;
  // The state component with the largest weighted local error estimate, -1 when unknown.
  virtual long worst_component() = 0;

  // --- what the backends' callbacks call -------------------------------------------------------
  // The field (Recorder::rhs) with the sliding-failure and non-finite checks: 0, 1 (retry a
  // smaller step) or < 0.
  int field(double t, const double* x, double* xdot);
  // A callback of the model run so that an exception never crosses the integrator's C frames:
  // it becomes an unrecoverable failure (-1) whose message is the exception's.
  template <typename F>
  int guarded(double t, F&& f) {
    try {
      return f();
    } catch (...) {
      if (model_error_.empty()) model_error_ = model_exception_message(t);
    }
    return -1;
  }
  void error_message(bool warning, const char* function, const char* msg);
  // The state component with the largest |e_i w_i| (local error estimates and weights).
  long largest_weighted(const double* e, const double* w) const;

  HybridSystem& sys_;
  Options opts_;
  Recorder rec_;
  std::size_t nx_ = 0, nq_ = 0, nr_ = 0;
  std::vector<int> rootsfound_;

 private:
  void reinit(double t);
  void roots_init();
  std::string failure_message(int flag, double t);

  std::size_t ncv_ = 0;  // root functions currently watched
  bool roots_set_ = false;
  long warnings_ = 0;
  std::string last_warning_, last_error_;
  std::string model_error_;  // the first exception a model callback threw (guarded())
  long bad_component_ = -1;
  bool integrated_ = false;  // advance() has run since the last (re)start
  double bad_time_ = 0.0;
  double sliding_fail_time_ = -1.0;  // last time the Filippov weights could not be solved
  long rhs_calls_ = 0;               // field() calls over the run (Options::max_rhs_evals)
  bool rhs_budget_hit_ = false;
};

std::unique_ptr<Driver> make_cvodes_driver(HybridSystem& sys, const Options& opts, Observer* obs);
std::unique_ptr<Driver> make_arkode_driver(HybridSystem& sys, const Options& opts, Observer* obs);

}  // namespace settle::solver
