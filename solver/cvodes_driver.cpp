// settle/solver: continuous and sampled-data modes on CVODES (SOLVER.md items 1-3, 5-7).
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <sstream>
#include <stdexcept>

#include "solver/hybrid.hpp"
#include "solver/internal.hpp"

namespace settle::solver {
namespace {

std::string flag_name(int flag) {
  char* s = CVodeGetReturnFlagName(flag);
  std::string out = s ? s : "unknown";
  std::free(s);
  return out;
}

class CvodesRun {
 public:
  CvodesRun(HybridSystem& sys, const Options& opts, Observer* obs)
      : sys_(sys), opts_(opts), rec_(sys, opts, obs) {}

  ~CvodesRun() {
    if (mem_) CVodeFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (nls_) SUNNonlinSolFree(nls_);
    if (A_) SUNMatDestroy(A_);
    if (y_) N_VDestroy(y_);
    if (q_) N_VDestroy(q_);
    if (ele_) N_VDestroy(ele_);
    if (ewt_) N_VDestroy(ewt_);
    if (ctx_) SUNContext_Free(&ctx_);
  }

  Summary run();

 private:
  static int f_cb(realtype t, N_Vector y, N_Vector yd, void* ud) {
    return static_cast<CvodesRun*>(ud)->rhs(t, y, yd);
  }
  static int fq_cb(realtype t, N_Vector y, N_Vector qd, void* ud) {
    return static_cast<CvodesRun*>(ud)->rec_.quadrature(t, NV_DATA_S(y), NV_DATA_S(qd));
  }
  static int g_cb(realtype t, N_Vector y, realtype* g, void* ud) {
    static_cast<CvodesRun*>(ud)->rec_.cv_roots(t, NV_DATA_S(y), g);
    return 0;
  }
  static void err_cb(int code, const char* module, const char* function, char* msg, void* ud) {
    auto* self = static_cast<CvodesRun*>(ud);
    if (code == CV_WARNING) {
      ++self->warnings_;
      self->last_warning_ = msg ? msg : "";
    } else {
      self->last_error_ = std::string(function ? function : "") + ": " + (msg ? msg : "");
    }
  }

  int rhs(double t, N_Vector y, N_Vector yd) {
    if (stop_requested()) return -1;  // unrecoverable: CVode returns at once
    const double* x = NV_DATA_S(y);
    double* xd = NV_DATA_S(yd);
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
        return 1;  // recoverable: CVODES retries with a smaller step, then fails
      }
    }
    return 0;
  }

  void check(int flag, const char* call) {
    if (flag < 0) {
      throw std::runtime_error(std::string(call) + " failed: " + flag_name(flag) +
                               (last_error_.empty() ? "" : " (" + last_error_ + ")"));
    }
  }
  void setup(double t0);
  void reinit(double t);
  // The root functions CVODES watches change with the sliding set (one copy per vertex mode).
  void roots_init();
  void accumulate_stats();
  std::string failure_message(int flag, double t);

  HybridSystem& sys_;
  Options opts_;
  Recorder rec_;
  std::size_t nx_ = 0, nq_ = 0, nr_ = 0;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, q_ = nullptr, ele_ = nullptr, ewt_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  std::vector<int> rootsfound_;
  std::size_t ncv_ = 0;  // root functions CVODES currently watches
  long warnings_ = 0;
  std::string last_warning_, last_error_;
  long bad_component_ = -1;
  bool integrated_ = false;  // CVode has run since the last (re)initialisation
  double bad_time_ = 0.0;
  double sliding_fail_time_ = -1.0;  // last time the Filippov values could not be solved
};

void CvodesRun::setup(double t0) {
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create failed");
  y_ = N_VNew_Serial(static_cast<sunindextype>(nx_), ctx_);
  ele_ = N_VNew_Serial(static_cast<sunindextype>(nx_), ctx_);
  ewt_ = N_VNew_Serial(static_cast<sunindextype>(nx_), ctx_);
  std::copy(rec_.x.begin(), rec_.x.end(), NV_DATA_S(y_));
  mem_ = CVodeCreate(opts_.method == Method::BDF ? CV_BDF : CV_ADAMS, ctx_);
  if (!mem_) throw std::runtime_error("CVodeCreate failed");
  check(CVodeSetErrHandlerFn(mem_, err_cb, this), "CVodeSetErrHandlerFn");
  check(CVodeInit(mem_, f_cb, t0, y_), "CVodeInit");
  check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
  check(CVodeSStolerances(mem_, opts_.rtol, opts_.atol), "CVodeSStolerances");
  if (opts_.max_step > 0) check(CVodeSetMaxStep(mem_, opts_.max_step), "CVodeSetMaxStep");
  if (opts_.method == Method::BDF) {
    A_ = SUNDenseMatrix(static_cast<sunindextype>(nx_), static_cast<sunindextype>(nx_), ctx_);
    ls_ = SUNLinSol_Dense(y_, A_, ctx_);
    if (!A_ || !ls_) throw std::runtime_error("dense linear solver creation failed");
    check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
    // No Jacobian function: CVODES' difference quotients of the same right-hand side.
  } else {
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    if (!nls_) throw std::runtime_error("fixed-point nonlinear solver creation failed");
    check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
  }
  roots_init();
  if (nq_ > 0) {
    q_ = N_VNew_Serial(static_cast<sunindextype>(nq_), ctx_);
    std::copy(rec_.q.begin(), rec_.q.end(), NV_DATA_S(q_));
    check(CVodeQuadInit(mem_, fq_cb, q_), "CVodeQuadInit");
    check(CVodeQuadSStolerances(mem_, opts_.rtol, opts_.atol), "CVodeQuadSStolerances");
    check(CVodeSetQuadErrCon(mem_, SUNTRUE), "CVodeSetQuadErrCon");
  }
}

