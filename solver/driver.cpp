// settle/solver: the continuous and sampled-data loop shared by the CVODES and ARKODE backends.
#include "solver/driver.hpp"

#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <nvector/nvector_serial.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace settle::solver {

SUNLinearSolver make_linear_solver(LinearSolver which, N_Vector y, SUNContext ctx, SUNMatrix* A) {
  *A = nullptr;
  SUNLinearSolver ls = nullptr;
  if (which == LinearSolver::Gmres) {
    // Krylov dimension 0: SUNDIALS' default of 5, restarted; no preconditioner.
    ls = SUNLinSol_SPGMR(y, SUN_PREC_NONE, 0, ctx);
  } else {
    const sunindextype n = N_VGetLength(y);
    *A = SUNDenseMatrix(n, n, ctx);
    if (*A) ls = SUNLinSol_Dense(y, *A, ctx);
  }
  if (!ls) throw NotTheModel(std::string(to_string(which)) + " linear solver creation failed");
  return ls;
}

Driver::Driver(HybridSystem& sys, const Options& opts, Observer* obs)
    : sys_(sys), opts_(opts), rec_(sys, opts, obs) {}

int Driver::field(double t, const double* x, double* xd) {
  if (stop_requested()) return -1;  // unrecoverable: the integrator returns at once
  if (opts_.max_rhs_evals > 0 && ++rhs_calls_ > opts_.max_rhs_evals) {
    rhs_budget_hit_ = true;  // deterministic: the same inputs stop at the same evaluation
    return -1;
  }
  const int r = rec_.rhs(t, x, xd);
  if (r == 1 && rec_.any_sliding()) {  // sliding weights not solvable here: a smaller step
    sliding_fail_time_ = t;
    return 1;
  }
  if (r != 0) return r;
  for (std::size_t i = 0; i < nx_; ++i) {
    if (!std::isfinite(xd[i])) {
      bad_component_ = static_cast<long>(i);
      bad_time_ = t;
      return 1;  // recoverable: the integrator retries with a smaller step, then fails
    }
  }
  return 0;
}

void Driver::error_message(bool warning, const char* function, const char* msg) {
  if (warning) {
    ++warnings_;
    last_warning_ = msg ? msg : "";
  } else {
    last_error_ = std::string(function ? function : "") + ": " + (msg ? msg : "");
  }
}

long Driver::largest_weighted(const double* e, const double* w) const {
  long worst = -1;
  double wv = -1;
  for (std::size_t i = 0; i < nx_; ++i) {
    const double v = std::abs(e[i] * w[i]);
    if (v > wv) { wv = v; worst = static_cast<long>(i); }
  }
  return worst;
}

void Driver::roots_init() {
  const std::size_t n = rec_.num_cv_roots();
  rootsfound_.assign(n, 0);
  if (roots_set_ && n == ncv_) return;
  ncv_ = n;
  roots_set_ = true;
  set_roots(n);
}

void Driver::reinit(double t) {
  // Counters are taken once per integrated segment (CVodeReInit zeroes CVODES' counters).
  if (integrated_) accumulate_stats();
  integrated_ = false;
  restart(t);
  roots_init();
  ++rec_.summary.stats.reinits;
}

std::string Driver::failure_message(int flag, double t) {
  std::ostringstream o;
  o << integrator_name() << " failed at t = " << t << " s: " << flag_name(flag);
  if (!model_error_.empty()) {
    o << "; " << model_error_;
  } else if (sliding_fail_time_ >= 0.0) {
    o << "; the Filippov equivalent values of the sliding roots could not be solved at t = "
      << sliding_fail_time_ << " (the sign switches no longer act on their surfaces)";
  } else if (bad_component_ >= 0) {
    // A right-hand side that turned non-finite since the last successful return is the cause
    // (under BDF it surfaces as a Newton convergence failure).
    o << "; non-finite right-hand side in " << sys_.state_label(bad_component_) << " at t = "
      << bad_time_;
  } else {
    const long worst = worst_component();
    if (worst >= 0 && static_cast<std::size_t>(worst) < nx_)
      o << "; largest weighted local error in " << sys_.state_label(worst);
  }
  if (!last_error_.empty()) o << " (" << last_error_ << ")";
  return o.str();
}

