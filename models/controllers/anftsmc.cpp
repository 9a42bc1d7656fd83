// settle/models: the ANFTSMC baseline of the paper's Case 1 (BASELINES.md, after ref. [34],
// Boukattaya et al.): adaptive nonsingular fast terminal sliding mode control.
//
//   e = q - q_r (note the sign), x = [e; e'],
//   s = e + k1 sig^lambda1(e) + k2 sig^lambda2(e'),          lambda1 > lambda2, 1 < lambda2 < 2
//   tau = M-hat (q_r'' - (1/(k2 lambda2)) sig^(2-lambda2)(e') (1 + k1 lambda1 |e|^(lambda1-1))
//                - rho sign(s)) + N-hat,
//   rho = k0-hat + k1-hat ||x|| + k2-hat ||x||^2,   k_j-hat' = gamma_j ||s|| ||x||^j.
//
// Under the nominal model s' = -k2 lambda2 |e'|^(lambda2-1) rho sign(s). sign(s_i) is a
// Filippov switch per joint (SOLVER.md item 4).
#include <cmath>
#include <stdexcept>

#include "models/controllers/fnitsm.hpp"
#include "models/functions.hpp"
#include "models/registry.hpp"

namespace settle::models {
namespace {

class Anftsmc final : public Controller {
 public:
  Anftsmc(const AnftsmcParams& p, int n) : p_(p), n_(n) {
    if (!(p.lambda2 > 1 && p.lambda2 < 2 && p.lambda1 > p.lambda2))
      throw std::invalid_argument("controller.anftsmc needs 1 < lambda2 < 2 and lambda1 > lambda2");
    if (!(p.k1 > 0 && p.k2 > 0)) throw std::invalid_argument("controller.anftsmc needs k1, k2 > 0");
  }

  std::string name() const override { return "anftsmc"; }

  void declare(Layout& st, Layout& sg, RootTable& roots) override {
    off_k_ = st.add("rho_hat", 3, 1, "", "ANFTSMC adaptive gains k0-hat, k1-hat, k2-hat of rho");
    sg_e_ = sg.add("e", n_, 1, "rad", "ANFTSMC error e = q - q_r");
    sg_s_ = sg.add("s", n_, 1, "rad", "ANFTSMC surface s = e + k1 sig^lambda1(e) + k2 sig^lambda2(e')");
    sg_rho_ = sg.add("rho", 1, 1, "rad/s^2", "switching gain rho = k0-hat + k1-hat ||x|| + k2-hat ||x||^2");
    sg_sign_ = sg.add("sign_s", n_, 1, "", "value of sign(s): the side, or its mean over the sliding modes (the weight lambda_i) while s_i slides");
    sg_sw_ = sg.add("tau_sw", n_, 1, "N m", "switching torque -M-hat rho sign(s)");
    sg_sdot_ = sg.add("s_dot", n_, 1, "rad/s", "s' = e' (1 + k1 lambda1 |e|^(lambda1-1)) + k2 lambda2 |e'|^(lambda2-1) e'', exact");
    r_sign_ = static_cast<int>(roots.specs.size());
    for (int i = 0; i < n_; ++i) {
      solver::RootSpec r{"sign", i, "s_i (sign(s) of the switching law; Filippov sliding on s_i = 0)"};
      r.filippov = true;
      roots.add(r);
    }
  }

  void initial_state(double* x) const override {
    for (int j = 0; j < 3; ++j) x[off_k_ + j] = p_.khat0[j];
  }

  void command(const LoopContext& c, const double* x, const int* sides, VecN& tau_c) override {
    const double k1 = p_.k1, k2 = p_.k2, l1 = p_.lambda1, l2 = p_.lambda2;
    e_ = c.q - c.qr;
    ed_ = c.qd - c.qr_d;
    xn_ = std::sqrt(e_.squaredNorm() + ed_.squaredNorm());
    rho_ = x[off_k_] + x[off_k_ + 1] * xn_ + x[off_k_ + 2] * xn_ * xn_;
    s_.resize(n_); sign_.resize(n_); u_.resize(n_);
    for (int i = 0; i < n_; ++i) {
      s_[i] = e_[i] + k1 * sig(e_[i], l1) + k2 * sig(ed_[i], l2);
      sign_[i] = switch_sign(sides, r_sign_ + i);
      // Held on its arrival point (e = e' = 0): sig^(2 - lambda2)(e') takes its value there, 0.
      const double p = c.arrived[static_cast<std::size_t>(i)] >= 1 ? 0.0 : sig(ed_[i], 2.0 - l2);
      u_[i] = c.qr_dd[i] - p * (1.0 + k1 * l1 * std::pow(std::abs(e_[i]), l1 - 1.0)) / (k2 * l2) - rho_ * sign_[i];
    }
    tau_c.noalias() = c.M_hat * u_;
    tau_c += c.N_hat;
    tau_sw_.noalias() = c.M_hat * (-rho_ * sign_);
  }

  void derivatives(const LoopContext& c, const double*, const int*, const VecN&, const VecN&,
                   double* xdot) override {
    const double ns = s_.norm();
    for (int j = 0; j < 3; ++j) xdot[off_k_ + j] = p_.gamma[j] * ns * std::pow(xn_, j);
    sdot_.resize(n_);
    edd_.resize(n_);
    arrived_ = c.arrived;
    for (int i = 0; i < n_; ++i) {
      const double edd = c.qdd[i] - c.qr_dd[i];
      edd_[i] = edd;
      sdot_[i] = s_rate(i, ed_[i], edd);
    }
  }

