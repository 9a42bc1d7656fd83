// settle/models: the FNITSM family of MODEL.md §4-9 (eq 22, 26-29, 44, 48-50): CFFOP-FNITSMC
// with and without the network and the ASO, and the AFNITSMC baseline (BASELINES.md); their
// declarations for the registry are at the end.
#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

#include "models/controllers/fnitsm.hpp"
#include "models/functions.hpp"
#include "models/registry.hpp"

namespace settle::models {
namespace {

const char* variant_name(FnitsmVariant v) {
  switch (v) {
    case FnitsmVariant::Cffop: return "cffop_fnitsmc";
    case FnitsmVariant::CffopNn: return "cffop_fnitsmc_nn";
    case FnitsmVariant::CffopNnAso: return "cffop_fnitsmc_nn_aso";
    case FnitsmVariant::Afnitsmc: return "afnitsmc";
  }
  return "?";
}

class CffopFnitsmc final : public Controller {
 public:
  CffopFnitsmc(const CffopParams& p, int n, const LoopOptions& o) : p_(p), n_(n), opts_(o) {
    if (p.variant == FnitsmVariant::Afnitsmc) {
      // AFNITSMC: the same surface without the p1 term (Remark 1 of the paper) and the
      // adaptive sign approach law (BASELINES.md).
      p_.p1.setZero(n);
      p_.approach = ApproachLaw::AdaptiveSign;
    } else if (p_.approach == ApproachLaw::AdaptiveSign) {
      throw std::invalid_argument("the adaptive sign approach law belongs to controller.kind = \"afnitsmc\"");
    }
    use_nn_ = p.variant == FnitsmVariant::CffopNn || p.variant == FnitsmVariant::CffopNnAso;
    use_aso_ = p.variant == FnitsmVariant::CffopNnAso;
    l_ = use_nn_ ? p.nodes : 0;
    auto need = [&](const VecN& v, const char* what) {
      if (v.size() != n) throw std::invalid_argument(std::string("controller.") + what + " must have one entry per joint");
    };
    need(p_.p1, "p1"); need(p.r1, "r1"); need(p.r2, "r2"); need(p.eps1, "eps1"); need(p.eps2, "eps2");
    if (p_.approach == ApproachLaw::Cffop) { need(p.a3, "a3"); need(p.a4, "a4"); need(p.eps4, "eps4"); }
    else if (p_.approach == ApproachLaw::Power) { need(p.a1, "a1"); need(p.a2, "a2"); }
    else { need(p.af_gamma, "afnitsmc.gamma"); need(p.af_k0, "afnitsmc.k0"); }
    if (use_nn_) {
      need(p.gamma_W, "nn.gamma_W");
      if (l_ < 2) throw std::invalid_argument("controller.nn.nodes must be at least 2");
    }
    if (use_aso_) {
      need(p.k1, "aso.k1"); need(p.k2, "aso.k2"); need(p.k3, "aso.k3");
      need(p.K1, "aso.K1"); need(p.K2, "aso.K2"); need(p.zeta_init, "aso.zeta_init");
    }
    Phi_.setZero(l_);
    X_.setZero(4 * n);
    for (int i = 0; i < n; ++i) {
      th1_law_.emplace_back(p_.omega1, p_.sigma1, p_.eps1[i]);
      th2_law_.emplace_back(p_.omega2, p_.sigma2, p_.eps2[i]);
      if (p_.approach == ApproachLaw::Cffop) xi_law_.emplace_back(p_.alpha4, p_.beta3, p_.eps4[i], p_.xi_form);
    }
  }

  std::string name() const override { return variant_name(p_.variant); }

