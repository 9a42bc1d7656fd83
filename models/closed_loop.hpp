// settle/models: the closed loop (plant + reference + disturbance + controller) as one hybrid
// system for the solver. Components declare their states, signals and root functions; the
// loop assembles them (ARCHITECTURE.md).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "models/arm.hpp"
#include "models/layout.hpp"
#include "models/params.hpp"
#include "models/signals.hpp"
#include "solver/hybrid.hpp"

namespace settle::models {

// What a controller may read at one evaluation. The loop fills it once per evaluation.
struct LoopContext {
  double t = 0.0;
  int n = 0;
  VecN q, qd;                 // measured joint positions and velocities
  VecN qr, qr_d, qr_dd;       // reference and its exact derivatives (eq 46)
  MatN M_hat;                 // nominal inertia M-hat(q) = -B^{-1}
  VecN N_hat;                 // nominal N-hat(q, q') = C-hat q' + G-hat + f-hat_d q' + f-hat_s
  VecN qdd;                   // the true acceleration: valid in derivatives() only
  // Finite-time arrival held per joint (solver::RootSpec::hold): the highest level held (0:
  // none; Controller::arrival_levels()): the joint sits on that equilibrium, and every
  // fractional power of its arguments takes its value there (0).
  std::array<int, kMaxJoints> arrived{};
};

// The value sign() takes on a switch root's side: +-1 (the solver evaluates a sliding switch
// at both of its vertex modes, never in between), and 0 only where a digital controller
// samples a plant switch that sticks on its surface (sign(0) = 0).
inline double switch_sign(const int* sides, int root) { return static_cast<double>(sides[root]); }

// Root declarations go through this: the controller gets back its first root index.
struct RootTable {
  std::vector<solver::RootSpec> specs;
  int add(solver::RootSpec s) {
    specs.push_back(std::move(s));
    return static_cast<int>(specs.size()) - 1;
  }
};

// A controller: tau_c from the measurement and its own states. Adding a controller means
// implementing this interface; the integrator and the loop are untouched.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // Declare states, signals and roots (called once, before anything else).
  virtual void declare(Layout& states, Layout& signals, RootTable& roots) = 0;
  // Write the initial values of its own states into the full state vector x.
  virtual void initial_state(double* x) const = 0;
  // The commanded torque tau_c (before saturation). Keeps intermediate terms for signals().
  virtual void command(const LoopContext& c, const double* x, const int* sides, VecN& tau_c) = 0;
  // Derivatives of its own states, after command(), given the applied torque tau_m.
  virtual void derivatives(const LoopContext& c, const double* x, const int* sides,
                           const VecN& tau_c, const VecN& tau_m, double* xdot) = 0;
  // Values of its own roots (after command()), written at g[first_root...].
  virtual void root_values(const LoopContext& c, const double* x, const int* sides,
                           double* g) = 0;
  // Switch roots (RootSpec::filippov): g' of each of its switch roots, after derivatives()
  // at the same point, written at g[first_root...]; the others stay NaN (the solver's).
  virtual void root_rates(const LoopContext& c, const double* x, const int* sides, double* gdot) {}
  // Its declared signals from the last command()/derivatives(), written into the flat
  // signal vector.
  virtual void signals(double* out) const = 0;
  // The network's estimate of the lumped uncertainty F_d, where the controller has one.
  virtual bool estimate(VecN& F_hat) const { return false; }
  // The value of one of its vector signals ("e2", "s", "V1") after command(), for thresholds.
  virtual bool tracked(const std::string& name, VecN& v) const { return false; }
  // --- finite-time arrival (issue 12) ---------------------------------------------------
  // Nested equilibria of joint i that its reduced dynamics reach in finite time through
  // powers sig^p with p < 1, innermost last: level L = arrival_levels() is e1 = e1' = 0 with
  // the controller's own arguments of the joint at 0; a lower level holds only the
  // controller's own arguments (CFFOP's s reaches 0 first, through Xi, and e1, e2 follow
  // on s = 0). The loop declares one arrival root per joint and level; while one holds,
  // c.arrived[i] is the highest level held, and the controller evaluates the powers of that
  // level's arguments at 0 (at level L every power of the joint), and holds each of its
  // switches of joint i on e1'_i = 0 (g = e1'_i, rate e1''_i) rather than on its surface,
  // whose rate no longer depends on the switch there.
  virtual int arrival_levels() const { return 0; }
  // How far joint i is from level `level` in the controller's own arguments (|s_i|), after
  // command(); at level L the loop adds |e1_i| and |e1'_i|.
  virtual double arrival_distance(int i, int level) const { return 0.0; }
  // Put its own states of joint i on level `level`, given e1_i and e1'_i there (at level L
  // both 0): CFFOP's I_i = -e2_i makes s_i = 0.
  virtual void arrive(int i, int level, double e1, double e1d, double* x) const {}
  // |d/dt| of its own arguments of level `level` (|s_i'|) along the field xdot, given e1'_i
  // and e1''_i, after command() at the same point.
  virtual double arrival_rate(int i, int level, double e1d, double e1dd, const double* xdot) const { return 0.0; }