  // A held joint's switch holds e' = 0: at e' = 0 the rate of s, k2 lambda2 |e'|^(lambda2-1) e'',
  // no longer depends on the switch.
  void root_values(const LoopContext& c, const double*, const int*, double* g) override {
    for (int i = 0; i < n_; ++i) g[r_sign_ + i] = c.arrived[static_cast<std::size_t>(i)] >= 1 ? ed_[i] : s_[i];
  }
  void root_rates(const LoopContext&, const double*, const int*, double* gdot) override {
    for (int i = 0; i < n_; ++i) gdot[r_sign_ + i] = arrived_[static_cast<std::size_t>(i)] >= 1 ? edd_[i] : sdot_[i];
  }

  // One level: s = 0 is the switch's sliding; the joint then arrives at e = e' = 0.
  int arrival_levels() const override { return 1; }
  double arrival_distance(int i, int) const override { return std::abs(s_[i]); }
  double arrival_rate(int i, int, double e1d, double e1dd, const double*) const override {
    return std::abs(s_rate(i, -e1d, -e1dd));  // e = q - q_r = -e1
  }

  void signals(double* out) const override {
    for (int i = 0; i < n_; ++i) {
      out[sg_e_ + i] = e_[i];
      out[sg_s_ + i] = s_[i];
      out[sg_sign_ + i] = sign_[i];
      out[sg_sw_ + i] = tau_sw_[i];
      out[sg_sdot_ + i] = sdot_.size() == n_ ? sdot_[i] : 0.0;
    }
    out[sg_rho_] = rho_;
  }

  bool tracked(const std::string& name, VecN& v) const override {
    if (name == "s") { v = s_; return true; }
    return false;
  }

 private:
  // s_i' = e' (1 + k1 lambda1 |e|^(lambda1-1)) + k2 lambda2 |e'|^(lambda2-1) e'', at the e_ of
  // the last command().
  double s_rate(int i, double ed, double edd) const {
    const double k1 = p_.k1, k2 = p_.k2, l1 = p_.lambda1, l2 = p_.lambda2;
    return ed * (1.0 + k1 * l1 * std::pow(std::abs(e_[i]), l1 - 1.0)) + k2 * l2 * std::pow(std::abs(ed), l2 - 1.0) * edd;
  }

  AnftsmcParams p_;
  int n_;
  int off_k_ = 0, sg_e_ = 0, sg_s_ = 0, sg_rho_ = 0, sg_sign_ = 0, sg_sw_ = 0, sg_sdot_ = 0, r_sign_ = 0;
  double xn_ = 0.0, rho_ = 0.0;
  VecN e_, ed_, s_, sign_, u_, tau_sw_, sdot_, edd_;
  std::array<int, kMaxJoints> arrived_{};
};

}  // namespace

std::unique_ptr<Controller> make_anftsmc(const AnftsmcParams& p, int joints) {
  return std::make_unique<Anftsmc>(p, joints);
}

ControllerInfo anftsmc_controller() {
  ControllerInfo c;
  c.name = "anftsmc";
  c.doc = "ANFTSMC (Case 1 baseline): adaptive nonsingular fast terminal sliding mode, after ref. [34]";
  c.source = "BASELINES.md";
  c.caps.surface = true;
  c.params = {
      number("controller.anftsmc.k1", 1.0, greater(0), "ANFTSMC surface gain k1 of k1 sig^λ1(e)", "BASELINES.md")
          .defaults("1 (assumed)").tune(),
      number("controller.anftsmc.k2", 0.5, greater(0), "ANFTSMC surface gain k2 of k2 sig^λ2(ė)", "BASELINES.md")
          .defaults("0.5 (assumed)").tune(),
      number("controller.anftsmc.lambda1", 2.0, greater_than_key("controller.anftsmc.lambda2"), "ANFTSMC power λ1", "BASELINES.md")
          .defaults("2 (assumed)").range("> lambda2").tune(),
      number("controller.anftsmc.lambda2", 1.5, open_interval(1, 2), "ANFTSMC power λ2", "BASELINES.md")
          .defaults("1.5 (assumed)").tune(),
      fixed("controller.anftsmc.gamma", {2.0, 1.0, 1.0}, at_least(0),
            "ANFTSMC adaptation rates γ_j of k̂_j' = γ_j ‖s‖ ‖x‖^j", "BASELINES.md").defaults("[2, 1, 1] (assumed)").tune(),
      fixed("controller.anftsmc.k0", {1.0, 0.0, 0.0}, at_least(0),
            "ANFTSMC initial gains k̂_j(0) of ρ = k̂0 + k̂1‖x‖ + k̂2‖x‖²", "BASELINES.md").defaults("[1, 0, 0] (assumed)").tune(),
  };
  c.make = [](const ParamValues& v, int joints, const LoopOptions&) -> std::unique_ptr<Controller> {
    AnftsmcParams p;
    p.k1 = v.number("controller.anftsmc.k1");
    p.k2 = v.number("controller.anftsmc.k2");
    p.lambda1 = v.number("controller.anftsmc.lambda1");
    p.lambda2 = v.number("controller.anftsmc.lambda2");
    for (int j = 0; j < 3; ++j) {
      p.gamma[j] = v.vec("controller.anftsmc.gamma")[j];
      p.khat0[j] = v.vec("controller.anftsmc.k0")[j];
    }
    return make_anftsmc(p, joints);
  };
  return c;
}

}  // namespace settle::models