Summary Driver::run() {
  const double wall0 = wall_clock_now();
  nx_ = sys_.num_states();
  nq_ = sys_.num_quadratures();
  nr_ = sys_.roots().size();
  const bool sampled = opts_.mode == Mode::Sampled;
  if (sampled && !sys_.supports_sampling())
    throw std::runtime_error("this system does not support sampled-data mode");

  const double t0 = opts_.t0, tf = opts_.t_final;
  double t = t0;
  bool model_threw = false;
  // The model's own calls outside the integrator's callbacks (the first evaluation at t0, the
  // samples of sampled-data mode, the event handling, the output rows) end the run as a solver
  // failure too, never as an exception out of the solver: the same one line as guarded()'s.
  try {
    rec_.start(t0);
    rec_.emit(t, 3);
    long k_sample = 0;
    auto sample_time = [&](long k) { return t0 + static_cast<double>(k) * opts_.step; };
    if (sampled) {
      sys_.set_held(true);
      rec_.held = true;
      rec_.do_sample(t, opts_.step);
      ++k_sample;
      ++rec_.summary.stats.samples;
    }
    create(t0);
    roots_init();

    auto at_end = [&](double tt) { return tt >= tf - 1e-14 * std::max(1.0, std::abs(tf)); };
    bool done = false;
    while (!done && rec_.summary.status == Status::Ok) {
      const double tiny = 1e-14 * std::max(1.0, std::abs(t));
      // A sample instant due now (reached by the last call, or coinciding with an event):
      // sample, then restart (the held input jumps).
      if (sampled && sample_time(k_sample) <= t + tiny) {
        rec_.do_sample(t, opts_.step);
        ++k_sample;
        ++rec_.summary.stats.samples;
        reinit(t);
        continue;
      }
      // Next hard stop: a sample instant or the end.
      double t_stop = tf;
      if (sampled) t_stop = std::min(t_stop, sample_time(k_sample));
      const double t_out = rec_.next_output_time();
      if (t_out < tf && t_out <= t + tiny) {
        // An output time that coincides with the event just handled: the state is there.
        rec_.emit_output(t);
        continue;
      }
      const double t_target = std::min(t_out, t_stop);
      set_stop(t_stop, std::max(1L, opts_.max_steps - rec_.summary.stats.steps - segment_steps()));
      double tret = t;
      const int flag = advance(t_target, &tret);
      integrated_ = true;
      if (flag < 0) {
        const double tc = read_failed_state();
        if (stop_requested()) {
          rec_.summary.status = Status::Interrupted;
          rec_.summary.message = "interrupted by signal " + std::to_string(stop_requested()) +
                                 " at t = " + std::to_string(tc) + " s";
        } else if (rhs_budget_hit_) {
          rec_.summary.status = Status::StepLimit;
          rec_.summary.message = rhs_budget_message(opts_, tc);
        } else if (too_much_work(flag)) {
          rec_.summary.status = Status::StepLimit;
          rec_.summary.message = "step limit of " + std::to_string(opts_.max_steps) +
                                 " steps reached at t = " + std::to_string(tc) + " s (" +
                                 failure_message(flag, tc) + ")";
        } else {
          rec_.summary.status = Status::SolverFailure;
          rec_.summary.message = failure_message(flag, tc);
        }
        t = tc;
        break;
      }
      t = tret;
      bad_component_ = -1;  // any non-finite evaluation before this return was recovered from
      sliding_fail_time_ = -1.0;
      read_state(t);

      if (flag == kRoot) {
        root_info(rootsfound_.data());
        rec_.handle_roots(t, rootsfound_.data());
        if (rec_.summary.status != Status::Ok) break;
        if (at_end(t)) { done = true; break; }  // a root at t_f
        // Restart even after a pure re-detection: the reinitialised root check deactivates a
        // root function that is exactly zero at the new initial point until it moves away,
        // instead of failing with "root found at and very near t" (SUNDIALS issue 722).
        reinit(t);
      } else {
        // At t_target, or at t_stop (a sample instant, handled at the loop's top).
        if (t >= t_out) rec_.emit_output(t);
        if (at_end(t)) done = true;
      }
      // Limits.
      if (stop_requested() && rec_.summary.status == Status::Ok) {
        rec_.summary.status = Status::Interrupted;
        rec_.summary.message = "interrupted by signal " + std::to_string(stop_requested()) +
                               " at t = " + std::to_string(t) + " s";
      }
      if (rec_.summary.stats.steps + segment_steps() > opts_.max_steps) {
        rec_.summary.status = Status::StepLimit;
        rec_.summary.message = "step limit of " + std::to_string(opts_.max_steps) + " reached at t = " + std::to_string(t);
      }
      if (opts_.max_wall_seconds > 0 && rec_.summary.status == Status::Ok &&
          wall_clock_now() - wall0 > opts_.max_wall_seconds) {
        rec_.summary.status = Status::WallLimit;
        rec_.summary.message = wall_limit_message(opts_, t);
      }
    }
  } catch (const NotTheModel& e) {
    e.rethrow();  // SUNDIALS' or the row sink's: not a run of the model that failed
  } catch (...) {
    fail_with_model_exception(rec_, t, model_error_);
    model_threw = true;
  }
  if (integrated_) accumulate_stats();
  if (sampled) {
    sys_.set_held(true);
    if (rec_.summary.status == Status::Ok) sys_.sample_commit(rec_.x.data());  // z at t_f
  }
  finish_guarded(rec_, t, model_threw);
  rec_.summary.stats.wall_seconds = wall_clock_now() - wall0;
  if (warnings_ > 0 && rec_.summary.message.empty() && !last_warning_.empty())
    rec_.summary.message = std::to_string(warnings_) + " " + integrator_name() +
                           " warning(s), last: " + last_warning_;
  if (sampled) sys_.set_held(false);
  return std::move(rec_.summary);
}