  // Sampled-data mode: the increment of its own states over one period h, from the
  // derivatives xdot at the sample (after command() and derivatives()), written into dx at
  // its own indices. Return false to get explicit Euler on all of them.
  virtual bool discrete_update(const LoopContext& c, const double* x, const int* sides,
                               const VecN& tau_c, const VecN& tau_m, const double* xdot,
                               double h, double* dx) const {
    return false;
  }
};

// Options of the loop that are not model parameters.
struct LoopOptions {
  bool power_zero_events = false;  // restart at zero crossings of fractional-power arguments
  std::vector<Threshold> thresholds;
  // A divergence criterion [rad]: the located |e1_i| = diverge_e1 ends the run as diverged
  // (solver::RootSpec::diverges); 0 = none.
  double diverge_e1 = 0.0;
  // Half-width of the finite-time arrival band in e1 [rad], e1' [rad/s] and the controller's
  // own arguments; 0: no arrival roots (data::simulate sets 1e3 atol, solver.arrival_level).
  double arrival_level = 0.0;
};

class ClosedLoop final : public solver::HybridSystem {
 public:
  ClosedLoop(const PlantParams& plant, std::unique_ptr<Reference> ref, Disturbance dist,
             std::unique_ptr<Controller> controller, const LoopOptions& opts = {});

  // --- solver::HybridSystem
  std::size_t num_states() const override { return static_cast<std::size_t>(states_.size()); }
  std::size_t num_quadratures() const override { return static_cast<std::size_t>(5 * n_); }
  const std::vector<solver::RootSpec>& roots() const override { return roots_.specs; }
  void initial_state(double t0, double* x) const override;
  std::string state_label(std::size_t i) const override { return states_.label(static_cast<int>(i)); }
  int rhs(double t, const double* x, const int* sides, double* xdot) override;
  int quadrature_rhs(double t, const double* x, const int* sides, double* qdot) override;
  void root_values(double t, const double* x, const int* sides, double* g) override;
  void root_rates(double t, const double* x, const int* sides, double* gdot) override;
  bool supports_sampling() const override { return true; }
  void sample(double t, double* x, const int* sides, double h) override;
  void sample_commit(double* x) override;
  void set_held(bool on) override { held_ = on; }
  bool arrive(int root, double t, double* x) override;
  double hold_rate(int root, double t, const double* x, const int* sides, const double* xdot) override;