  void declare(Layout& st, Layout& sg, RootTable& roots) override {
    off_I_ = st.add("I", n_, 1, "rad/s", "FNITSM integral term I (eq 22)");
    if (use_nn_) {
      off_W_ = st.add("W_hat", l_, n_, "rad/s^2", "ARBFNN output weights W-hat (eq 37)");
      off_c_ = st.add("c_hat", l_, 1, "", "ARBFNN centres c-hat (one per node, equal in all 4n inputs; eq 37)");
      off_b_ = st.add("b_hat", l_, 1, "", "ARBFNN widths b-hat (eq 37)");
    }
    if (use_aso_) off_z_ = st.add("zeta", n_, 1, "", "ASO compensator state zeta (eq 25)");
    if (adaptive()) off_k_ = st.add("k_hat", n_, 1, "rad/s^2", "AFNITSMC adaptive switching gain k-hat, k-hat' = gamma |s|");
    own_end_ = st.size();
    sg_e2_ = sg.add("e2", n_, 1, "rad/s", "e2 = e1' + p1 e1 (eq 9)");
    sg_s_ = sg.add("s", n_, 1, "rad/s", "FNITSM surface s = e2 + I (eq 22)");
    sg_th1_ = sg.add("theta1", n_, 1, "", "Theta(e1, omega1, sigma1, eps1) (eq 22)");
    sg_th2_ = sg.add("theta2", n_, 1, "", "Theta(e2, omega2, sigma2, eps2) (eq 22)");
    sg_xi_ = sg.add("xi", n_, 1, "", adaptive() ? "value of sign(s): the side, or its mean over the sliding modes (the weight lambda_i) while s_i slides"
                                                : "Xi(s, alpha4, beta3, eps4) (eq 44); 0 for the power law");
    sg_eq_ = sg.add("tau_eq", n_, 1, "N m", "equivalent control (eq 26)");
    sg_nn_ = sg.add("tau_NN", n_, 1, "N m", "network compensation M-hat W-hat^T Phi (eq 27)");
    sg_ac1_ = sg.add("tau_ac1", n_, 1, "N m", adaptive() ? "switching torque M-hat k-hat sign(s) (AFNITSMC)"
                                                          : "approach-law torque M-hat (a3 s + a4 Xi) (eq 48)");
    sg_a2_ = sg.add("tau_a2", n_, 1, "N m", "saturation compensation M-hat (K1 zeta + K2 sig^alpha1(s)) (eq 29)");
    if (use_nn_) {
      sg_Fhat_ = sg.add("F_hat", n_, 1, "rad/s^2", "network estimate of F_d: W-hat^T Phi (eq 20)");
      sg_Phi_ = sg.add("Phi", l_, 1, "", "hidden-layer outputs Phi(X) (eq 14)");
    }
    if (use_aso_) sg_aso_ = sg.add("aso_active", 1, 1, "", "1 while the ASO integrates, 0 once frozen in the zeta0 ball");
    sg_sdot_ = sg.add("s_dot", n_, 1, "rad/s^2", "s' = e_s' - q'' + r1 Theta1 + r2 Theta2, exact from the right-hand side (eq 24)");
    sg_V1_ = sg.add("V1", 1, 1, "", "V1 = 1/2 s^T s + 1/2 zeta^T zeta (Theorem 1; zeta = 0 without the ASO)");
    sg_V1dot_ = sg.add("V1_dot", 1, 1, "", "V1' = s^T s' + zeta^T zeta', exact from the right-hand side (eq 32)");
    r_th1_ = static_cast<int>(roots.specs.size());
    // Inner branches hold for |x| <= eps: the tie side is -1.
    auto branch = [](const char* kind, int i, const char* what) {
      solver::RootSpec r{kind, i, what};
      r.tie_side = -1;
      return r;
    };
    for (int i = 0; i < n_; ++i) roots.add(branch("theta1", i, "|e1| - eps1 (Theta branch)"));
    r_th2_ = static_cast<int>(roots.specs.size());
    for (int i = 0; i < n_; ++i) roots.add(branch("theta2", i, "|e2| - eps2 (Theta branch)"));
    r_xi_ = static_cast<int>(roots.specs.size());
    if (p_.approach == ApproachLaw::Cffop)
      for (int i = 0; i < n_; ++i) roots.add(branch("xi", i, "|s| - eps4 (Xi branch)"));
    if (use_aso_) {
      solver::RootSpec r{"aso_ball", -1, "||zeta|| - zeta0 (ASO freezes inside the ball)"};
      r.latched = true;
      r.latch_side = -1;
      r.tie_side = -1;  // the closed ball ||zeta|| <= zeta0 is frozen (eq 25)
      r_aso_ = roots.add(r);
    }
    r_sign_ = static_cast<int>(roots.specs.size());
    if (adaptive()) {
      for (int i = 0; i < n_; ++i) {
        solver::RootSpec r{"sign", i, "s_i (sign(s) of the switching law; Filippov sliding on s_i = 0)"};
        r.filippov = true;
        roots.add(r);
      }
    }
    r_zero_ = static_cast<int>(roots.specs.size());
    if (opts_.power_zero_events) {
      for (const char* k : {"zero_e1", "zero_e2", "zero_s"}) {
        for (int i = 0; i < n_; ++i) {
          solver::RootSpec r{k, i, "zero crossing of a fractional-power argument (restart only)"};
          r.restart_only = true;
          roots.add(r);
        }
      }
    }
  }

  void initial_state(double* x) const override {
    for (int i = 0; i < n_; ++i) x[off_I_ + i] = 0.0;  // I(0) = 0 (eq 22)
    if (use_nn_) {
      for (int k = 0; k < l_ * n_; ++k) x[off_W_ + k] = p_.W0;
      for (int j = 0; j < l_; ++j) {
        x[off_c_ + j] = p_.c_min + (p_.c_max - p_.c_min) * j / (l_ - 1);  // assumed spread
        x[off_b_ + j] = p_.b0;
      }
    }
    if (use_aso_)
      for (int i = 0; i < n_; ++i) x[off_z_ + i] = p_.zeta_init[i];
    if (adaptive())
      for (int i = 0; i < n_; ++i) x[off_k_ + i] = p_.af_k0[i];
  }

