// settle/solver: the ARKODE backend: one-step Runge-Kutta methods (ARKStep), explicit tables
// of orders 3 to 8 and a diagonally implicit one with a Newton solve (dense or GMRES), with ARKODE's root
// finding and dense output.
//
// A one-step method keeps no history, so a restart at an event or a sample costs nothing but
// the step size, and the step is kept across it: the next step starts at the size the error
// control had planned, and the error test shrinks it where the field has changed. ARKODE has no
// quadratures: they are appended to the state and integrated, and error-controlled, with it
// (as CVODES does with CVodeSetQuadErrCon).
#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "solver/driver.hpp"

namespace settle::solver {
namespace {

class ArkodeDriver final : public Driver {
 public:
  using Driver::Driver;

  ~ArkodeDriver() override {
    if (mem_) ARKStepFree(&mem_);
    if (ls_) SUNLinSolFree(ls_);
    if (A_) SUNMatDestroy(A_);
    if (y_) N_VDestroy(y_);
    if (ele_) N_VDestroy(ele_);
    if (ewt_) N_VDestroy(ewt_);
    if (ctx_) SUNContext_Free(&ctx_);
  }

 private:
  static int f_cb(realtype t, N_Vector y, N_Vector yd, void* ud) {
    auto* self = static_cast<ArkodeDriver*>(ud);
    const double* x = NV_DATA_S(y);
    double* xd = NV_DATA_S(yd);
    return self->guarded(t, [&] {
      const int r = self->field(t, x, xd);
      if (r != 0 || self->nq_ == 0) return r;
      return self->rec_.quadrature(t, x, xd + self->nx_);
    });
  }
  static int g_cb(realtype t, N_Vector y, realtype* g, void* ud) {
    auto* self = static_cast<ArkodeDriver*>(ud);
    ++self->g_calls_;  // counted here: ARKODE's own count does not survive ARKStepReset
    return self->guarded(t, [&] {
      self->rec_.cv_roots(t, NV_DATA_S(y), g);
      return 0;
    });
  }
  static void err_cb(int code, const char*, const char* function, char* msg, void* ud) {
    static_cast<ArkodeDriver*>(ud)->error_message(code == ARK_WARNING, function, msg);
  }
  void check(int flag, const char* call) {
    if (flag < 0) throw NotTheModel(std::string(call) + " failed: " + flag_name(flag));
  }
  bool implicit() const { return opts_.method == Method::DIRK45; }

  const char* integrator_name() const override { return "ARKODE"; }
  std::string flag_name(int flag) const override {
    char* s = ARKStepGetReturnFlagName(flag);
    std::string out = s ? s : "unknown";
    std::free(s);
    return out;
  }
  bool too_much_work(int flag) const override { return flag == ARK_TOO_MUCH_WORK; }

  void load_state() {
    double* y = NV_DATA_S(y_);
    std::copy(rec_.x.begin(), rec_.x.end(), y);
    std::copy(rec_.q.begin(), rec_.q.end(), y + nx_);
  }

  void create(double t0) override {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create failed");
    const auto n = static_cast<sunindextype>(nx_ + nq_);
    y_ = N_VNew_Serial(n, ctx_);
    ele_ = N_VNew_Serial(n, ctx_);
    ewt_ = N_VNew_Serial(n, ctx_);
    load_state();
    mem_ = implicit() ? ARKStepCreate(nullptr, f_cb, t0, y_, ctx_) : ARKStepCreate(f_cb, nullptr, t0, y_, ctx_);
    if (!mem_) throw std::runtime_error("ARKStepCreate failed");
    check(ARKStepSetErrHandlerFn(mem_, err_cb, this), "ARKStepSetErrHandlerFn");
    check(ARKStepSetUserData(mem_, this), "ARKStepSetUserData");
    check(ARKStepSStolerances(mem_, opts_.rtol, opts_.atol), "ARKStepSStolerances");
    if (opts_.max_step > 0) check(ARKStepSetMaxStep(mem_, opts_.max_step), "ARKStepSetMaxStep");
    // A step kept across a restart can be far too long where the field jumped (a sampled
    // torque of 1e4 N m; verner56 at rtol 1e-12 where a released arrival sends s back through
    // 0 at once): allow the error test enough failures (each cuts h by 0.3 or more) to come
    // down from it instead of failing after ARKODE's default 7.
    check(ARKStepSetMaxErrTestFails(mem_, 20), "ARKStepSetMaxErrTestFails");
    switch (opts_.method) {
      case Method::BS23: check(ARKStepSetTableNum(mem_, ARKODE_DIRK_NONE, ARKODE_BOGACKI_SHAMPINE_4_2_3), "ARKStepSetTableNum"); break;
      case Method::DP45: check(ARKStepSetTableNum(mem_, ARKODE_DIRK_NONE, ARKODE_DORMAND_PRINCE_7_4_5), "ARKStepSetTableNum"); break;
      case Method::Verner56: check(ARKStepSetTableNum(mem_, ARKODE_DIRK_NONE, ARKODE_VERNER_8_5_6), "ARKStepSetTableNum"); break;
      case Method::DIRK45: {
        check(ARKStepSetTableNum(mem_, ARKODE_ARK548L2SA_DIRK_8_4_5, ARKODE_ERK_NONE), "ARKStepSetTableNum");
        ls_ = make_linear_solver(opts_.linear_solver_for(nx_ + nq_), y_, ctx_, &A_);
        check(ARKStepSetLinearSolver(mem_, ls_, A_), "ARKStepSetLinearSolver");
        break;  // no Jacobian function: ARKODE's difference quotients of the same field
      }
      default: throw std::logic_error("not an ARKODE method");
    }
  }

