// settle/models: parameter sets of the plant, reference, disturbance and controllers.
// Every field is a scenario setting (data/scenario.hpp loads and validates them); the
// defaults here are the paper's values (MODEL.md §9, Table 1) or the spec's assumed values.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace settle::models {

// Joint vectors never exceed kMaxJoints entries: fixed-capacity Eigen types, so the
// right-hand side does not allocate.
constexpr int kMaxJoints = 8;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxJoints, kMaxJoints>;

// Two-link arm of Section 5 (MODEL.md §1).
struct ArmParams {
  double m1 = 0.5, m2 = 1.5;   // link masses [kg]
  double l1 = 1.0, l2 = 0.8;   // link lengths [m]
  double J1 = 5.0, J2 = 5.0;   // link inertias [kg m^2]
  double g = 9.8;              // gravity [m/s^2]
};

struct FrictionParams {
  VecN viscous;   // f_d, per joint [N m s/rad]
  VecN coulomb;   // f_c, per joint [N m]
};

class RobotModel;

struct PlantParams {
  int joints = 2;
  // Any arm (plant.model = "urdf"): the controllers' model and the true plant, each cloned by
  // the closed loop. Unset: the two-link arm of `nominal` and `truth`.
  std::shared_ptr<const RobotModel> nominal_model, truth_model;
  ArmParams nominal;           // used by every controller (hat parameters)
  ArmParams truth;             // used by the plant only
  FrictionParams friction;     // true friction (the plant)
  FrictionParams friction_nominal;  // the controllers' friction model (N-hat); assumed zero
  VecN tau_max;                // actuator limits [N m] (eq 3, 11)
  VecN q0, qd0;                // initial state [rad, rad/s]
  // Joint position limits (a URDF's <limit lower upper>; empty or infinite = none): located
  // as events "q_upper" / "q_lower", and the run stops at one when stop_at_limits.
  VecN q_lower, q_upper;
  bool stop_at_limits = false;
};

struct SinusoidTerm {
  int joint = 0;               // 0-based joint index
  double amplitude = 0.0;      // [N m]
  double omega = 0.0;          // [rad/s]
  double phase = 0.0;          // [rad]
};
// The four controllers of the FNITSM family (models/controllers/cffop.cpp): CFFOP-FNITSMC
// (eq 48), with the network (eq 50), with the network and the ASO (eq 49), and the AFNITSMC
// baseline (the surface without p1 and an adaptive sign term; BASELINES.md).
enum class FnitsmVariant { Cffop, CffopNn, CffopNnAso, Afnitsmc };
enum class XiForm { Paper, Continuous };
inline const std::vector<std::string> kXiForms = {"paper", "continuous"};
inline const char* to_string(XiForm f) { return kXiForms.at(static_cast<std::size_t>(f)).c_str(); }
// The approach law of the FNITSM controllers: CFFOP (eq 44/48), the plain power law (eq 28),
// or AFNITSMC's adaptive sign term k-hat sign(s) (BASELINES.md), set by controller.kind.
enum class ApproachLaw { Cffop, Power, AdaptiveSign };
// FNITSM surface, CFFOP approach law, ARBFNN and ASO (MODEL.md §4-9).
struct CffopParams {
  FnitsmVariant variant = FnitsmVariant::Cffop;
  // FNITSM surface (eq 22)
  VecN p1, r1, r2;
  double omega1 = 1.2, omega2 = 1.5;
  double sigma1 = 1.0 / 3.0, sigma2 = 0.5;
  VecN eps1, eps2;
  // Approach law: CFFOP (eq 44/48) or the plain power law (eq 28)
  ApproachLaw approach = ApproachLaw::Cffop;
  VecN a3, a4, eps4;
  double alpha4 = 2.5, beta3 = 1.0 / 3.0;
  XiForm xi_form = XiForm::Paper;
  VecN a1, a2;
  double alpha2 = 0.5;
  // ARBFNN (eq 14, 20, 37)
  int nodes = 21;
  VecN gamma_W;                // per output column
  double gamma_c = 10.0, gamma_b = 20.0;
  double W0 = 0.0;             // initial weights (assumed)
  double c_min = -2.0, c_max = 2.0;  // initial centres spread evenly (assumed)
  double b0 = 3.0;             // initial widths (assumed)
  // ASO (eq 25, 29)
  VecN k1, k2, k3;
  double alpha1 = 0.8, beta1 = 1.5;
  double zeta0 = 0.005;
  VecN zeta_init;              // assumed zeta0 * (1, ..., 1)
  VecN K1, K2;
  // AFNITSMC (BASELINES.md, after ref. [13]): the FNITSM surface without p1 and
  // tau = M-hat (q_r'' + r1 Theta1 + r2 Theta2 + k-hat sign(s)) + N-hat, k-hat' = gamma |s|.
  VecN af_gamma, af_k0;
};

// ANFTSMC (BASELINES.md, after ref. [34]): e = q - q_r,
// s = e + k1 sig^lambda1(e) + k2 sig^lambda2(e'), rho = k0 + k1 ||x|| + k2 ||x||^2 adaptive.
struct AnftsmcParams {
  double k1 = 1.0, k2 = 0.5, lambda1 = 2.0, lambda2 = 1.5;
  double gamma[3] = {2.0, 1.0, 1.0};
  double khat0[3] = {1.0, 0.0, 0.0};
};

// The reaching laws of the approach-law study (MODEL.md §12): CFFOP (eq 44) and the
// standard laws it is compared with.
enum class ReachingLaw { Cffop, Exponential, PowerRate, FastPower, DoublePower, SuperTwisting };
// Each is declared once, with its name and keys (models/registry.hpp, builtin_reaching_laws()).
// Delta(t) of the approach-law study: none (Figure 3) or 5 sin t + 0.5 sin(200 pi t) (Figure 4).
enum class ApproachDisturbance { None, Figure4 };
inline const std::vector<std::string> kApproachDisturbances = {"none", "figure4"};

// Scalar approach-law system s' = sat(u(s)) + Delta(t) (MODEL.md §11-12), used for Theorem 2
// and Figures 3-4.
struct ApproachParams {
  ReachingLaw law = ReachingLaw::Cffop;
  ApproachDisturbance disturbance = ApproachDisturbance::None;
  double rho1 = 1.0, rho2 = 1.0, eps = 0.5, alpha = 2.0, beta = 0.5;
  double k1 = 1.5, k2 = 1.1;   // super-twisting gains (assumed)
  double v0 = 0.0;             // super-twisting integral state v(0) (assumed)
  // Super-twisting reaches the second-order sliding set s = s' = 0 through infinitely many
  // crossings of s = 0 in finite time; once V = k2 |s| + (v + Delta)^2 / 2 falls to this level
  // the run holds that set (s' = 0, v + Delta constant). Below about 1e3 k2 atol the crossings
  // are no longer resolved (measured: the spiral stalls and crossings repeat every few
  // microseconds), so 0 means that level, from the solver's atol.
  double sta_hold = 0.0;
  XiForm xi_form = XiForm::Paper;
  double s0 = 2.0;
  double u_max = 0.0;          // output limit; 0 = none
  double band = 0.0;           // terminal root |s| = band; 0 = none
};

// A level the verifier asks to be located: the root |signal_i| - level (SOLVER.md item 2),
// e.g. the settling band of e1. Signals: "e1" (the loop's), "e2" and "s" (the controller's),
// "V1" (the controller's Lyapunov function of Theorem 1, component 0).
struct Threshold {
  std::string signal;
  int component = 0;
  double level = 0.0;
};

}  // namespace settle::models