  void command(const LoopContext& c, const double* x, const int* sides, VecN& tau_c) override {
    const int n = n_;
    e1_ = c.qr - c.q;                                      // eq 9
    e1d_ = c.qr_d - c.qd;
    e2_ = e1d_ + p_.p1.cwiseProduct(e1_);
    esd_ = c.qr_dd + p_.p1.cwiseProduct(e1d_);             // e_s' = q_r'' + p1 e1'
    s_ = e2_ + Eigen::Map<const Eigen::VectorXd>(x + off_I_, n);  // eq 22
    V1_cmd_ = 0.5 * s_.squaredNorm();                      // Theorem 1's V1 at this point
    if (use_aso_) V1_cmd_ += 0.5 * Eigen::Map<const Eigen::VectorXd>(x + off_z_, n).squaredNorm();
    th1_.resize(n); th2_.resize(n); xi_.setZero(n); v_.resize(n);
    for (int i = 0; i < n; ++i) {
      // Held on an arrival level, the powers of its arguments take their value there, 0:
      // those of s on s = 0, and every one of the joint on e1 = e2 = s = 0 (issue 12).
      const bool at_s = c.arrived[static_cast<std::size_t>(i)] >= 1;
      const bool at = c.arrived[static_cast<std::size_t>(i)] >= arrival_levels();
      th1_[i] = at ? 0.0 : th1_law_[i](e1_[i], sides[r_th1_ + i] > 0);
      th2_[i] = at ? 0.0 : th2_law_[i](e2_[i], sides[r_th2_ + i] > 0);
      if (p_.approach == ApproachLaw::Cffop) {
        xi_[i] = at_s ? 0.0 : xi_law_[i](s_[i], sides[r_xi_ + i] > 0);
        v_[i] = p_.a3[i] * s_[i] + p_.a4[i] * xi_[i];     // eq 44
      } else if (adaptive()) {
        xi_[i] = switch_sign(sides, r_sign_ + i);
        v_[i] = x[off_k_ + i] * xi_[i];                   // k-hat sign(s) (BASELINES.md)
      } else {
        v_[i] = p_.a1[i] * s_[i] + p_.a2[i] * (at_s ? 0.0 : sig(s_[i], p_.alpha2));  // eq 28
      }
    }
    tau_eq_.noalias() = c.M_hat * (esd_ + p_.r1.cwiseProduct(th1_) + p_.r2.cwiseProduct(th2_));
    tau_eq_ += c.N_hat;                                    // eq 26
    tau_ac1_.noalias() = c.M_hat * v_;                     // eq 48
    tau_nn_.setZero(n);
    Fhat_.setZero(n);
    if (use_nn_) {
      // X = [e1; e2; q; q'] (MODEL.md §7)
      X_ << e1_, e2_, c.q, c.qd;
      const double* ch = x + off_c_;
      const double* bh = x + off_b_;
      const double sumX = X_.sum(), sumX2 = X_.squaredNorm();
      const double m = static_cast<double>(X_.size());
      for (int j = 0; j < l_; ++j) {
        // ||X - c_j 1||^2, guarded against cancellation below zero
        const double d2 = std::max(0.0, sumX2 - 2.0 * ch[j] * sumX + m * ch[j] * ch[j]);
        const double b2 = bh[j] * bh[j];
        // Guarded: a collapsed width (b-hat -> 0) gives Phi = 0 (or 1 exactly at the centre),
        // never NaN.
        // (exp(-a) is exactly 0 beyond a = 745.2; taken directly, it skips libm's slow
        // underflow path, which the collapsed widths of Case 2 hit at every evaluation.)
        const double a = d2 / (2.0 * b2);
        Phi_[j] = b2 > 0.0 ? (a > 745.2 ? 0.0 : std::exp(-a)) : (d2 == 0.0 ? 1.0 : 0.0);
      }
      const Eigen::Map<const Eigen::MatrixXd> W(x + off_W_, l_, n);
      Fhat_.noalias() = W.transpose() * Phi_;              // eq 20
      tau_nn_.noalias() = c.M_hat * Fhat_;                 // eq 27
    }
    tau_a2_.setZero(n);
    if (use_aso_) {
      VecN a(n);
      for (int i = 0; i < n; ++i)
        a[i] = p_.K1[i] * x[off_z_ + i] + p_.K2[i] * (c.arrived[static_cast<std::size_t>(i)] >= 1 ? 0.0 : sig(s_[i], p_.alpha1));
      tau_a2_.noalias() = c.M_hat * a;                     // eq 29
    }
    tau_c = tau_eq_ + tau_nn_ + tau_ac1_ + tau_a2_;        // eq 48-50
  }

