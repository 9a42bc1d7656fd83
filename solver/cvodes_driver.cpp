// settle/solver: the CVODES backend (BDF + Newton, dense or GMRES, Adams + fixed point),
// with CVODES' own quadratures.
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "solver/driver.hpp"

namespace settle::solver {
namespace {

class CvodesDriver final : public Driver {
 public:
  using Driver::Driver;

  ~CvodesDriver() override {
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

 private:
  static int f_cb(realtype t, N_Vector y, N_Vector yd, void* ud) {
    auto* self = static_cast<CvodesDriver*>(ud);
    return self->guarded(t, [&] { return self->field(t, NV_DATA_S(y), NV_DATA_S(yd)); });
  }
  static int fq_cb(realtype t, N_Vector y, N_Vector qd, void* ud) {
    auto* self = static_cast<CvodesDriver*>(ud);
    return self->guarded(t, [&] { return self->rec_.quadrature(t, NV_DATA_S(y), NV_DATA_S(qd)); });
  }
  static int g_cb(realtype t, N_Vector y, realtype* g, void* ud) {
    auto* self = static_cast<CvodesDriver*>(ud);
    return self->guarded(t, [&] {
      self->rec_.cv_roots(t, NV_DATA_S(y), g);
      return 0;
    });
  }
  static void err_cb(int code, const char*, const char* function, char* msg, void* ud) {
    static_cast<CvodesDriver*>(ud)->error_message(code == CV_WARNING, function, msg);
  }
  void check(int flag, const char* call) {
    if (flag < 0) throw NotTheModel(std::string(call) + " failed: " + flag_name(flag));
  }

  const char* integrator_name() const override { return "CVODES"; }
  std::string flag_name(int flag) const override {
    char* s = CVodeGetReturnFlagName(flag);
    std::string out = s ? s : "unknown";
    std::free(s);
    return out;
  }
  bool too_much_work(int flag) const override { return flag == CV_TOO_MUCH_WORK; }

  void create(double t0) override {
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
      ls_ = make_linear_solver(opts_.linear_solver_for(nx_), y_, ctx_, &A_);
      check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
      // No Jacobian function: CVODES' difference quotients of the same right-hand side (the
      // whole Jacobian for dense, Jacobian-vector products for GMRES).
    } else {
      nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
      if (!nls_) throw std::runtime_error("fixed-point nonlinear solver creation failed");
      check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    }
    if (nq_ > 0) {
      q_ = N_VNew_Serial(static_cast<sunindextype>(nq_), ctx_);
      std::copy(rec_.q.begin(), rec_.q.end(), NV_DATA_S(q_));
      check(CVodeQuadInit(mem_, fq_cb, q_), "CVodeQuadInit");
      check(CVodeQuadSStolerances(mem_, opts_.rtol, opts_.atol), "CVodeQuadSStolerances");
      check(CVodeSetQuadErrCon(mem_, SUNTRUE), "CVodeSetQuadErrCon");
    }
  }

  void restart(double t) override {
    std::copy(rec_.x.begin(), rec_.x.end(), NV_DATA_S(y_));
    check(CVodeReInit(mem_, t, y_), "CVodeReInit");
    if (nq_ > 0) {
      std::copy(rec_.q.begin(), rec_.q.end(), NV_DATA_S(q_));
      check(CVodeQuadReInit(mem_, q_), "CVodeQuadReInit");
    }
  }

  void set_roots(std::size_t n) override {
    check(CVodeRootInit(mem_, static_cast<int>(n), n > 0 ? g_cb : nullptr), "CVodeRootInit");
    if (n > 0) check(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
  }

  void set_stop(double t_stop, long max_steps) override {
    check(CVodeSetStopTime(mem_, t_stop), "CVodeSetStopTime");
    check(CVodeSetMaxNumSteps(mem_, max_steps), "CVodeSetMaxNumSteps");
  }

  int advance(double t_target, double* tret) override {
    const int flag = CVode(mem_, t_target, y_, tret, CV_NORMAL);
    if (flag < 0) return flag;
    return flag == CV_ROOT_RETURN ? kRoot : kReached;
  }

  void read_state(double t) override {
    std::copy(NV_DATA_S(y_), NV_DATA_S(y_) + nx_, rec_.x.begin());
    if (nq_ > 0) {
      double tq = t;
      CVodeGetQuad(mem_, &tq, q_);
      std::copy(NV_DATA_S(q_), NV_DATA_S(q_) + nq_, rec_.q.begin());
    }
  }

  double read_failed_state() override {
    // y holds the last successful state at tc; the quadratures there when CVODES can give
    // them, otherwise those of the last return.
    double tc = 0.0;
    CVodeGetCurrentTime(mem_, &tc);
    std::copy(NV_DATA_S(y_), NV_DATA_S(y_) + nx_, rec_.x.begin());
    if (nq_ > 0 && CVodeGetQuadDky(mem_, tc, 0, q_) == CV_SUCCESS)
      std::copy(NV_DATA_S(q_), NV_DATA_S(q_) + nq_, rec_.q.begin());
    return tc;
  }

  void root_info(int* found) override { check(CVodeGetRootInfo(mem_, found), "CVodeGetRootInfo"); }

  long segment_steps() override {
    long v = 0;
    CVodeGetNumSteps(mem_, &v);
    return v;
  }

  void accumulate_stats() override {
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

  long worst_component() override {
    if (CVodeGetEstLocalErrors(mem_, ele_) != CV_SUCCESS || CVodeGetErrWeights(mem_, ewt_) != CV_SUCCESS) return -1;
    return largest_weighted(NV_DATA_S(ele_), NV_DATA_S(ewt_));
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, q_ = nullptr, ele_ = nullptr, ewt_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
};

}  // namespace

std::unique_ptr<Driver> make_cvodes_driver(HybridSystem& sys, const Options& opts, Observer* obs) {
  return std::make_unique<CvodesDriver>(sys, opts, obs);
}

}  // namespace settle::solver