  void restart(double t) override {
    // The step the error control had planned next; ARKODE estimates one when it is 0.
    // Measured (docs/performance.md): sampled-data Case 1 takes 10 012 steps and 90 k right-hand
    // sides with the kept step, 38 055 and 306 k with ARKODE's estimate at every sample.
    double h = 0.0;
    ARKStepGetCurrentStep(mem_, &h);
    check(ARKStepSetInitStep(mem_, std::isfinite(h) && h > 0 ? h : 0.0), "ARKStepSetInitStep");
    load_state();
    check(ARKStepReset(mem_, t, y_), "ARKStepReset");
  }

  void set_roots(std::size_t n) override {
    check(ARKStepRootInit(mem_, static_cast<int>(n), n > 0 ? g_cb : nullptr), "ARKStepRootInit");
    if (n > 0) check(ARKStepSetNoInactiveRootWarn(mem_), "ARKStepSetNoInactiveRootWarn");
  }

  void set_stop(double t_stop, long max_steps) override {
    check(ARKStepSetStopTime(mem_, t_stop), "ARKStepSetStopTime");
    check(ARKStepSetMaxNumSteps(mem_, max_steps), "ARKStepSetMaxNumSteps");
  }

  int advance(double t_target, double* tret) override {
    const int flag = ARKStepEvolve(mem_, t_target, y_, tret, ARK_NORMAL);
    if (flag < 0) return flag;
    return flag == ARK_ROOT_RETURN ? kRoot : kReached;
  }

  void read_state(double) override {
    const double* y = NV_DATA_S(y_);
    std::copy(y, y + nx_, rec_.x.begin());
    std::copy(y + nx_, y + nx_ + nq_, rec_.q.begin());
  }

  double read_failed_state() override {
    double tc = 0.0;
    ARKStepGetCurrentTime(mem_, &tc);
    read_state(tc);  // y holds the last successful state
    return tc;
  }

  void root_info(int* found) override { check(ARKStepGetRootInfo(mem_, found), "ARKStepGetRootInfo"); }

  // ARKStepReset keeps the counters: a segment's are the totals less those at its start.
  struct Counters {
    long steps = 0, nfe = 0, nfi = 0, etf = 0, nni = 0, ncf = 0, ng = 0, nje = 0, nfls = 0, nls = 0;
  };
  Counters read_counters() {
    Counters c;
    ARKStepGetNumSteps(mem_, &c.steps);
    ARKStepGetNumRhsEvals(mem_, &c.nfe, &c.nfi);
    ARKStepGetNumErrTestFails(mem_, &c.etf);
    c.ng = g_calls_;
    if (implicit()) {
      ARKStepGetNumNonlinSolvIters(mem_, &c.nni);
      ARKStepGetNumNonlinSolvConvFails(mem_, &c.ncf);
      ARKStepGetNumJacEvals(mem_, &c.nje);
      ARKStepGetNumLinRhsEvals(mem_, &c.nfls);
      ARKStepGetNumLinSolvSetups(mem_, &c.nls);
    }
    return c;
  }
  long segment_steps() override {
    long v = 0;
    ARKStepGetNumSteps(mem_, &v);
    return v - taken_.steps;
  }
  void accumulate_stats() override {
    const Counters c = read_counters();
    Statistics& s = rec_.summary.stats;
    s.steps += c.steps - taken_.steps;
    s.rhs_evals += (c.nfe + c.nfi) - (taken_.nfe + taken_.nfi);
    s.err_test_fails += c.etf - taken_.etf;
    s.root_evals += c.ng - taken_.ng;
    s.newton_iters += c.nni - taken_.nni;
    s.newton_conv_fails += c.ncf - taken_.ncf;
    s.jac_evals += c.nje - taken_.nje;
    s.rhs_evals_jac += c.nfls - taken_.nfls;
    s.lin_setups += c.nls - taken_.nls;
    taken_ = c;
  }

  long worst_component() override {
    if (ARKStepGetEstLocalErrors(mem_, ele_) != ARK_SUCCESS || ARKStepGetErrWeights(mem_, ewt_) != ARK_SUCCESS) return -1;
    return largest_weighted(NV_DATA_S(ele_), NV_DATA_S(ewt_));
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, ele_ = nullptr, ewt_ = nullptr;
  void* mem_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  Counters taken_;
  long g_calls_ = 0;
};

}  // namespace

std::unique_ptr<Driver> make_arkode_driver(HybridSystem& sys, const Options& opts, Observer* obs) {
  return std::make_unique<ArkodeDriver>(sys, opts, obs);
}

}  // namespace settle::solver