  void derivatives(const LoopContext& c, const double* x, const int* sides, const VecN& tau_c,
                   const VecN& tau_m, double* xdot) override {
    const int n = n_;
    for (int i = 0; i < n; ++i)
      xdot[off_I_ + i] = p_.r1[i] * th1_[i] + p_.r2[i] * th2_[i];  // eq 22
    if (adaptive())
      for (int i = 0; i < n; ++i) xdot[off_k_ + i] = p_.af_gamma[i] * std::abs(s_[i]);
    const double ns = s_.norm();
    // s' and V1' exactly, from the true acceleration (eq 24, 32).
    sdot_.resize(n);
    e1dd_.resize(n);
    for (int i = 0; i < n; ++i) sdot_[i] = esd_[i] - c.qdd[i] + xdot[off_I_ + i];
    for (int i = 0; i < n; ++i) e1dd_[i] = c.qr_dd[i] - c.qdd[i];
    arrived_ = c.arrived;
    V1_ = 0.5 * s_.squaredNorm();
    V1dot_ = s_.dot(sdot_);
    if (use_nn_) {
      const Eigen::Map<const Eigen::MatrixXd> W(x + off_W_, l_, n);
      Eigen::Map<Eigen::MatrixXd> dW(xdot + off_W_, l_, n);
      for (int j = 0; j < n; ++j)                          // (Phi s^T - ||s|| W) Gamma_W
        dW.col(j) = (Phi_ * s_[j] - ns * W.col(j)) * p_.gamma_W[j];
      for (int k = 0; k < l_; ++k) {
        xdot[off_c_ + k] = -p_.gamma_c * ns * x[off_c_ + k];  // eq 37
        xdot[off_b_ + k] = -p_.gamma_b * ns * x[off_b_ + k];
      }
    }
    if (use_aso_) {
      const bool active = sides[r_aso_] > 0;
      aso_active_ = active;
      if (!active) {
        for (int i = 0; i < n; ++i) xdot[off_z_ + i] = 0.0;  // frozen in the ball (eq 25)
      } else {
        const Eigen::Map<const Eigen::VectorXd> z(x + off_z_, n);
        const VecN dtau = tau_m - tau_c;                   // eq 12
        const VecN Binv_dtau = c.M_hat.llt().solve(dtau);  // -B dtau
        const double z2 = z.squaredNorm();
        double quad = 0.0;
        for (int i = 0; i < n; ++i) quad += p_.k3[i] * dtau[i] * dtau[i];
        const double inward = (std::abs(s_.dot(Binv_dtau)) + 0.5 * quad) / z2;
        last_inward_ = inward;
        for (int i = 0; i < n; ++i) {
          xdot[off_z_ + i] = -p_.k1[i] * sig(z[i], p_.alpha1) - p_.k2[i] * sig(z[i], p_.beta1) +
                             p_.k3[i] * dtau[i] - inward * z[i];  // eq 25
        }
      }
      const Eigen::Map<const Eigen::VectorXd> z(x + off_z_, n);
      V1_ += 0.5 * z.squaredNorm();
      for (int i = 0; i < n; ++i) V1dot_ += z[i] * xdot[off_z_ + i];
    }
  }

  // Explicit Euler, except the ASO's inward term, which is linear in zeta with a coefficient
  // that grows like 1/||zeta||^2 (stiff while saturated): taken implicitly, so one period
  // cannot overshoot through zero (h * inward can be 100 at 1 ms).
  bool discrete_update(const LoopContext& c, const double* x, const int* sides, const VecN& tau_c,
                       const VecN& tau_m, const double* xdot, double h, double* dx) const override {
    for (int i = off_I_; i < own_end_; ++i)
      if (!use_aso_ || i < off_z_ || i >= off_z_ + n_) dx[i] = h * xdot[i];
    if (!use_aso_) return true;
    if (sides[r_aso_] < 0) {
      for (int i = 0; i < n_; ++i) dx[off_z_ + i] = 0.0;
      return true;
    }
    const Eigen::Map<const Eigen::VectorXd> z(x + off_z_, n_);
    for (int i = 0; i < n_; ++i) {
      // xdot = explicit part - inward * z  =>  explicit part = xdot + inward * z
      const double expl = xdot[off_z_ + i] + last_inward_ * z[i];
      const double znew = (z[i] + h * expl) / (1.0 + h * last_inward_);
      dx[off_z_ + i] = znew - z[i];
    }
    return true;
  }