void CvodesRun::roots_init() {
  const std::size_t n = rec_.num_cv_roots();
  rootsfound_.assign(n, 0);
  if (n == ncv_ && ncv_ > 0) return;
  if (n == 0 && ncv_ == 0) return;
  ncv_ = n;
  check(CVodeRootInit(mem_, static_cast<int>(n), n > 0 ? g_cb : nullptr), "CVodeRootInit");
  if (n > 0) check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
}

void CvodesRun::accumulate_stats() {
  long v = 0;
  Statistics& s = rec_.summary.stats;
  CVodeGetNumSteps(mem_, &v); s.steps += v;
  CVodeGetNumRhsEvals(mem_, &v); s.rhs_evals += v;
  CVodeGetNumErrTestFails(mem_, &v); s.err_test_fails += v;
  CVodeGetNumNonlinSolvIters(mem_, &v); s.newton_iters += v;
  CVodeGetNumNonlinSolvConvFails(mem_, &v); s.newton_conv_fails += v;
  CVodeGetNumGEvals(mem_, &v); s.root_evals += v;
  if (opts_.method == Method::BDF) {
    CVodeGetNumJacEvals(mem_, &v); s.jac_evals += v;
    CVodeGetNumLinRhsEvals(mem_, &v); s.rhs_evals_jac += v;
    CVodeGetNumLinSolvSetups(mem_, &v); s.lin_setups += v;
  }
}

void CvodesRun::reinit(double t) {
  // CVodeReInit zeroes the integrator's counters but the linear solver's only at the next
  // CVode call: accumulate once per integrated segment.
  if (integrated_) accumulate_stats();
  integrated_ = false;
  std::copy(rec_.x.begin(), rec_.x.end(), NV_DATA_S(y_));
  check(CVodeReInit(mem_, t, y_), "CVodeReInit");
  if (nq_ > 0) {
    std::copy(rec_.q.begin(), rec_.q.end(), NV_DATA_S(q_));
    check(CVodeQuadReInit(mem_, q_), "CVodeQuadReInit");
  }
  roots_init();
  ++rec_.summary.stats.reinits;
}

std::string CvodesRun::failure_message(int flag, double t) {
  std::ostringstream o;
  o << "CVODES failed at t = " << t << " s: " << flag_name(flag);
  if (sliding_fail_time_ >= 0.0) {
    o << "; the Filippov equivalent values of the sliding roots could not be solved at t = "
      << sliding_fail_time_ << " (the sign switches no longer act on their surfaces)";
  } else if (bad_component_ >= 0) {
    // A right-hand side that turned non-finite since the last successful return is the cause
    // (under BDF it surfaces as a Newton convergence failure).
    o << "; non-finite right-hand side in " << sys_.state_label(bad_component_) << " at t = "
      << bad_time_;
  } else if (CVodeGetEstLocalErrors(mem_, ele_) == CV_SUCCESS &&
             CVodeGetErrWeights(mem_, ewt_) == CV_SUCCESS) {
    std::size_t worst = 0;
    double wv = -1;
    for (std::size_t i = 0; i < nx_; ++i) {
      const double e = std::abs(NV_Ith_S(ele_, i) * NV_Ith_S(ewt_, i));
      if (e > wv) { wv = e; worst = i; }
    }
    o << "; largest weighted local error in " << sys_.state_label(worst);
  }
  if (!last_error_.empty()) o << " (" << last_error_ << ")";
  return o.str();
}

