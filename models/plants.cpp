// settle/models: the plant models plant.model names and the reaching laws of the approach-law
// system, each declared once (models/registry.hpp): its keys and how its parameters are built.
#include <fmt/core.h>

#include <Eigen/Eigenvalues>

#include "models/registry.hpp"
#include "models/urdf_arm.hpp"

namespace settle::models {
namespace {

const char* const kModel1 = "MODEL.md §1";
// Keys every arm model reads, with their defaults as the docs say them for each model.
const char* const kTauMaxDoc = "actuator limits τ_max [N m], τ_m = sat(τ_c)";
const char* const kTauMaxDefault = "[30, 30] (two_link); the URDF's <limit effort> (urdf)";
const char* const kQ0Default = "[0.2, 2.0] = q_d(0) (assumed) (two_link); zeros (urdf)";
ParamSpec qd0() {
  return per_joint("plant.qd0", 0.0, any_finite(), "initial joint velocities q̇(0) [rad/s]", "MODEL.md §2").defaults("zeros");
}
// The friction keys: zeros (assumed) for the two-link arm, the URDF's <dynamics> for urdf.
std::vector<ParamSpec> frictions() {
  const char* def = "zeros (assumed) (two_link); the URDF's <dynamics> (urdf)";
  return {
      from_model("plant.friction.viscous", at_least(0), def, "true viscous friction f_d [N m s/rad] (plant)", kModel1),
      from_model("plant.friction.coulomb", at_least(0), def, "true Coulomb friction f_c [N m] (plant)", kModel1),
      from_model("plant.friction_nominal.viscous", at_least(0), def, "viscous friction in the controllers' model N̂ [N m s/rad]",
                 "MODEL.md §3"),
      from_model("plant.friction_nominal.coulomb", at_least(0), def, "Coulomb friction in the controllers' model N̂ [N m]",
                 "MODEL.md §3"),
  };
}

// The two-link arm's mass, length and inertia of one link, nominal and true.
void link_params(std::vector<ParamSpec>& out, const char* sym, const char* what, const char* unit, double def1, double def2,
                 const char* def1_text, const char* def2_text, bool plus20) {
  const double d[2] = {def1, def2};
  const char* dt[2] = {def1_text, def2_text};
  for (int i = 0; i < 2; ++i) {
    const std::string key = fmt::format("plant.nominal.{}{}", sym, i + 1);
    const std::string hat = std::string(sym) == "l" ? "" : fmt::format(" {}{}", std::string(sym) == "m" ? "m̂" : "Ĵ", i + 1);
    ParamSpec p = number(key, d[i], greater(0), fmt::format("nominal {} of link {}{} [{}] (controllers)", what, i + 1, hat, unit),
                         kModel1);
    if (dt[i][0]) p.defaults(dt[i]);
    out.push_back(p);
  }
  for (int i = 0; i < 2; ++i) {
    const std::string nom = fmt::format("plant.nominal.{}{}", sym, i + 1);
    ParamSpec p = number(fmt::format("plant.true.{}{}", sym, i + 1), 0.0, greater(0),
                         fmt::format("true {} of link {} [{}] (plant only)", what, i + 1, unit), kModel1);
    // The paper's 20 % uncertainty on masses and inertias (MODEL.md §1); lengths are known.
    if (plus20) p.scaled_from(nom, 12.0, 10.0).defaults("1.2 × " + nom);
    else p.scaled_from(nom, 1.0, 1.0).defaults(nom);
    out.push_back(p);
  }
}

std::vector<ParamSpec> two_link_params() {
  std::vector<ParamSpec> p;
  p.push_back(number("plant.g", 9.8, greater(0), "gravity [m/s^2]; sets both the nominal and the true g", kModel1));
  // Reading order: the nominal values before the true ones whose defaults they are.
  std::vector<ParamSpec> m, l, J;
  link_params(m, "m", "mass", "kg", 0.5, 1.5, "", "", true);
  link_params(l, "l", "length", "m", 1.0, 0.8, "1.0", "", false);
  link_params(J, "J", "inertia", "kg m^2", 5.0, 5.0, "5.0", "5.0", true);
  for (int i = 0; i < 2; ++i)
    for (auto* v : {&m, &l, &J}) p.push_back((*v)[i]);
  for (int i = 2; i < 4; ++i)
    for (auto* v : {&m, &l, &J}) p.push_back((*v)[i]);
  p.push_back(per_joint("plant.tau_max", 30.0, greater(0), kTauMaxDoc, "MODEL.md §1, eq 3, 11").defaults(kTauMaxDefault));
  p.push_back(two_joint("plant.q0", 0.2, 2.0, any_finite(), "initial joint angles q(0) [rad]", "MODEL.md §2").defaults(kQ0Default));
  p.push_back(qd0());
  for (const auto& f : frictions()) {
    ParamSpec x = per_joint(f.key, 0.0, at_least(0), f.doc, f.source);
    x.def_text = f.def_text;
    p.push_back(x);
  }
  return p;
}

// The keys every arm model reads: limits, the initial state and the friction.
void arm_common(const ParamValues& v, PlantParams& P) {
  P.tau_max = v.vec("plant.tau_max");
  P.q0 = v.vec("plant.q0");
  P.qd0 = v.vec("plant.qd0");
  P.friction.viscous = v.vec("plant.friction.viscous");
  P.friction.coulomb = v.vec("plant.friction.coulomb");
  P.friction_nominal.viscous = v.vec("plant.friction_nominal.viscous");
  P.friction_nominal.coulomb = v.vec("plant.friction_nominal.coulomb");
}

void build_two_link(const ParamValues& v, int joints, PlantParams& P) {
  P.joints = joints;
  P.nominal.g = P.truth.g = v.number("plant.g");
  auto arm = [&](const char* set, ArmParams& a) {
    auto x = [&](const char* k) { return v.number(fmt::format("plant.{}.{}", set, k)); };
    a.m1 = x("m1");
    a.m2 = x("m2");
    a.l1 = x("l1");
    a.l2 = x("l2");
    a.J1 = x("J1");
    a.J2 = x("J2");
  };
  arm("nominal", P.nominal);
  arm("true", P.truth);
  arm_common(v, P);
}

const char* const kUrdf = "issue 15";

std::vector<ParamSpec> urdf_params() {
  std::vector<ParamSpec> p = {
      text("plant.urdf", "", true, "the arm's URDF file (urdfdom); joints revolute, continuous, prismatic or fixed", kUrdf),
      text("plant.base_link", "", false, "the URDF link the chain starts from (fixed in the world)", kUrdf),
      text("plant.tip_link", "", false, "the URDF link the chain ends at (the payload's frame)", kUrdf),
      fixed("plant.gravity", {0.0, 0.0, -9.81}, any_finite(), "gravity in the base link's frame [m/s^2]", kUrdf),
      per_joint("plant.armature", 0.0, at_least(0),
                "rotor inertia on M's diagonal [kg m^2] (URDF has none; the paper's J1, J2 are this)", kUrdf)
          .defaults("zeros"),
      per_joint("plant.true.armature_scale", 1.0, greater(0), "true rotor inertia = scale × plant.armature (plant only)", kUrdf)
          .defaults("ones"),
      per_joint("plant.true.mass_scale", 1.0, greater(0),
                "true mass = scale × the URDF's, per joint: the links it moves up to the next joint (plant only)", kUrdf)
          .defaults("ones"),
      per_joint("plant.true.inertia_scale", 1.0, greater(0),
                "true rotational inertia about the COM = scale × the URDF's, per joint as mass_scale (plant only)", kUrdf)
          .defaults("ones"),
      number("plant.true.payload.mass", 0.0, at_least(0), "a rigid payload fixed in the tip link [kg] (plant only)", kUrdf),
      fixed("plant.true.payload.com", {0.0, 0.0, 0.0}, any_finite(), "the payload's centre of mass in the tip link's frame [m]", kUrdf),
      fixed("plant.true.payload.inertia", {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, any_finite(),
            "the payload's inertia about its COM, tip frame: ixx iyy izz ixy ixz iyz [kg m^2]", kUrdf),
      from_model("plant.tau_max", greater(0), kTauMaxDefault, kTauMaxDoc, "MODEL.md §1, eq 3, 11"),
      per_joint("plant.q0", 0.0, any_finite(), "initial joint angles q(0) [rad]", "MODEL.md §2").defaults(kQ0Default),
      choice("plant.position_limits", "record", {"record", "stop"},
             "the URDF's joint position limits: located as events q_upper / q_lower, or stop the run at the first", kUrdf),
      qd0(),
  };
  for (const auto& f : frictions()) p.push_back(f);
  return p;
}

UrdfSpec urdf_spec(const ParamValues& v) {
  UrdfSpec s;
  s.path = v.text("plant.urdf");
  s.base = v.text("plant.base_link");
  s.tip = v.text("plant.tip_link");
  return s;
}

PlantFile load_urdf(const ParamValues& v) {
  const UrdfSpec s = urdf_spec(v);
  const UrdfJoints j = read_urdf_joints(s.path, s.base, s.tip);
  PlantFile f;
  f.joints = j.joints;
  f.defaults["plant.tau_max"] = j.effort;
  f.defaults["plant.friction.viscous"] = f.defaults["plant.friction_nominal.viscous"] = j.damping;
  f.defaults["plant.friction.coulomb"] = f.defaults["plant.friction_nominal.coulomb"] = j.friction;
  return f;
}

void build_urdf(const ParamValues& v, int joints, PlantParams& P) {
  UrdfSpec s = urdf_spec(v);
  const VecN& g = v.vec("plant.gravity");
  s.gravity = {g[0], g[1], g[2]};
  s.armature = v.vec("plant.armature");
  P.joints = joints;
  const auto nominal = std::make_shared<UrdfArm>(s);
  P.nominal_model = nominal;
  UrdfTruth t;
  t.mass_scale = v.vec("plant.true.mass_scale");
  t.inertia_scale = v.vec("plant.true.inertia_scale");
  t.payload_mass = v.number("plant.true.payload.mass");
  const VecN& c = v.vec("plant.true.payload.com");
  const VecN& I = v.vec("plant.true.payload.inertia");
  t.payload_com = {c[0], c[1], c[2]};
  for (int i = 0; i < 6; ++i) t.payload_inertia[static_cast<std::size_t>(i)] = I[i];
  Eigen::Matrix3d Ip;
  Ip << I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2];
  if (Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(Ip).eigenvalues().minCoeff() < -1e-12 * std::max(1.0, Ip.cwiseAbs().maxCoeff()))
    throw std::invalid_argument("plant.true.payload.inertia: expected a positive semi-definite inertia (ixx iyy izz ixy ixz iyz)");
  const UrdfJoints& joints_of_file = nominal->joint_info();
  P.q_lower = joints_of_file.lower;
  P.q_upper = joints_of_file.upper;
  // A start outside a joint's range would make its limit root fire on the way back in.
  const VecN& q0 = v.vec("plant.q0");
  for (int i = 0; i < joints; ++i)
    if (q0[i] < P.q_lower[i] || q0[i] > P.q_upper[i])
      throw std::invalid_argument(fmt::format("plant.q0: expected every element within the URDF's limits of its joint "
                                              "(got {} at element {}; joint \"{}\" has [{}, {}])",
                                              q0[i], i + 1, joints_of_file.names[static_cast<std::size_t>(i)], P.q_lower[i],
                                              P.q_upper[i]));
  P.stop_at_limits = v.choice("plant.position_limits") == "stop";
  s.truth = &t;
  s.armature = (v.vec("plant.armature").array() * v.vec("plant.true.armature_scale").array()).matrix();
  P.truth_model = std::make_shared<UrdfArm>(s);
  arm_common(v, P);
}

const char* const kLaw = "MODEL.md §11, §12, eq 44";
const char* const kXi = "MODEL.md §12, eq 44";

ParamSpec rho1() {
  return number("approach.rho1", 1.0, at_least(0),
                "linear gain ρ1 (CFFOP, exponential, fast power; the sig^α gain of the double power law)", kLaw)
      .defaults("1 (Figure 3)");
}
ParamSpec rho2() {
  return number("approach.rho2", 1.0, greater(0), "power-term (or sign-term) gain ρ2", kLaw).defaults("1 (Figure 3)");
}
ParamSpec eps() { return number("approach.eps", 0.5, greater(0), "Ξ branch threshold ε3", kXi).defaults("0.5 (Figure 3)"); }
ParamSpec alpha() { return number("approach.alpha", 2.0, at_least(1), "Ξ outer power α3", kXi).defaults("2 (Figure 3)"); }
ParamSpec beta() { return number("approach.beta", 0.5, open_interval(0, 1), "Ξ inner power β2", kXi).defaults("0.5 (Figure 3)"); }

ReachingLawInfo law(ReachingLaw l, const char* name, const char* doc, std::vector<ParamSpec> params) {
  ReachingLawInfo r;
  r.law = l;
  r.name = name;
  r.doc = doc;
  r.source = "MODEL.md §12";
  r.params = std::move(params);
  return r;
}

void build_approach(const ParamValues& v, ApproachParams& A) {
  A.law = ReachingLaw::Cffop;
  for (const auto& l : builtin_reaching_laws())
    if (l.name == v.choice("approach.law")) A.law = l.law;
  A.disturbance = v.choice("approach.disturbance") == "figure4" ? ApproachDisturbance::Figure4 : ApproachDisturbance::None;
  A.rho1 = v.number("approach.rho1");
  A.rho2 = v.number("approach.rho2");
  A.k1 = v.number("approach.k1");
  A.k2 = v.number("approach.k2");
  A.v0 = v.number("approach.v0");
  A.sta_hold = v.number("approach.sta_hold");
  A.eps = v.number("approach.eps");
  A.alpha = v.number("approach.alpha");
  A.beta = v.number("approach.beta");
  A.xi_form = v.choice("approach.xi_form") == "continuous" ? XiForm::Continuous : XiForm::Paper;
  A.s0 = v.number("approach.s0");
  A.u_max = v.number("approach.u_max");
  A.band = v.number("approach.band");
}

}  // namespace

const std::vector<ReachingLawInfo>& builtin_reaching_laws() {
  static const std::vector<ReachingLawInfo> all = {
      law(ReachingLaw::Cffop, "cffop", "CFFOP −ρ1 s − ρ2 Ξ(s) (eq 44)",
          {rho1(), rho2(), eps(), alpha(), beta(),
           choice("approach.xi_form", "paper", kXiForms, "Ξ as printed or continuous (as controller.xi_form)", "MODEL.md §6")}),
      law(ReachingLaw::Exponential, "exponential", "exponential −ρ1 s − ρ2 sign(s)", {rho1(), rho2()}),
      law(ReachingLaw::PowerRate, "power_rate", "power-rate −ρ2 sig^β(s)", {rho2(), beta()}),
      law(ReachingLaw::FastPower, "fast_power", "fast power −ρ1 s − ρ2 sig^β(s)", {rho1(), rho2(), beta()}),
      law(ReachingLaw::DoublePower, "double_power", "double power −ρ1 sig^α(s) − ρ2 sig^β(s)", {rho1(), rho2(), alpha(), beta()}),
      law(ReachingLaw::SuperTwisting, "super_twisting", "super-twisting −k1 sig^{1/2}(s) + v, v' = −k2 sign(s)",
          {number("approach.k1", 1.5, greater(0), "super-twisting gain k1 of −k1 sig^{1/2}(s)", "MODEL.md §12").defaults("1.5 (assumed)"),
           number("approach.k2", 1.1, greater(0), "super-twisting gain k2 of v' = −k2 sign(s)", "MODEL.md §12").defaults("1.1 (assumed)"),
           number("approach.v0", 0.0, any_finite(), "super-twisting initial integral state v(0)", "MODEL.md §12").defaults("0 (assumed)"),
           number("approach.sta_hold", 0.0, at_least(0),
                  "super-twisting: hold the second-order sliding set s = s' = 0 once k2|s| + (v + Δ)²/2 falls to this level "
                  "(only when k2 > sup|Δ'|); 0 = 1e3 k2 solver.atol, the smallest level whose crossings the integrator resolves",
                  "SOLVER.md item 4")
               .defaults("0 (= 1e3 k2 atol)")}),
  };
  return all;
}

const std::string& reaching_law_name(ReachingLaw l) {
  for (const auto& r : builtin_reaching_laws())
    if (r.law == l) return r.name;
  throw std::logic_error("a reaching law without a declaration");
}

const std::vector<PlantModelInfo>& builtin_plant_models() {
  static const std::vector<PlantModelInfo> all = [] {
    PlantModelInfo arm;
    arm.name = "two_link";
    arm.doc = "the paper's two-link arm (closed form)";
    arm.source = kModel1;
    arm.joints = 2;
    arm.tables = {"plant", "reference", "disturbance", "controller"};
    arm.params = two_link_params();
    arm.arm = [](const ParamValues& v, int n, PlantParams& out) { build_two_link(v, n, out); };
    PlantModelInfo urdf;
    urdf.name = "urdf";
    urdf.doc = "any serial arm from a URDF file (urdfdom, Orocos KDL)";
    urdf.source = kUrdf;
    urdf.tables = arm.tables;
    urdf.params = urdf_params();
    urdf.load = load_urdf;
    urdf.arm = build_urdf;
    PlantModelInfo ap;
    ap.name = "approach_law";
    ap.doc = "the scalar approach-law system s' = sat(u(s)) + Δ(t)";
    ap.source = "MODEL.md §11, §12";
    ap.tables = {"approach"};
    ap.params = {
        choice("approach.disturbance", "none", kApproachDisturbances,
               "Δ(t) added to s': none (Figure 3) or 5 sin t + 0.5 sin(200πt) (Figure 4)", "MODEL.md §12"),
        number("approach.s0", 2.0, any_finite(), "initial value s(0)", "MODEL.md §12").defaults("2 (assumed)"),
        number("approach.u_max", 0.0, at_least(0), "output limit |u| <= u_max; 0 = none", "MODEL.md §12"),
        number("approach.band", 0.0, at_least(0), "stop when |s| reaches this band (a terminal root); 0 = run to t_final",
               "MODEL.md §11"),
    };
    ap.approach = [](const ParamValues& v, ApproachParams& out) { build_approach(v, out); };
    return std::vector<PlantModelInfo>{std::move(arm), std::move(ap), std::move(urdf)};
  }();
  return all;
}

const Family& reaching_law_family() {
  static const Family f = make_family(
      builtin_reaching_laws(), "approach.law", "cffop", true,
      "reaching law u(s): CFFOP −ρ1 s − ρ2 Ξ(s); exponential −ρ1 s − ρ2 sign(s); power-rate −ρ2 sig^β(s); fast power "
      "−ρ1 s − ρ2 sig^β(s); double power −ρ1 sig^α(s) − ρ2 sig^β(s); super-twisting −k1 sig^{1/2}(s) + v, v' = −k2 sign(s)",
      "MODEL.md §12, eq 44");
  return f;
}
const Family& plant_model_family() {
  static const Family f = [] {
    Family f = make_family(
      builtin_plant_models(), "plant.model", "two_link", false,
      "plant model: the two-link arm, or the scalar approach-law system s' = sat(−ρ1 s − ρ2 Ξ(s)) of the [approach] table "
      "(then no other plant, reference, disturbance or controller key may be given)",
      "MODEL.md §1, §11, §12");
    f.show_joints = false;
    return f;
  }();
  return f;
}

}  // namespace settle::models