  void root_rates(const LoopContext&, const double*, const int*, double* gdot) override {
    // A held joint's switch holds e1' = 0 (its surface's rate no longer depends on it).
    if (adaptive())
      for (int i = 0; i < n_; ++i) gdot[r_sign_ + i] = arrived_[static_cast<std::size_t>(i)] >= arrival_levels() ? e1dd_[i] : sdot_[i];
  }

  // CFFOP and the power law: s arrives first (level 1, through Xi or sig^alpha2), then
  // e1 = e2 = 0 on s = 0 (level 2). AFNITSMC's s = 0 is its switch's sliding: level 1 is
  // the full equilibrium.
  int arrival_levels() const override { return adaptive() ? 1 : 2; }
  double arrival_distance(int i, int) const override { return std::abs(s_[i]); }
  void arrive(int i, int, double e1, double e1d, double* x) const override {
    x[off_I_ + i] = -(e1d + p_.p1[i] * e1);  // s = e2 + I = 0 (eq 22)
  }
  double arrival_rate(int i, int, double e1d, double e1dd, const double* xdot) const override {
    return std::abs(e1dd + p_.p1[i] * e1d + xdot[off_I_ + i]);  // s' = e2' + I' (eq 22, 24)
  }

  void root_values(const LoopContext& c, const double* x, const int* sides, double* g) override {
    for (int i = 0; i < n_; ++i) {
      if (adaptive()) g[r_sign_ + i] = c.arrived[static_cast<std::size_t>(i)] >= arrival_levels() ? e1d_[i] : s_[i];
      g[r_th1_ + i] = std::abs(e1_[i]) - p_.eps1[i];
      g[r_th2_ + i] = std::abs(e2_[i]) - p_.eps2[i];
      if (p_.approach == ApproachLaw::Cffop) g[r_xi_ + i] = std::abs(s_[i]) - p_.eps4[i];
    }
    if (use_aso_) g[r_aso_] = Eigen::Map<const Eigen::VectorXd>(x + off_z_, n_).norm() - p_.zeta0;
    if (opts_.power_zero_events) {
      for (int i = 0; i < n_; ++i) {
        g[r_zero_ + i] = e1_[i];
        g[r_zero_ + n_ + i] = e2_[i];
        g[r_zero_ + 2 * n_ + i] = s_[i];
      }
    }
  }

  void signals(double* out) const override {
    for (int i = 0; i < n_; ++i) {
      out[sg_e2_ + i] = e2_[i];
      out[sg_s_ + i] = s_[i];
      out[sg_th1_ + i] = th1_[i];
      out[sg_th2_ + i] = th2_[i];
      out[sg_xi_ + i] = xi_[i];
      out[sg_eq_ + i] = tau_eq_[i];
      out[sg_nn_ + i] = tau_nn_[i];
      out[sg_ac1_ + i] = tau_ac1_[i];
      out[sg_a2_ + i] = tau_a2_[i];
    }
    if (use_nn_) {
      for (int i = 0; i < n_; ++i) out[sg_Fhat_ + i] = Fhat_[i];
      for (int j = 0; j < l_; ++j) out[sg_Phi_ + j] = Phi_[j];
    }
    if (use_aso_) out[sg_aso_] = aso_active_ ? 1.0 : 0.0;
    for (int i = 0; i < n_; ++i) out[sg_sdot_ + i] = sdot_[i];
    out[sg_V1_] = V1_;
    out[sg_V1dot_] = V1dot_;
  }

  bool tracked(const std::string& name, VecN& v) const override {
    if (name == "s") { v = s_; return true; }
    if (name == "e2") { v = e2_; return true; }
    if (name == "V1") { v.setConstant(1, V1_cmd_); return true; }
    return false;
  }

  bool estimate(VecN& F_hat) const override {
    if (!use_nn_) return false;
    F_hat = Fhat_;
    return true;
  }

 private:
  bool adaptive() const { return p_.approach == ApproachLaw::AdaptiveSign; }

