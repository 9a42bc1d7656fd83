#include "models/closed_loop.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <fmt/format.h>

#include "models/functions.hpp"

namespace settle::models {

ClosedLoop::ClosedLoop(const PlantParams& plant, std::unique_ptr<Reference> ref, Disturbance dist,
                       std::unique_ptr<Controller> controller, const LoopOptions& opts)
    : plant_(plant),
      n_(plant.joints),
      truth_(plant.truth),
      nominal_(plant.nominal),
      reference_(std::move(ref)),
      disturbance_(std::move(dist)),
      controller_(std::move(controller)),
      opts_(opts) {
  if (plant.truth_model) {
    // Any arm: each loop evaluates its own copies (a model may hold workspace).
    truth_any_ = plant.truth_model->clone();
    nominal_any_ = (plant.nominal_model ? plant.nominal_model : plant.truth_model)->clone();
    if (truth_any_->joints() != n_ || nominal_any_->joints() != n_)
      throw std::invalid_argument("the arm models' joint count is not plant.joints");
  } else if (n_ != truth_.joints()) {
    throw std::invalid_argument("the two-link arm has 2 joints");
  }
  if (!controller_) throw std::invalid_argument("closed loop without a controller");
  if (!reference_) throw std::invalid_argument("closed loop without a reference");
  auto need = [&](const VecN& v, const char* what) {
    if (v.size() != n_) throw std::invalid_argument(std::string(what) + " must have one entry per joint");
  };
  need(plant_.tau_max, "plant.tau_max");
  need(plant_.q0, "plant.q0");
  need(plant_.qd0, "plant.qd0");
  for (auto* f : {&plant_.friction.viscous, &plant_.friction.coulomb,
                  &plant_.friction_nominal.viscous, &plant_.friction_nominal.coulomb})
    if (f->size() == 0) f->setZero(n_);
  off_q_ = states_.add("q", n_, 1, "rad", "joint positions (eq 6)");
  off_qd_ = states_.add("qd", n_, 1, "rad/s", "joint velocities (eq 6)");
  sig_qr_ = signals_.add("q_r", n_, 1, "rad", "reference (eq 46)");
  sig_qr_d_ = signals_.add("q_r_dot", n_, 1, "rad/s", "reference velocity (exact)");
  sig_qr_dd_ = signals_.add("q_r_ddot", n_, 1, "rad/s^2", "reference acceleration (exact)");
  sig_e1_ = signals_.add("e1", n_, 1, "rad", "tracking error e1 = q_r - q (eq 9)");
  sig_e1d_ = signals_.add("e1_dot", n_, 1, "rad/s", "error rate q_r' - q'");
  sig_tau_c_ = signals_.add("tau_c", n_, 1, "N m", "commanded torque (before saturation)");
  sig_tau_m_ = signals_.add("tau_m", n_, 1, "N m", "applied torque sat(tau_c) (eq 3, 11)");
  sig_dtau_ = signals_.add("delta_tau", n_, 1, "N m", "saturation depth tau_m - tau_c (eq 12)");
  // Squares of the torques: recorded as their mean over the sliding modes, they are the ISV
  // integrands of a sliding switch's chattering torque (the mean tau_m squared is not).
  sig_tau_c_sq_ = signals_.add("tau_c_sq", n_, 1, "N^2 m^2", "tau_c^2 (the ISV(tau_c) integrand; its mean over the modes while a switch slides)");
  sig_tau_m_sq_ = signals_.add("tau_m_sq", n_, 1, "N^2 m^2", "tau_m^2 (the ISV(tau_m) integrand; its mean over the modes while a switch slides)");
  sig_tau_d_ = signals_.add("tau_d", n_, 1, "N m", "external disturbance (eq 47)");
  sig_qdd_ = signals_.add("q_ddot", n_, 1, "rad/s^2", "true joint acceleration");
  sig_Fd_ = signals_.add("F_d", n_, 1, "rad/s^2",
                         "true lumped uncertainty M-hat^-1 (tau_m - N-hat) - q'' (MODEL.md §3)");
  sig_sat_ = signals_.add("saturated", n_, 1, "", "saturation branch per joint: -1 lower, 0 linear, +1 upper");
  sig_energy_ = signals_.add("energy", 1, 1, "J", "mechanical energy 1/2 q'^T M q' + P(q) of the true plant");
  root_sat_ = -1;
  for (int i = 0; i < n_; ++i) {
    const int a = roots_.add({"sat_upper", i, "tau_c - tau_max (upper saturation edge)"});
    roots_.add({"sat_lower", i, "tau_c + tau_max (lower saturation edge)"});
    if (i == 0) root_sat_ = a;
  }
  root_coulomb_.assign(n_, -1);
  for (int i = 0; i < n_; ++i) {
    if (plant_.friction.coulomb[i] != 0.0 || plant_.friction_nominal.coulomb[i] != 0.0) {
      // A switch of the plant: sticking is sliding on q'_i = 0 (static friction up to f_c
      // holds the joint while the other forces stay below it), located between samples too.
      solver::RootSpec r{"coulomb", i, "joint velocity (sign of Coulomb friction; sticking slides on q' = 0)"};
      r.plant = true;
      r.filippov = true;
      root_coulomb_[i] = roots_.add(r);
    }
  }
  if (reference_->has_step()) {
    // Monitored between samples too: the reference is not the controller's (IAE, e1).
    solver::RootSpec r{"ref_step", -1, "t - step_time (step reference)"};
    r.plant = true;
    root_ref_ = roots_.add(r);
  }
  root_limit_.assign(n_, -1);
  for (int i = 0; i < n_ && plant_.q_lower.size() == n_ && plant_.q_upper.size() == n_; ++i) {
    if (!std::isfinite(plant_.q_lower[i]) && !std::isfinite(plant_.q_upper[i])) continue;
    // Monitored between samples too: the position is the plant's.
    solver::RootSpec up{"q_upper", i, "q - q_max (joint position limit)"}, lo{"q_lower", i, "q - q_min (joint position limit)"};
    up.plant = lo.plant = true;
    up.terminal = lo.terminal = plant_.stop_at_limits;
    root_limit_[i] = roots_.add(up);
    roots_.add(lo);
  }
  controller_->declare(states_, signals_, roots_);
  arrival_levels_ = opts_.arrival_level > 0 ? controller_->arrival_levels() : 0;
  if (arrival_levels_ > 0) {
    root_arrival_ = static_cast<int>(roots_.specs.size());
    for (int i = 0; i < n_; ++i) {
      for (int l = 1; l <= arrival_levels_; ++l) {
        solver::RootSpec r = l == arrival_levels_
            ? solver::RootSpec{"arrival", i, "max(|e1|, |e1'|, controller's |s|) / level - 1 (finite-time arrival band; held on e1 = e1' = 0)"}
            : solver::RootSpec{"arrival_s", i, "controller's |s| / level - 1 (finite-time arrival of s; held on s = 0)"};
        r.hold = true;
        roots_.add(r);
      }
    }
  }
  root_thr_ = static_cast<int>(roots_.specs.size());
  for (const auto& th : opts_.thresholds) {
    const bool scalar = th.signal == "V1";
    if (th.signal != "e1" && th.signal != "e2" && th.signal != "s" && !scalar)
      throw std::invalid_argument("threshold signal must be e1, e2, s or V1 (got " + th.signal + ")");
    if (th.component < 0 || th.component >= (scalar ? 1 : n_) || !(th.level > 0))
      throw std::invalid_argument("threshold on " + th.signal + " needs a component index and a level > 0");
    solver::RootSpec r{"threshold_" + th.signal, th.component,
                       "|" + th.signal + "| - " + std::to_string(th.level) + " (verification level)"};
    r.plant = th.signal == "e1";  // e1 is the plant's and the reference's: located between samples
    roots_.add(r);
  }
  if (opts_.diverge_e1 > 0) {
    root_diverge_ = static_cast<int>(roots_.specs.size());
    for (int i = 0; i < n_; ++i) {
      solver::RootSpec r{"diverged", i, fmt::format("|e1| reached solver.diverge_e1 = {:g} rad", opts_.diverge_e1)};
      r.terminal = r.diverges = true;
      r.plant = true;  // e1 is the plant's: located between samples too
      roots_.add(r);
    }
  }
  if (const Block* b = signals_.find("F_hat")) sig_Fhat_ = b->offset;
  held_signals_.assign(signals_.size(), 0.0);
  rates_xdot_.assign(static_cast<std::size_t>(states_.size()), 0.0);
  tau_c_.setZero(n_);
  tau_m_.setZero(n_);
  held_tau_c_.setZero(n_);
  held_tau_m_.setZero(n_);
}

void ClosedLoop::initial_state(double t0, double* x) const {
  for (int i = 0; i < states_.size(); ++i) x[i] = 0.0;
  for (int i = 0; i < n_; ++i) {
    x[off_q_ + i] = plant_.q0[i];
    x[off_qd_ + i] = plant_.qd0[i];
  }
  controller_->initial_state(x);
}

double ClosedLoop::coulomb_sign(int i, const int* sides) const {
  if (root_coulomb_[i] < 0) return 0.0;
  return switch_sign(sides, root_coulomb_[i]);
}

void ClosedLoop::plant_acceleration(double t, const VecN& qd, const VecN& tau_m, const int* sides,
                                    VecN& qdd) const {
  MatN M, C;
  VecN G, tau_d, rhs(n_);
  if (truth_any_) {
    VecN h;  // C q' + G
    truth_any_->mass(ctx_.q, M);
    truth_any_->bias(ctx_.q, qd, h);
    disturbance_.eval(t, tau_d);
    for (int i = 0; i < n_; ++i)
      rhs[i] = tau_m[i] - h[i] - plant_.friction.viscous[i] * qd[i] -
               plant_.friction.coulomb[i] * coulomb_sign(i, sides) - tau_d[i];
    qdd = M.llt().solve(rhs);  // eq 6
    return;
  }
  truth_.mass(trig_, M);
  truth_.coriolis(trig_, qd, C);
  truth_.gravity(trig_, G);
  disturbance_.eval(t, tau_d);
  for (int i = 0; i < n_; ++i) {
    rhs[i] = tau_m[i] - G[i] - plant_.friction.viscous[i] * qd[i] -
             plant_.friction.coulomb[i] * coulomb_sign(i, sides) - tau_d[i];
  }
  rhs.noalias() -= C * qd;
  qdd = M.llt().solve(rhs);  // eq 6
}

void ClosedLoop::evaluate(double t, const double* x, const int* sides, bool want_derivs,
                          double* xdot) {
  const std::size_t nx = static_cast<std::size_t>(states_.size()), nr = roots_.specs.size();
  const bool same_point = cache_valid_ && cache_t_ == t && cache_held_ == held_ &&
                          std::equal(x, x + nx, cache_x_.begin()) &&
                          std::equal(sides, sides + nr, cache_sides_.begin());
  if (same_point && (!want_derivs || cache_derivs_)) {
    if (want_derivs) std::copy(cache_xdot_.begin(), cache_xdot_.end(), xdot);
    return;
  }
  // A point whose command is cached (root values, then the right-hand side at the same
  // point, as the fixed-step stages do) only needs its derivatives.
  if (!same_point) evaluate_command(t, x, sides);
  if (!want_derivs) return;
  plant_acceleration(t, ctx_.qd, tau_m_, sides, qdd_);
  ctx_.qdd = qdd_;
  for (int i = 0; i < n_; ++i) {
    xdot[off_q_ + i] = ctx_.qd[i];
    xdot[off_qd_ + i] = qdd_[i];
  }
  if (held_) {
    for (int i = 2 * n_; i < states_.size(); ++i) xdot[i] = 0.0;
  } else {
    controller_->derivatives(ctx_, x, sides, tau_c_, tau_m_, xdot);
  }
  cache_derivs_ = true;
  cache_xdot_.assign(xdot, xdot + nx);
}

void ClosedLoop::evaluate_command(double t, const double* x, const int* sides) {
  const std::size_t nx = static_cast<std::size_t>(states_.size()), nr = roots_.specs.size();
  ctx_.t = t;
  ctx_.n = n_;
  ctx_.q = Eigen::Map<const Eigen::VectorXd>(x + off_q_, n_);
  ctx_.qd = Eigen::Map<const Eigen::VectorXd>(x + off_qd_, n_);
  reference_->eval(t, ctx_.qr, ctx_.qr_d, ctx_.qr_dd, root_ref_ >= 0 && sides[root_ref_] > 0);
  for (int i = 0; i < n_; ++i) {
    int held = 0;
    for (int l = 1; l <= arrival_levels_; ++l)
      if (sides[root_arrival_ + i * arrival_levels_ + l - 1] < 0) held = l;
    ctx_.arrived[static_cast<std::size_t>(i)] = held;
  }
  if (nominal_any_) {
    nominal_any_->mass(ctx_.q, ctx_.M_hat);
    nominal_any_->bias(ctx_.q, ctx_.qd, ctx_.N_hat);  // C-hat q' + G-hat
    G_.setZero(n_);
  } else {
    trig_ = TwoLinkArm::trig(ctx_.q);  // shared by the nominal and the true arm (same q)
    nominal_.mass(trig_, ctx_.M_hat);
    nominal_.coriolis(trig_, ctx_.qd, C_);
    nominal_.gravity(trig_, G_);
    ctx_.N_hat.noalias() = C_ * ctx_.qd;
  }
  for (int i = 0; i < n_; ++i) {
    ctx_.N_hat[i] += G_[i] + plant_.friction_nominal.viscous[i] * ctx_.qd[i] +
                     plant_.friction_nominal.coulomb[i] * coulomb_sign(i, sides);
  }
  if (held_) {
    tau_c_ = held_tau_c_;
    tau_m_ = held_tau_m_;
  } else {
    controller_->command(ctx_, x, sides, tau_c_);
    for (int i = 0; i < n_; ++i) {
      tau_m_[i] = sat_branch(tau_c_[i], plant_.tau_max[i], sides[root_sat_ + 2 * i],
                             sides[root_sat_ + 2 * i + 1]);
    }
  }
  cache_valid_ = true;
  cache_t_ = t;
  cache_held_ = held_;
  cache_derivs_ = false;
  cache_x_.assign(x, x + nx);
  cache_sides_.assign(sides, sides + nr);
}

int ClosedLoop::rhs(double t, const double* x, const int* sides, double* xdot) {
  evaluate(t, x, sides, true, xdot);
  return 0;
}

int ClosedLoop::quadrature_rhs(double t, const double* x, const int* sides, double* qdot) {
  evaluate(t, x, sides, false, nullptr);
  for (int i = 0; i < n_; ++i) {
    const double ae = std::abs(ctx_.qr[i] - ctx_.q[i]);
    qdot[i] = ae;                                   // IAE
    qdot[n_ + i] = t * ae;                          // ITAE
    qdot[2 * n_ + i] = tau_m_[i] * tau_m_[i];       // ISV of the applied torque
    qdot[3 * n_ + i] = tau_c_[i] * tau_c_[i];       // ISV of the commanded torque
    // Time saturated: the branch indicator, piecewise constant between events.
    const bool satd = held_ ? std::abs(tau_m_[i]) >= plant_.tau_max[i]
                            : (sides[root_sat_ + 2 * i] > 0 || sides[root_sat_ + 2 * i + 1] < 0);
    qdot[4 * n_ + i] = satd ? 1.0 : 0.0;
  }
  return 0;
}

void ClosedLoop::root_values(double t, const double* x, const int* sides, double* g) {
  evaluate(t, x, sides, false, nullptr);
  for (int i = 0; i < n_; ++i) {
    g[root_sat_ + 2 * i] = tau_c_[i] - plant_.tau_max[i];
    g[root_sat_ + 2 * i + 1] = tau_c_[i] + plant_.tau_max[i];
    if (root_coulomb_[i] >= 0) g[root_coulomb_[i]] = ctx_.qd[i];
  }
  if (root_ref_ >= 0) g[root_ref_] = t - reference_->step_time();
  for (int i = 0; i < n_; ++i)
    if (root_limit_[i] >= 0) {
      // An infinite side never crosses (its g keeps one sign).
      g[root_limit_[i]] = std::isfinite(plant_.q_upper[i]) ? ctx_.q[i] - plant_.q_upper[i] : -1.0;
      g[root_limit_[i] + 1] = std::isfinite(plant_.q_lower[i]) ? ctx_.q[i] - plant_.q_lower[i] : 1.0;
    }
  for (int i = 0; i < n_ && arrival_levels_ > 0; ++i) {
    for (int l = 1; l <= arrival_levels_; ++l) {
      double d = controller_->arrival_distance(i, l);
      if (l == arrival_levels_) d = std::max({d, std::abs(ctx_.qr[i] - ctx_.q[i]), std::abs(ctx_.qr_d[i] - ctx_.qd[i])});
      g[root_arrival_ + i * arrival_levels_ + l - 1] = d / opts_.arrival_level - 1.0;
    }
  }
  VecN v;
  for (std::size_t k = 0; k < opts_.thresholds.size(); ++k) {
    const auto& th = opts_.thresholds[k];
    double val = 0.0;
    if (th.signal == "e1") val = ctx_.qr[th.component] - ctx_.q[th.component];
    else if (controller_->tracked(th.signal, v)) val = v[th.component];
    g[root_thr_ + static_cast<int>(k)] = std::abs(val) - th.level;
  }
  for (int i = 0; i < n_ && root_diverge_ >= 0; ++i)
    g[root_diverge_ + i] = std::abs(ctx_.qr[i] - ctx_.q[i]) - opts_.diverge_e1;
  controller_->root_values(ctx_, x, sides, g);
}

void ClosedLoop::root_rates(double t, const double* x, const int* sides, double* gdot) {
  evaluate(t, x, sides, true, rates_xdot_.data());
  for (int i = 0; i < n_; ++i)
    if (root_coulomb_[i] >= 0) gdot[root_coulomb_[i]] = qdd_[i];  // g = q'_i
  if (root_ref_ >= 0) gdot[root_ref_] = 1.0;                     // g = t - t_s
  controller_->root_rates(ctx_, x, sides, gdot);
}

bool ClosedLoop::arrival_of(int root, int* joint, int* level) const {
  const int k = root - root_arrival_;
  if (root_arrival_ < 0 || k < 0 || k >= n_ * arrival_levels_) return false;
  *joint = k / arrival_levels_;
  *level = k % arrival_levels_ + 1;
  return true;
}

bool ClosedLoop::arrive(int root, double t, double* x) {
  int i = 0, level = 0;
  if (!arrival_of(root, &i, &level)) return false;
  VecN qr, qr_d, qr_dd;
  reference_->eval(t, qr, qr_d, qr_dd, root_ref_ >= 0 && t >= reference_->step_time());
  if (level == arrival_levels_) {
    x[off_q_ + i] = qr[i];       // e1_i = 0
    x[off_qd_ + i] = qr_d[i];    // e1'_i = 0
  }
  controller_->arrive(i, level, qr[i] - x[off_q_ + i], qr_d[i] - x[off_qd_ + i], x);
  cache_valid_ = false;
  return true;
}

double ClosedLoop::hold_rate(int root, double t, const double* x, const int* sides, const double* xdot) {
  int i = 0, level = 0;
  if (!arrival_of(root, &i, &level)) return std::numeric_limits<double>::quiet_NaN();
  evaluate(t, x, sides, false, nullptr);
  const double e1d = ctx_.qr_d[i] - ctx_.qd[i], e1dd = ctx_.qr_dd[i] - xdot[off_qd_ + i];
  double r = controller_->arrival_rate(i, level, e1d, e1dd, xdot);
  if (level == arrival_levels_) r = std::max({r, std::abs(e1d), std::abs(e1dd)});
  return r / opts_.arrival_level;
}

void ClosedLoop::sample(double t, double* x, const int* sides, double h) {
  cache_valid_ = false;
  const bool was = held_;
  held_ = false;
  std::vector<double> xdot(states_.size(), 0.0);
  evaluate(t, x, sides, true, xdot.data());
  held_tau_c_ = tau_c_;
  held_tau_m_ = tau_m_;
  controller_->signals(held_signals_.data());
  have_held_ = true;
  // The controller's own states advance by one step of its discrete update (explicit Euler
  // unless the controller says otherwise), applied at the next sample.
  pending_.assign(states_.size(), 0.0);
  if (!controller_->discrete_update(ctx_, x, sides, tau_c_, tau_m_, xdot.data(), h, pending_.data()))
    for (int i = 2 * n_; i < states_.size(); ++i) pending_[i] = h * xdot[i];
  held_ = was;
  cache_valid_ = false;
}

void ClosedLoop::sample_commit(double* x) {
  for (std::size_t i = 0; i < pending_.size(); ++i) x[i] += pending_[i];
  pending_.clear();
  cache_valid_ = false;
}

void ClosedLoop::signals(double t, const double* x, const int* sides, double* out) {
  std::vector<double> xdot(states_.size(), 0.0);
  evaluate(t, x, sides, true, xdot.data());
  for (int i = 0; i < signals_.size(); ++i) out[i] = 0.0;
  if (held_ && have_held_) {
    for (int i = 0; i < signals_.size(); ++i) out[i] = held_signals_[i];
  } else {
    controller_->signals(out);
  }
  VecN tau_d;
  disturbance_.eval(t, tau_d);
  const VecN Fd = ctx_.M_hat.llt().solve(tau_m_ - ctx_.N_hat) - qdd_;  // MODEL.md §3
  for (int i = 0; i < n_; ++i) {
    out[sig_qr_ + i] = ctx_.qr[i];
    out[sig_qr_d_ + i] = ctx_.qr_d[i];
    out[sig_qr_dd_ + i] = ctx_.qr_dd[i];
    out[sig_e1_ + i] = ctx_.qr[i] - ctx_.q[i];
    out[sig_e1d_ + i] = ctx_.qr_d[i] - ctx_.qd[i];
    out[sig_tau_c_ + i] = tau_c_[i];
    out[sig_tau_m_ + i] = tau_m_[i];
    out[sig_dtau_ + i] = tau_m_[i] - tau_c_[i];
    out[sig_tau_c_sq_ + i] = tau_c_[i] * tau_c_[i];
    out[sig_tau_m_sq_ + i] = tau_m_[i] * tau_m_[i];
    out[sig_tau_d_ + i] = tau_d[i];
    out[sig_qdd_ + i] = qdd_[i];
    out[sig_Fd_ + i] = Fd[i];
    const int up = sides[root_sat_ + 2 * i], lo = sides[root_sat_ + 2 * i + 1];
    out[sig_sat_ + i] = held_ ? (tau_m_[i] >= plant_.tau_max[i] ? 1.0 : (tau_m_[i] <= -plant_.tau_max[i] ? -1.0 : 0.0))
                              : (up > 0 ? 1.0 : (lo < 0 ? -1.0 : 0.0));
  }
  out[sig_energy_] = energy(x);
}

double ClosedLoop::energy(const double* x) const {
  const VecN q = Eigen::Map<const Eigen::VectorXd>(x + off_q_, n_);
  const VecN qd = Eigen::Map<const Eigen::VectorXd>(x + off_qd_, n_);
  MatN M;
  const RobotModel& arm = truth_any_ ? *truth_any_ : static_cast<const RobotModel&>(truth_);
  arm.mass(q, M);
  return 0.5 * qd.dot(M * qd) + arm.potential(q);
}

std::vector<std::string> ClosedLoop::quadrature_names() const {
  std::vector<std::string> out;
  for (const char* k : {"IAE", "ITAE", "ISV_tau_m", "ISV_tau_c", "T_sat"})
    for (int i = 0; i < n_; ++i) out.push_back(std::string(k) + "[" + std::to_string(i) + "]");
  return out;
}

}  // namespace settle::models