  // --- recording
  const Layout& state_layout() const { return states_; }
  const Layout& signal_layout() const { return signals_; }
  // Every declared signal at (t, x) with the given sides (the held values in sampled mode).
  void signals(double t, const double* x, const int* sides, double* out);
  // Quadrature names: IAE[i], ITAE[i], ISV_tau_m[i], ISV_tau_c[i], T_sat[i] (time saturated).
  std::vector<std::string> quadrature_names() const;
  int joints() const { return n_; }
  const PlantParams& plant() const { return plant_; }
  // Total mechanical energy 1/2 q'^T M q' + P(q) of the true plant.
  double energy(const double* x) const;

 private:
  // Evaluate everything at (t, x, sides): context, tau_c, tau_m, and with want_derivs q''
  // and every state derivative. Cached: a repeated point costs nothing.
  void evaluate(double t, const double* x, const int* sides, bool want_derivs, double* xdot);
  // The context, tau_c and tau_m at (t, x, sides), recorded as the cached point.
  void evaluate_command(double t, const double* x, const int* sides);
  // The true plant's acceleration for an applied torque (eq 6), at the q of the last
  // evaluate_command() (its trig_).
  void plant_acceleration(double t, const VecN& qd, const VecN& tau_m, const int* sides, VecN& qdd) const;
  double coulomb_sign(int i, const int* sides) const;
  // The joint and level (1-based) of arrival root `root`; false when it is not one.
  bool arrival_of(int root, int* joint, int* level) const;

  PlantParams plant_;
  int n_;
  TwoLinkArm truth_, nominal_;
  std::unique_ptr<RobotModel> truth_any_, nominal_any_;  // any arm (PlantParams::truth_model); else the two-link arm
  TwoLinkArm::Trig trig_;  // of the q of the last evaluate_command()
  std::unique_ptr<Reference> reference_;
  Disturbance disturbance_;
  std::unique_ptr<Controller> controller_;
  LoopOptions opts_;
  Layout states_, signals_;
  RootTable roots_;
  int off_q_ = 0, off_qd_ = 0;
  int sig_qr_ = 0, sig_qr_d_ = 0, sig_qr_dd_ = 0, sig_e1_ = 0, sig_e1d_ = 0, sig_tau_c_ = 0,
      sig_tau_m_ = 0, sig_dtau_ = 0, sig_tau_c_sq_ = 0, sig_tau_m_sq_ = 0, sig_tau_d_ = 0, sig_Fd_ = 0, sig_Fhat_ = -1, sig_sat_ = 0,
      sig_qdd_ = 0, sig_energy_ = 0;
  int root_sat_ = 0;                 // 2 per joint: upper, lower
  int root_ref_ = -1;                // step reference: t - step_time
  std::vector<int> root_limit_;      // per joint: its q_upper root (q_lower follows), -1 when unlimited
  std::vector<int> root_coulomb_;    // per joint, -1 when no Coulomb friction
  int root_thr_ = -1;                // first threshold root
  int root_diverge_ = -1;            // first divergence root (one per joint), -1: none
  int root_arrival_ = -1;            // first arrival root (joint-major, one per level), -1 when none
  int arrival_levels_ = 0;
  // Evaluation workspace (no allocation in the right-hand side).
  LoopContext ctx_;
  VecN tau_c_, tau_m_, tau_d_, qdd_;
  MatN M_, C_;
  VecN G_;
  // Sampled-data mode: the held input and signals.
  bool held_ = false;
  VecN held_tau_c_, held_tau_m_;
  std::vector<double> held_signals_;
  std::vector<double> pending_;      // z_{k+1} - z_k of the controller states
  std::vector<double> rates_xdot_;   // root_rates() workspace
  bool have_held_ = false;
  // Cache of the last evaluation point: CVODES evaluates the quadrature integrands and the
  // root functions at the same (t, y) after each step; the controller runs once for both.
  bool cache_valid_ = false, cache_derivs_ = false, cache_held_ = false;
  double cache_t_ = 0.0;
  std::vector<double> cache_x_, cache_xdot_;
  std::vector<int> cache_sides_;
};

}  // namespace settle::models