  CffopParams p_;
  int n_, l_ = 0;
  LoopOptions opts_;
  bool use_nn_ = false, use_aso_ = false, aso_active_ = true;
  double last_inward_ = 0.0;  // the ASO's inward coefficient at the last derivatives()
  int off_I_ = 0, off_W_ = 0, off_c_ = 0, off_b_ = 0, off_z_ = 0, off_k_ = 0, own_end_ = 0;
  int sg_e2_ = 0, sg_s_ = 0, sg_th1_ = 0, sg_th2_ = 0, sg_xi_ = 0, sg_eq_ = 0, sg_nn_ = 0,
      sg_ac1_ = 0, sg_a2_ = 0, sg_Fhat_ = 0, sg_Phi_ = 0, sg_aso_ = 0, sg_sdot_ = 0, sg_V1_ = 0,
      sg_V1dot_ = 0;
  double V1_ = 0.0, V1dot_ = 0.0, V1_cmd_ = 0.0;
  int r_th1_ = 0, r_th2_ = 0, r_xi_ = 0, r_aso_ = -1, r_zero_ = 0, r_sign_ = 0;
  // Workspace from the last command().
  VecN e1_, e1d_, e2_, esd_, s_, th1_, th2_, xi_, v_, tau_eq_, tau_ac1_, tau_nn_, tau_a2_, Fhat_, sdot_, e1dd_;
  std::array<int, kMaxJoints> arrived_{};
  Eigen::VectorXd Phi_, X_;
  std::vector<ThetaLaw> th1_law_, th2_law_;  // per joint (eq 22)
  std::vector<XiLaw> xi_law_;                // per joint (eq 44)
};

}  // namespace

std::unique_ptr<Controller> make_controller(const CffopParams& p, int joints,
                                            const LoopOptions& opts) {
  return std::make_unique<CffopFnitsmc>(p, joints, opts);
}

// ---------------------------------------------------------------------------------------
// Declarations. Every key of the family is declared once, in a group; each controller lists
// the groups it reads (the loader accepts every group's keys whatever the kind, as before).
namespace {

using S = ParamSpec;

std::vector<S> p1_group() {
  return {per_joint("controller.p1", 2.0, greater(0), "error gain p1: e2 = ė1 + p1 e1", "MODEL.md §2, §9, eq 9")
              .defaults("[2, 2] (Case 2: [8, 6])").in("1/s").tune()};
}

std::vector<S> surface_group() {
  return {
      per_joint("controller.r1", 3.0, at_least(0), "FNITSM integral gain r1", "MODEL.md §4, §9, eq 22").tune(),
      per_joint("controller.r2", 1.3, at_least(0), "FNITSM integral gain r2", "MODEL.md §4, §9, eq 22").tune(),
      number("controller.omega1", 1.2, at_least(1), "FNITSM outer power ω1 (Θ of e1)", "MODEL.md §4, §9, eq 22").tune(),
      number("controller.omega2", 1.5, at_least(1), "FNITSM outer power ω2 (Θ of e2)", "MODEL.md §4, §9, eq 22").tune(),
      number("controller.sigma1", 1.0 / 3.0, open_interval(0, 1), "FNITSM inner power σ1 (Θ of e1)", "MODEL.md §4, §9, eq 22")
          .defaults("1/3").range("in (0, 1); σ1 = σ2/(2 − σ2) is checked by the verifier, not here").tune(),
      number("controller.sigma2", 0.5, open_interval(0, 1), "FNITSM inner power σ2 (Θ of e2)", "MODEL.md §4, §9, eq 22")
          .defaults("1/2").tune(),
      per_joint("controller.eps1", 0.2, greater(0), "Θ branch threshold ε1 (of e1)", "MODEL.md §4, §9, eq 22").in("rad").tune(),
      per_joint("controller.eps2", 0.1, greater(0), "Θ branch threshold ε2 (of e2)", "MODEL.md §4, §9, eq 22").in("rad/s").tune(),
  };
}

std::vector<S> approach_group() {
  return {
      choice("controller.approach", "cffop", {"cffop", "power"},
             "approach law: CFFOP τ_ac1 (eq 44/48) or plain power law τ_a1 (eq 28)", "MODEL.md §5, §6"),
      per_joint("controller.a3", 15.0, at_least(0), "CFFOP linear gain a3", "MODEL.md §5, §9, eq 48").tune(),
      per_joint("controller.a4", 1.0, at_least(0), "CFFOP power-term gain a4", "MODEL.md §5, §9, eq 48").tune(),
      per_joint("controller.eps4", 0.1, greater(0), "Ξ branch threshold ε4", "MODEL.md §6, §9, eq 44").in("rad/s").tune(),
      number("controller.alpha4", 2.5, at_least(1), "Ξ outer power α4", "MODEL.md §6, §9, eq 44").tune(),
      number("controller.beta3", 1.0 / 3.0, open_interval(0, 1), "Ξ inner power β3", "MODEL.md §6, §9, eq 44").defaults("1/3").tune(),
      choice("controller.xi_form", "paper", kXiForms,
             "Ξ as printed (inner branch sig^β(s)/ε^β, jumps at |s| = ε) or continuous (inner branch sig^β(s))", "MODEL.md §6")
          .tune(),
      // Eq 28 gains: not in Table 1; assumed equal to the CFFOP gains a3, a4.
      per_joint("controller.a1", 15.0, at_least(0), "power-law linear gain a1 (approach = \"power\")", "MODEL.md §5, eq 28")
          .defaults("[15, 15] (assumed, = a3)"),
      per_joint("controller.a2", 1.0, at_least(0), "power-law power-term gain a2 (approach = \"power\")", "MODEL.md §5, eq 28")
          .defaults("[1, 1] (assumed, = a4)"),
      number("controller.alpha2", 0.5, open_interval(0, 1), "power-law power α2 (approach = \"power\")", "MODEL.md §5, eq 28")
          .defaults("0.5 (assumed)"),
  };
}

std::vector<S> network_group() {
  return {
      integer("controller.nn.nodes", 21, 2, 4096, "ARBFNN hidden nodes l", "MODEL.md §7, §9").tune(),
      two_joint("controller.nn.gamma_W", 100.0, 50.0, greater(0), "weight adaptation gain Γ_W, per output column",
                "MODEL.md §7, §9, eq 20").tune(),
      number("controller.nn.gamma_c", 10.0, greater(0), "centre adaptation gain Γ_c", "MODEL.md §7, §9, eq 37").tune(),
      number("controller.nn.gamma_b", 20.0, greater(0), "width adaptation gain Γ_b", "MODEL.md §7, §9, eq 37").tune(),
      number("controller.nn.W0", 0.0, any_finite(), "initial value of every weight Ŵ(0)", "MODEL.md §7").defaults("0 (assumed)").tune(),
      number("controller.nn.c_min", -2.0, any_finite(), "initial centres spread evenly over [c_min, c_max]: lower end", "MODEL.md §7")
          .defaults("-2 (assumed)"),
      number("controller.nn.c_max", 2.0, greater_than_key("controller.nn.c_min"),
             "initial centres spread evenly over [c_min, c_max]: upper end", "MODEL.md §7")
          .defaults("2 (assumed)").range("> c_min"),
      number("controller.nn.b0", 3.0, greater(0), "initial width of every node b̂(0)", "MODEL.md §7").defaults("3 (assumed)").tune(),
  };
}

std::vector<S> compensator_group() {
  return {
      per_joint("controller.aso.k1", 0.05, at_least(0), "ASO gain k1 (sig^α1 term)", "MODEL.md §8, §9, eq 25").tune(),
      per_joint("controller.aso.k2", 1.0, at_least(0), "ASO gain k2 (sig^β1 term)", "MODEL.md §8, §9, eq 25").tune(),
      per_joint("controller.aso.k3", 0.05, at_least(0), "ASO gain k3 (Δτ term)", "MODEL.md §8, §9, eq 25").tune(),
      two_joint("controller.aso.K1", 0.1, 1.1, at_least(0), "compensator gain K1 (K1 ζ term of τ_a2)", "MODEL.md §5, §9, eq 29").tune(),
      per_joint("controller.aso.K2", 0.11, at_least(0), "compensator gain K2 (K2 sig^α1(s) term of τ_a2)", "MODEL.md §5, §9, eq 29").tune(),
      number("controller.aso.alpha1", 0.8, open_interval(0, 1), "ASO power α1 (also the power of τ_a2)", "MODEL.md §8, §9, eq 25, 29").tune(),
      number("controller.aso.beta1", 1.5, greater(1), "ASO power β1", "MODEL.md §8, §9, eq 25").tune(),
      number("controller.aso.zeta0", 0.005, greater(0), "radius of the ASO ball ‖ζ‖ ≤ ζ0 where ζ freezes", "MODEL.md §8, §9, eq 25").tune(),
      per_joint("controller.aso.zeta_init", 0.0, any_finite(), "initial ASO state ζ(0)", "MODEL.md §8")
          .repeat_of("controller.aso.zeta0").defaults("zeta0 × ones (assumed)").tune(),
  };
}

std::vector<S> afnitsmc_group() {
  return {
      per_joint("controller.afnitsmc.gamma", 2.0, at_least(0),
                "AFNITSMC adaptation rate γ of k̂' = γ|s| (the surface reads r1, r2, ω, σ, ε of [controller]; p1 is not used)",
                "BASELINES.md").defaults("[2, 2] (assumed)").tune(),
      per_joint("controller.afnitsmc.k0", 0.5, at_least(0), "AFNITSMC initial switching gain k̂(0)", "BASELINES.md")
          .defaults("[0.5, 0.5] (assumed)").tune(),
  };
}

std::vector<S> join(std::initializer_list<std::vector<S>> groups) {
  std::vector<S> out;
  for (const auto& g : groups) out.insert(out.end(), g.begin(), g.end());
  return out;
}

ControllerInfo family(FnitsmVariant v, std::string doc, std::string source, std::vector<S> params) {
  ControllerInfo c;
  c.name = variant_name(v);
  c.doc = std::move(doc);
  c.source = std::move(source);
  c.caps.surface = c.caps.fnitsm = true;
  c.caps.cffop = v != FnitsmVariant::Afnitsmc;
  c.caps.network = v == FnitsmVariant::CffopNn || v == FnitsmVariant::CffopNnAso;
  c.caps.compensator = v == FnitsmVariant::CffopNnAso;
  c.params = std::move(params);
  c.make = [v](const ParamValues& p, int joints, const LoopOptions& opts) -> std::unique_ptr<Controller> {
    CffopParams cp = fnitsm_params(p);
    cp.variant = v;
    return make_controller(cp, joints, opts);
  };
  return c;
}

}  // namespace

CffopParams fnitsm_params(const ParamValues& p) {
  CffopParams c;
  // Values may hold only some groups: a key the controller does not read keeps the default.
  auto vec = [&](std::string_view key, VecN& out) { if (p.has(key)) out = p.vec(key); };
  auto num = [&](std::string_view key, double& out) { if (p.has(key)) out = p.number(key); };
  vec("controller.p1", c.p1);
  vec("controller.r1", c.r1); vec("controller.r2", c.r2);
  num("controller.omega1", c.omega1); num("controller.omega2", c.omega2);
  num("controller.sigma1", c.sigma1); num("controller.sigma2", c.sigma2);
  vec("controller.eps1", c.eps1); vec("controller.eps2", c.eps2);
  if (p.has("controller.approach")) c.approach = p.choice("controller.approach") == "power" ? ApproachLaw::Power : ApproachLaw::Cffop;
  vec("controller.a3", c.a3); vec("controller.a4", c.a4); vec("controller.eps4", c.eps4);
  num("controller.alpha4", c.alpha4); num("controller.beta3", c.beta3);
  if (p.has("controller.xi_form")) c.xi_form = p.choice("controller.xi_form") == to_string(XiForm::Continuous) ? XiForm::Continuous : XiForm::Paper;
  vec("controller.a1", c.a1); vec("controller.a2", c.a2); num("controller.alpha2", c.alpha2);
  if (p.has("controller.nn.nodes")) c.nodes = static_cast<int>(p.integer("controller.nn.nodes"));
  vec("controller.nn.gamma_W", c.gamma_W);
  num("controller.nn.gamma_c", c.gamma_c); num("controller.nn.gamma_b", c.gamma_b); num("controller.nn.W0", c.W0);
  num("controller.nn.c_min", c.c_min); num("controller.nn.c_max", c.c_max); num("controller.nn.b0", c.b0);
  vec("controller.aso.k1", c.k1); vec("controller.aso.k2", c.k2); vec("controller.aso.k3", c.k3);
  vec("controller.aso.K1", c.K1); vec("controller.aso.K2", c.K2);
  num("controller.aso.alpha1", c.alpha1); num("controller.aso.beta1", c.beta1); num("controller.aso.zeta0", c.zeta0);
  vec("controller.aso.zeta_init", c.zeta_init);
  vec("controller.afnitsmc.gamma", c.af_gamma); vec("controller.afnitsmc.k0", c.af_k0);
  return c;
}

bool fnitsm_variant(std::string_view name, FnitsmVariant* v) {
  for (FnitsmVariant x : {FnitsmVariant::Cffop, FnitsmVariant::CffopNn, FnitsmVariant::CffopNnAso, FnitsmVariant::Afnitsmc})
    if (name == variant_name(x)) {
      *v = x;
      return true;
    }
  return false;
}

ControllerInfo cffop_fnitsmc_controller() {
  return family(FnitsmVariant::Cffop, "CFFOP-FNITSMC: the FNITSM surface with the CFFOP approach law (eq 48)",
                "MODEL.md §5, eq 48", join({p1_group(), surface_group(), approach_group()}));
}
ControllerInfo cffop_fnitsmc_nn_controller() {
  return family(FnitsmVariant::CffopNn, "CFFOP-FNITSMC with the ARBFNN compensating F_d (eq 50)", "MODEL.md §5, §7, eq 50",
                join({p1_group(), surface_group(), approach_group(), network_group()}));
}
ControllerInfo cffop_fnitsmc_nn_aso_controller() {
  return family(FnitsmVariant::CffopNnAso, "CFFOP-FNITSMC with the ARBFNN and the saturation compensator ASO (eq 49)",
                "MODEL.md §5, §7, §8, eq 49",
                join({p1_group(), surface_group(), approach_group(), network_group(), compensator_group()}));
}
ControllerInfo afnitsmc_controller() {
  return family(FnitsmVariant::Afnitsmc,
                "AFNITSMC (Case 1 baseline): the FNITSM surface without p1, τ = M̂(q̈_r + r1Θ1 + r2Θ2 + k̂ sign(s)) + N̂",
                "BASELINES.md", join({surface_group(), afnitsmc_group()}));
}

}  // namespace settle::models
