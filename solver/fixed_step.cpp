// settle/solver: explicit Euler and classical RK4 over the whole closed loop at a fixed step,
// the Simulink ode1/ode4 settings (SOLVER.md, "Fixed-step"). As in Simulink without
// zero-crossing detection, every piecewise function takes its branch from the state at each
// stage; no event is located. Branch changes between steps are counted as unlocated events.
#include <cmath>

#include "solver/internal.hpp"

namespace settle::solver {

namespace {

class FixedStep {
 public:
  FixedStep(HybridSystem& sys, const Options& opts, Observer* obs)
      : sys_(sys), opts_(opts), rec_(sys, opts, obs) {
    nx_ = sys.num_states();
    nq_ = sys.num_quadratures();
  }

  // Derivative of the augmented state [x; q] with branches from the state itself.
  int deriv(double t, const double* xa, double* da) {
    stage_sides_ = rec_.sides;
    sides_from_state(sys_, t, xa, stage_sides_, g_);
    int r = sys_.rhs(t, xa, stage_sides_.data(), da);
    if (r != 0) return r;
    r = sys_.quadrature_rhs(t, xa, stage_sides_.data(), da + nx_);
    if (r != 0) return r;
    for (std::size_t i = 0; i < nx_ + nq_; ++i)
      if (!std::isfinite(da[i])) { bad_ = static_cast<long>(i); return 1; }
    return 0;
  }

  Summary run() {
    const double wall0 = wall_clock_now();
    const double t0 = opts_.t0, tf = opts_.t_final, h = opts_.step;
    const std::size_t na = nx_ + nq_;
    std::vector<double> xa(na), k1(na), k2(na), k3(na), k4(na), tmp(na);
    auto pack = [&] {
      std::copy(rec_.x.begin(), rec_.x.end(), xa.begin());
      std::copy(rec_.q.begin(), rec_.q.end(), xa.begin() + nx_);
    };
    auto unpack = [&] {
      std::copy(xa.begin(), xa.begin() + nx_, rec_.x.begin());
      std::copy(xa.begin() + nx_, xa.end(), rec_.q.begin());
    };
    const long nsteps = static_cast<long>(std::ceil((tf - t0) / h - 1e-9));
    double t = t0;
    bool model_threw = false;
    // The model's exceptions end the run as a solver failure (model_exception_message), from
    // its first evaluation at t0 on.
    try {
      rec_.start(t0);
      rec_.emit(t0, 3);
      pack();
      for (long k = 0; k < nsteps && rec_.summary.status == Status::Ok; ++k) {
        const double tk = t0 + static_cast<double>(k) * h;
        const double hk = std::min(h, tf - tk);
        int r = 0;
        if (opts_.mode == Mode::Euler) {
          r = deriv(tk, xa.data(), k1.data());
          rec_.summary.stats.rhs_evals += 1;
          if (r == 0) for (std::size_t i = 0; i < na; ++i) xa[i] += hk * k1[i];
        } else {
          r = deriv(tk, xa.data(), k1.data());
          for (std::size_t i = 0; r == 0 && i < na; ++i) tmp[i] = xa[i] + 0.5 * hk * k1[i];
          if (r == 0) r = deriv(tk + 0.5 * hk, tmp.data(), k2.data());
          for (std::size_t i = 0; r == 0 && i < na; ++i) tmp[i] = xa[i] + 0.5 * hk * k2[i];
          if (r == 0) r = deriv(tk + 0.5 * hk, tmp.data(), k3.data());
          for (std::size_t i = 0; r == 0 && i < na; ++i) tmp[i] = xa[i] + hk * k3[i];
          if (r == 0) r = deriv(tk + hk, tmp.data(), k4.data());
          rec_.summary.stats.rhs_evals += 4;
          if (r == 0)
            for (std::size_t i = 0; i < na; ++i)
              xa[i] += hk / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if (r != 0) {
          rec_.summary.status = Status::SolverFailure;
          rec_.summary.message =
              "fixed-step " + std::string(to_string(opts_.mode)) + " failed at t = " +
              std::to_string(tk) + ": " +
              (bad_ >= 0 ? "non-finite derivative of " +
                               (bad_ < static_cast<long>(nx_) ? sys_.state_label(bad_)
                                                              : "quadrature " + std::to_string(bad_ - nx_))
                         : "right-hand side error " + std::to_string(r));
          break;
        }
        t = (k + 1 == nsteps) ? tf : tk + hk;
        ++rec_.summary.stats.steps;
        unpack();
        rec_.update_sides_fixed_step(t);
        rec_.emit_output(t);
        if (stop_requested()) {
          rec_.summary.status = Status::Interrupted;
          rec_.summary.message = "interrupted by signal " + std::to_string(stop_requested()) +
                                 " at t = " + std::to_string(t) + " s";
        }
        if (opts_.max_wall_seconds > 0 && rec_.summary.status == Status::Ok &&
            wall_clock_now() - wall0 > opts_.max_wall_seconds) {
          rec_.summary.status = Status::WallLimit;
          rec_.summary.message = wall_limit_message(opts_, t);
        }
        if (opts_.max_rhs_evals > 0 && rec_.summary.stats.rhs_evals >= opts_.max_rhs_evals && k + 1 < nsteps &&
            rec_.summary.status == Status::Ok) {
          rec_.summary.status = Status::StepLimit;
          rec_.summary.message = rhs_budget_message(opts_, t);
        }
        if (rec_.summary.stats.steps >= opts_.max_steps && k + 1 < nsteps) {
          rec_.summary.status = Status::StepLimit;
          rec_.summary.message = "step limit reached at t = " + std::to_string(t);
        }
      }
    } catch (const NotTheModel& e) {
      e.rethrow();  // SUNDIALS' or the row sink's: not a run of the model that failed
    } catch (...) {
      fail_with_model_exception(rec_, t);
      model_threw = true;
    }
    finish_guarded(rec_, t, model_threw);
    rec_.summary.stats.wall_seconds = wall_clock_now() - wall0;
    return std::move(rec_.summary);
  }

 private:
  HybridSystem& sys_;
  const Options& opts_;
  Recorder rec_;
  std::size_t nx_ = 0, nq_ = 0;
  std::vector<int> stage_sides_;
  std::vector<double> g_;
  long bad_ = -1;
};

}  // namespace

Summary integrate_fixed_step(HybridSystem& sys, const Options& opts, Observer* obs) {
  FixedStep fs(sys, opts, obs);
  return fs.run();
}

}  // namespace settle::solver