void fail_with_model_exception(Recorder& rec, double t, const std::string& known) {
  rec.summary.status = Status::SolverFailure;
  rec.summary.message = known.empty() ? model_exception_message(t) : known;
}

void finish_guarded(Recorder& rec, double t, bool model_threw) {
  try {
    rec.finish(t, !model_threw);  // the last row evaluates the model at t once more
  } catch (const NotTheModel& e) {
    e.rethrow();
  } catch (...) {
    const std::string m = model_exception_message(t);
    // A run that already stopped keeps its status (an interrupt, a limit, a failure); the
    // exception is added to its message.
    if (rec.summary.status == Status::Ok) {
      rec.summary.status = Status::SolverFailure;
      rec.summary.message = m;
    } else if (rec.summary.message.find(m) == std::string::npos) {
      rec.summary.message += "; " + m;
    }
  }
}

std::string rhs_budget_message(const Options& o, double t) {
  return "right-hand-side budget of " + std::to_string(o.max_rhs_evals) + " evaluations (solver.max_rhs_evals) reached at t = " +
         std::to_string(t) + " s";
}

std::string wall_limit_message(const Options& o, double t) {
  return "wall-time limit of " + std::to_string(o.max_wall_seconds) + " s reached at t = " + std::to_string(t) +
         " (undecided: where it stops depends on the machine)";
}

std::string diverged_message(const RootSpec& r, double t, bool at_start) {
  return std::string(at_start ? "diverged at the start: " : "diverged: ") + r.description + " at t = " + std::to_string(t) +
         (r.component >= 0 ? " (component " + std::to_string(r.component + 1) + ")" : "");
}

std::string model_exception_message(double t) {
  std::string m;
  try {
    throw;
  } catch (const std::exception& e) {
    m = "the model threw at t = " + std::to_string(t) + " s: " + e.what();
  } catch (...) {
    m = "the model threw a non-standard exception at t = " + std::to_string(t) + " s";
  }
  for (char& c : m)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';  // one line, whatever the model wrote
  return m;
}

}  // namespace settle::solver