Summary CvodesRun::run() {
  const auto wall0 = std::chrono::steady_clock::now();
  nx_ = sys_.num_states();
  nq_ = sys_.num_quadratures();
  nr_ = sys_.roots().size();
  const bool sampled = opts_.mode == Mode::Sampled;
  if (sampled && !sys_.supports_sampling())
    throw std::runtime_error("this system does not support sampled-data mode");

  const double t0 = opts_.t0, tf = opts_.t_final;
  rec_.start(t0);
  double t = t0;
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
  setup(t0);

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
    check(CVodeSetStopTime(mem_, t_stop), "CVodeSetStopTime");
    {
      long now = 0;
      CVodeGetNumSteps(mem_, &now);
      const long remaining = opts_.max_steps - rec_.summary.stats.steps - now;
      check(CVodeSetMaxNumSteps(mem_, std::max(1L, remaining)), "CVodeSetMaxNumSteps");
    }
    double tret = t;
    const int flag = CVode(mem_, t_target, y_, &tret, CV_NORMAL);
    integrated_ = true;
    if (flag < 0) {
      double tc = t;
      CVodeGetCurrentTime(mem_, &tc);
      if (stop_requested()) {
        rec_.summary.status = Status::Interrupted;
        rec_.summary.message = "interrupted by signal " + std::to_string(stop_requested()) +
                               " at t = " + std::to_string(tc) + " s";
      } else if (flag == CV_TOO_MUCH_WORK) {
        rec_.summary.status = Status::StepLimit;
        rec_.summary.message = "step limit of " + std::to_string(opts_.max_steps) +
                               " steps reached at t = " + std::to_string(tc) + " s (" +
                               failure_message(flag, tc) + ")";
      } else {
        rec_.summary.status = Status::SolverFailure;
        rec_.summary.message = failure_message(flag, tc);
      }
      // Keep the last successful state (y holds it at tc), and the quadratures there when
      // CVODES can give them; otherwise those of the last return.
      std::copy(NV_DATA_S(y_), NV_DATA_S(y_) + nx_, rec_.x.begin());
      if (nq_ > 0 && CVodeGetQuadDky(mem_, tc, 0, q_) == CV_SUCCESS)
        std::copy(NV_DATA_S(q_), NV_DATA_S(q_) + nq_, rec_.q.begin());
      t = tc;
      break;
    }
    t = tret;
    bad_component_ = -1;  // any non-finite evaluation before this return was recovered from
    sliding_fail_time_ = -1.0;
    std::copy(NV_DATA_S(y_), NV_DATA_S(y_) + nx_, rec_.x.begin());
    if (nq_ > 0) {
      double tq = t;
      CVodeGetQuad(mem_, &tq, q_);
      std::copy(NV_DATA_S(q_), NV_DATA_S(q_) + nq_, rec_.q.begin());
    }

    if (flag == CV_ROOT_RETURN) {
      check(CVodeGetRootInfo(mem_, rootsfound_.data()), "CVodeGetRootInfo");
      rec_.handle_roots(t, rootsfound_.data());
      if (rec_.summary.status != Status::Ok) break;
      if (t >= tf - 1e-14 * std::max(1.0, std::abs(tf))) { done = true; break; }  // a root at t_f
      // Restart even after a pure re-detection: the reinitialised root check deactivates a
      // root function that is exactly zero at the new initial point until it moves away,
      // instead of failing with "root found at and very near t" (SUNDIALS issue 722).
      reinit(t);
    } else {
      // CV_SUCCESS at t_target or CV_TSTOP_RETURN at t_stop (handled at the loop's top).
      if (t >= t_out) rec_.emit_output(t);
      if (t >= tf - 1e-14 * std::max(1.0, std::abs(tf))) done = true;
    }
    // Limits.
    if (stop_requested() && rec_.summary.status == Status::Ok) {
      rec_.summary.status = Status::Interrupted;
      rec_.summary.message = "interrupted by signal " + std::to_string(stop_requested()) +
                             " at t = " + std::to_string(t) + " s";
    }
    long steps_now = 0;
    CVodeGetNumSteps(mem_, &steps_now);
    if (rec_.summary.stats.steps + steps_now > opts_.max_steps) {
      rec_.summary.status = Status::StepLimit;
      rec_.summary.message = "step limit of " + std::to_string(opts_.max_steps) + " reached at t = " + std::to_string(t);
    }
    if (opts_.max_wall_seconds > 0) {
      const double w = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      if (w > opts_.max_wall_seconds) {
        rec_.summary.status = Status::WallLimit;
        rec_.summary.message = "wall-time limit of " + std::to_string(opts_.max_wall_seconds) + " s reached at t = " + std::to_string(t);
      }
    }
  }
  if (integrated_) accumulate_stats();
  if (sampled) {
    sys_.set_held(true);
    if (rec_.summary.status == Status::Ok) sys_.sample_commit(rec_.x.data());  // z at t_f
  }
  rec_.finish(t);
  rec_.summary.stats.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (warnings_ > 0 && rec_.summary.message.empty() && !last_warning_.empty())
    rec_.summary.message = std::to_string(warnings_) + " CVODES warning(s), last: " + last_warning_;
  if (sampled) sys_.set_held(false);
  return std::move(rec_.summary);
}

}  // namespace

Summary integrate_cvodes(HybridSystem& sys, const Options& opts, Observer* obs) {
  CvodesRun run(sys, opts, obs);
  return run.run();
}

}  // namespace settle::solver
