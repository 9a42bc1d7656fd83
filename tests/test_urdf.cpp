// Any serial arm from URDF (issue 15): KDL's dynamics against independent formulations, the
// invariants, the paper's arm as a URDF against the closed form and against paper_case1, and
// every kind of bad URDF input as one line with exit 2.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/arm.hpp"
#include "models/urdf_arm.hpp"

namespace {

using namespace settle;
using models::MatN;
using models::VecN;
namespace fs = std::filesystem;

std::string urdf(const char* name) { return std::string(SETTLE_SOURCE_DIR) + "/data/urdf/" + name; }

models::UrdfSpec spec(const char* file, const char* base, const char* tip, std::array<double, 3> g, VecN armature = {}) {
  models::UrdfSpec s;
  s.path = urdf(file);
  s.base = base;
  s.tip = tip;
  s.gravity = g;
  s.armature = std::move(armature);
  return s;
}

VecN random_vec(std::mt19937& rng, int n, double span) {
  std::uniform_real_distribution<double> u(-span, span);
  VecN v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

// C(q, q') q' from the Christoffel symbols of a mass matrix function (central differences).
template <class MassFn>
VecN christoffel_cqd(const MassFn& M_of, const VecN& q, const VecN& qd) {
  const int n = static_cast<int>(q.size());
  const double h = 1e-6;
  std::vector<Eigen::MatrixXd> dM(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    VecN a = q, b = q;
    a[i] += h;
    b[i] -= h;
    dM[static_cast<std::size_t>(i)] = (M_of(a) - M_of(b)) / (2 * h);
  }
  VecN c = VecN::Zero(n);
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        c[k] += (dM[static_cast<std::size_t>(i)](k, j) - 0.5 * dM[static_cast<std::size_t>(k)](i, j)) * qd[i] * qd[j];
  return c;
}

TEST(Urdf, PaperArmIsTheClosedForm) {
  // The two-link arm as a URDF (point masses, J1 and J2 as armature) is MODEL.md §1's M, C q'
  // and G to 1e-12 at random states, nominal and true (+20 % masses and rotor inertias).
  models::ArmParams nom;
  models::ArmParams tru = nom;
  tru.m1 = 0.5 * 1.2;
  tru.m2 = 1.5 * 1.2;
  tru.J1 = tru.J2 = 5.0 * 1.2;
  const models::TwoLinkArm closed_nom(nom), closed_tru(tru);
  VecN arm(2);
  arm << 5.0, 5.0;
  const models::UrdfArm kdl_nom(spec("paper_two_link.urdf", "base", "link2", {0, 0, -9.8}, arm));
  models::UrdfTruth t;
  t.mass_scale = VecN::Constant(2, 1.2);
  t.inertia_scale = VecN::Ones(2);
  models::UrdfSpec ts = spec("paper_two_link.urdf", "base", "link2", {0, 0, -9.8}, arm * 1.2);
  ts.truth = &t;
  const models::UrdfArm kdl_tru(ts);
  std::mt19937 rng(15);
  for (int k = 0; k < 100; ++k) {
    const VecN q = random_vec(rng, 2, 3.0), qd = random_vec(rng, 2, 4.0);
    for (auto [kdl, closed] : {std::pair{&kdl_nom, &closed_nom}, std::pair{&kdl_tru, &closed_tru}}) {
      MatN M1, M2;
      VecN c1, c2, G1, G2;
      kdl->mass(q, M1);
      closed->mass(q, M2);
      kdl->coriolis_qd(q, qd, c1);
      closed->coriolis_qd(q, qd, c2);
      kdl->gravity(q, G1);
      closed->gravity(q, G2);
      EXPECT_LT(rel(M1, M2), 1e-12);
      EXPECT_LT(rel(c1, c2), 1e-12) << c1.transpose() << " vs " << c2.transpose();
      EXPECT_LT(rel(G1, G2), 1e-12) << G1.transpose() << " vs " << G2.transpose();
      EXPECT_NEAR(kdl->potential(q), closed->potential(q), 1e-12 * std::max(1.0, std::abs(closed->potential(q))));
    }
  }
}

TEST(Urdf, PaperCase1FromTheUrdfReproducesTheClosedFormRun) {
  // paper_case1 with the arm from the URDF: the same indices as the closed-form arm to 1e-6
  // relative (10 × the run's rtol; the dynamics agree to 1e-15 and the runs' roundoff differs).
  const auto a = data::simulate(data::load_scenario(settle_test::scen("paper_case1")));
  const auto b = data::simulate(data::load_scenario(settle_test::scen("paper_case1_urdf")));
  ASSERT_EQ(a.summary.status, solver::Status::Ok);
  ASSERT_EQ(b.summary.status, solver::Status::Ok);
  EXPECT_EQ(b.scenario.model_name(), "urdf");
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(b.metrics.iae[i], a.metrics.iae[i], 1e-6 * a.metrics.iae[i]) << i;
    EXPECT_NEAR(b.metrics.itae[i], a.metrics.itae[i], 1e-6 * a.metrics.itae[i]) << i;
    EXPECT_NEAR(b.metrics.isv_m[i], a.metrics.isv_m[i], 1e-6 * a.metrics.isv_m[i]) << i;
    EXPECT_NEAR(b.metrics.isv_c[i], a.metrics.isv_c[i], 1e-6 * a.metrics.isv_c[i]) << i;
  }
}

// --- the planar three-joint arm: Lagrange from its link Jacobians, written here ----------
struct Planar3 {
  double L[3] = {0.5, 0.4, 0.3}, m[3] = {2.0, 1.5, 1.0}, g = 9.81;
  double I(int i) const { return m[i] * L[i] * L[i] / 12.0; }
  // The COM Jacobian rows (x, z) of rod i, and its height.
  Eigen::Matrix<double, 2, 3> Jv(const VecN& q, int i, double* z) const {
    Eigen::Matrix<double, 2, 3> J = Eigen::Matrix<double, 2, 3>::Zero();
    double th[3], acc = 0;
    for (int k = 0; k < 3; ++k) th[k] = (acc += q[k]);
    *z = 0;
    for (int k = 0; k <= i; ++k) {
      const double len = k < i ? L[k] : L[k] / 2;
      *z += len * std::sin(th[k]);
      for (int j = 0; j <= k; ++j) {
        J(0, j) += -len * std::sin(th[k]);
        J(1, j) += len * std::cos(th[k]);
      }
    }
    return J;
  }
  Eigen::MatrixXd M(const VecN& q) const {
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3, 3);
    for (int i = 0; i < 3; ++i) {
      double z;
      const auto J = Jv(q, i, &z);
      Eigen::RowVector3d Jw = Eigen::RowVector3d::Zero();
      for (int j = 0; j <= i; ++j) Jw[j] = 1.0;
      out += m[i] * J.transpose() * J + I(i) * Jw.transpose() * Jw;
    }
    return out;
  }
  VecN G(const VecN& q) const {
    VecN out = VecN::Zero(3);
    for (int i = 0; i < 3; ++i) {
      double z;
      out += m[i] * g * Jv(q, i, &z).row(1).transpose();
    }
    return out;
  }
};

// KDL's M, C q' and G against an independent model's at random states (C q' from the
// Christoffel symbols of its M).
template <class Ref>
void expect_matches(const models::UrdfArm& kdl, const Ref& ref, int n, unsigned seed, int samples, double qd_span) {
  ASSERT_EQ(kdl.joints(), n);
  std::mt19937 rng(seed);
  for (int k = 0; k < samples; ++k) {
    const VecN q = random_vec(rng, n, 3.0), qd = random_vec(rng, n, qd_span);
    MatN M;
    VecN c, G;
    kdl.mass(q, M);
    kdl.coriolis_qd(q, qd, c);
    kdl.gravity(q, G);
    EXPECT_LT(rel(M, ref.M(q)), 1e-12);
    EXPECT_LT(rel(G, ref.G(q)), 1e-12);
    EXPECT_LT(rel(c, christoffel_cqd([&](const VecN& x) { return ref.M(x); }, q, qd)), 1e-7);
  }
}

TEST(Urdf, Planar3MatchesLagrangeFromItsLinkJacobians) {
  expect_matches(models::UrdfArm(spec("planar3.urdf", "base", "tool0", {0, 0, -9.81})), Planar3{}, 3, 3, 50, 3.0);
}

// --- the six-joint UR5: spatial Lagrange from the DH table, written here ----------------
// Universal Robots' published DH parameters, masses and centres of mass, and the cylinder
// inertias the URDF's comment states (data/urdf/ur5.urdf).
struct Ur5 {
  double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  double al[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  double m[6] = {3.7, 8.393, 2.33, 1.219, 1.219, 0.1879};
  double com[6][3] = {{0, -0.02561, 0.00193}, {0.2125, 0, 0.11336}, {0.15, 0, 0.0265},
                      {0, -0.0018, 0.01634}, {0, 0.0018, 0.01634}, {0, 0, -0.001159}};
  Eigen::Vector3d g{0, 0, -9.81};
  Eigen::Matrix3d inertia(int i) const {
    const double r = 0.06, h[6] = {0.12, 0.425, 0.39225, 0.12, 0.12, 0.04};
    const double ia = m[i] * r * r / 2, ip = m[i] * (3 * r * r + h[i] * h[i]) / 12;
    const bool along_x = i == 1 || i == 2;
    return Eigen::Vector3d(along_x ? ia : ip, ip, along_x ? ip : ia).asDiagonal();
  }
  // Each link's COM Jacobian (6 x 6: linear over angular) and COM height, by the DH frames.
  void jacobians(const VecN& q, std::vector<Eigen::Matrix<double, 6, 6>>& J, std::vector<Eigen::Matrix3d>& R,
                 std::vector<Eigen::Vector3d>& c) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::vector<Eigen::Vector3d> z(6), p(6);
    J.assign(6, Eigen::Matrix<double, 6, 6>::Zero());
    R.resize(6);
    c.resize(6);
    for (int i = 0; i < 6; ++i) {
      z[static_cast<std::size_t>(i)] = T.linear().col(2);
      p[static_cast<std::size_t>(i)] = T.translation();
      T = T * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(a[i], 0, d[i]) *
          Eigen::AngleAxisd(al[i], Eigen::Vector3d::UnitX());
      R[static_cast<std::size_t>(i)] = T.linear();
      c[static_cast<std::size_t>(i)] = T * Eigen::Vector3d(com[i][0], com[i][1], com[i][2]);
      for (int j = 0; j <= i; ++j) {
        J[static_cast<std::size_t>(i)].block<3, 1>(0, j) =
            z[static_cast<std::size_t>(j)].cross(c[static_cast<std::size_t>(i)] - p[static_cast<std::size_t>(j)]);
        J[static_cast<std::size_t>(i)].block<3, 1>(3, j) = z[static_cast<std::size_t>(j)];
      }
    }
  }
  Eigen::MatrixXd M(const VecN& q) const {
    std::vector<Eigen::Matrix<double, 6, 6>> J;
    std::vector<Eigen::Matrix3d> R;
    std::vector<Eigen::Vector3d> c;
    jacobians(q, J, R, c);
    Eigen::MatrixXd out = Eigen::MatrixXd::Zero(6, 6);
    for (std::size_t i = 0; i < 6; ++i) {
      const auto Jv = J[i].topRows<3>(), Jw = J[i].bottomRows<3>();
      out += m[i] * Jv.transpose() * Jv + Jw.transpose() * (R[i] * inertia(static_cast<int>(i)) * R[i].transpose()) * Jw;
    }
    return out;
  }
  VecN G(const VecN& q) const {
    std::vector<Eigen::Matrix<double, 6, 6>> J;
    std::vector<Eigen::Matrix3d> R;
    std::vector<Eigen::Vector3d> c;
    jacobians(q, J, R, c);
    VecN out = VecN::Zero(6);
    for (std::size_t i = 0; i < 6; ++i) out -= m[i] * J[i].topRows<3>().transpose() * g;
    return out;
  }
};

TEST(Urdf, Ur5MatchesSpatialLagrangeFromTheDhTable) {
  // The URDF's frames, inertials and KDL's recursive dynamics against the published DH table
  // and a Jacobian-based Lagrange formulation that shares no code with either.
  expect_matches(models::UrdfArm(spec("ur5.urdf", "base_link", "tool0", {0, 0, -9.81})), Ur5{}, 6, 6, 30, 2.0);
}

TEST(Urdf, MassMatrixIsSpdAndThePowerIdentityHolds) {
  // M symmetric positive definite; q'^T M' q' = 2 q'^T C q' (the power form of M' - 2C skew);
  // G = dP/dq (the potential the energy uses is the gravity the dynamics use).
  for (auto [file, tip, n] : {std::tuple{"planar3.urdf", "tool0", 3}, std::tuple{"ur5.urdf", "tool0", 6}}) {
    const models::UrdfArm kdl(spec(file, std::string(file) == "ur5.urdf" ? "base_link" : "base", tip, {0, 0, -9.81}));
    std::mt19937 rng(42);
    for (int k = 0; k < 30; ++k) {
      const VecN q = random_vec(rng, n, 3.0), qd = random_vec(rng, n, 2.0);
      MatN M, Ma, Mb;
      VecN c, G;
      kdl.mass(q, M);
      EXPECT_LT((M - M.transpose()).norm(), 1e-14 * M.norm()) << file;
      EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(M).info(), Eigen::Success) << file;
      const double h = 1e-6;
      kdl.mass(q + h * qd, Ma);
      kdl.mass(q - h * qd, Mb);
      const double qMdq = qd.dot((Ma - Mb) / (2 * h) * qd);
      kdl.coriolis_qd(q, qd, c);
      EXPECT_NEAR(qMdq, 2 * qd.dot(c), 1e-7 * std::max(1.0, std::abs(qMdq))) << file;
      kdl.gravity(q, G);
      VecN bias;  // the loop's one-pass C q' + G
      kdl.bias(q, qd, bias);
      EXPECT_LT(rel(bias, c + G), 1e-13) << file;
      for (int i = 0; i < n; ++i) {
        VecN a = q, b = q;
        a[i] += h;
        b[i] -= h;
        EXPECT_NEAR((kdl.potential(a) - kdl.potential(b)) / (2 * h), G[i], 1e-7 * std::max(1.0, G.norm())) << file;
      }
    }
  }
}

TEST(Urdf, EnergyIsConservedWithZeroTorqueAndNoFriction) {
  for (auto [file, base, tip, q0] :
       {std::tuple{"planar3.urdf", "base", "tool0", "[0.3, -0.6, 1.1]"},
        std::tuple{"ur5.urdf", "base_link", "tool0", "[0.3, -1.2, 1.0, -0.4, 0.7, 0.2]"}}) {
    const std::string n = std::string(file) == "ur5.urdf" ? "6" : "3";
    const std::string zeros = n == "6" ? "[0, 0, 0, 0, 0, 0]" : "[0, 0, 0]";
    const data::Scenario sc = data::parse_scenario(
        "", "x.toml",
        {"plant.model=\"urdf\"", std::string("plant.urdf=\"") + urdf(file) + "\"", std::string("plant.base_link=\"") + base + "\"",
         std::string("plant.tip_link=\"") + tip + "\"", std::string("plant.q0=") + q0, "plant.qd0=" + zeros,
         "plant.friction.viscous=" + zeros, "plant.friction_nominal.viscous=" + zeros, "reference.kind=\"constant\"",
         "reference.value=" + zeros, "disturbance.kind=\"none\"", "controller.kind=\"none\"", "solver.method=\"dp45\"",
         "solver.rtol=1e-12", "solver.atol=1e-12", "solver.t_final=10", "solver.output_rate=0"});
    const auto loop = data::closed_loop(sc, {});
    std::vector<double> x0(loop->num_states());
    loop->initial_state(0, x0.data());
    const double E0 = loop->energy(x0.data());
    const auto sum = solver::integrate(*loop, sc.solver);
    ASSERT_EQ(sum.status, solver::Status::Ok) << file << ": " << sum.message;
    const double E1 = loop->energy(sum.x_end.data());
    EXPECT_NEAR(E1, E0, 1e-9 * std::max(1.0, std::abs(E0))) << file << " E0 = " << E0;
  }
}

TEST(Urdf, JointPositionLimitsAreLocatedEventsThatMayStopTheRun) {
  // The planar arm falls from rest under gravity with no torque; joint 1 with <limit
  // lower="-0.2"> crosses it: an event q_lower at q1 = -0.2, and with "stop" the run ends there.
  const fs::path dir = fs::temp_directory_path() / "settle_urdf_limits";
  fs::create_directories(dir);
  std::string text = settle_test::slurp(urdf("planar3.urdf"));
  const std::string from = "<limit lower=\"-3.14159\" upper=\"3.14159\" effort=\"60\"";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "<limit lower=\"-0.2\" upper=\"3.14159\" effort=\"60\"");
  std::ofstream((dir / "limited.urdf").string()) << text;
  for (const char* mode : {"record", "stop"}) {
    const data::Scenario sc = data::parse_scenario(
        "", "x.toml",
        {"plant.model=\"urdf\"", "plant.urdf=\"" + (dir / "limited.urdf").string() + "\"", "plant.base_link=\"base\"",
         "plant.tip_link=\"tool0\"", std::string("plant.position_limits=\"") + mode + "\"", "reference.kind=\"constant\"",
         "reference.value=[0, 0, 0]", "disturbance.kind=\"none\"", "controller.kind=\"none\"", "solver.t_final=2",
         "solver.rtol=1e-10", "solver.atol=1e-12", "solver.output_rate=0"});
    const auto run = data::simulate(sc);
    const data::EventRow* hit = nullptr;
    for (const auto& e : run.events)
      if (e.kind == "q_lower" && e.component == 0 && !hit) hit = &e;
    ASSERT_NE(hit, nullptr) << mode;
    EXPECT_EQ(hit->direction, -1);
    if (std::string(mode) == "stop") {
      EXPECT_EQ(run.summary.status, solver::Status::Terminated);
      EXPECT_NEAR(run.summary.t_end, hit->t, 1e-12);
      EXPECT_NEAR(run.summary.x_end[0], -0.2, 1e-9);
    } else {
      EXPECT_EQ(run.summary.status, solver::Status::Ok);
      EXPECT_EQ(run.summary.t_end, 2.0);
    }
  }
  fs::remove_all(dir);
}

// --- bad input: one line naming the file and the element, exit 2, nothing written --------
struct BadUrdf {
  const char* name;
  std::string edit_from, edit_to;  // a change to planar3.urdf ("" = the file as given below)
  std::string fragment;
};

TEST(Urdf, BadInputIsOneLineAndWritesNothing) {
  const fs::path dir = fs::temp_directory_path() / "settle_urdf_bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string good = settle_test::slurp(urdf("planar3.urdf"));
  const std::vector<BadUrdf> cases = {
      {"missing", "", "", "cannot read the URDF file"},
      {"malformed", "<robot name=\"planar3\">", "<robot name=\"planar3\"><link", "not a valid URDF"},
      {"floating", "<joint name=\"joint2\" type=\"revolute\">", "<joint name=\"joint2\" type=\"floating\">",
       "joint \"joint2\": type \"floating\" is not supported (revolute, continuous, prismatic, fixed)"},
      {"mass", "<mass value=\"1.5\"/>", "<mass value=\"-1.5\"/>", "link \"link2\": <mass> must be > 0"},
      {"inertia", "iyy=\"0.02\" iyz=\"0\" izz=\"0.02\"", "iyy=\"-0.02\" iyz=\"0\" izz=\"0.02\"",
       "link \"link2\": <inertia> is not positive semi-definite"},
      {"effort", "effort=\"40\"", "effort=\"0\"", "joint \"joint2\": no <limit effort> > 0"},
      {"mimic", "effort=\"40\" velocity=\"10\"/>", "effort=\"40\" velocity=\"10\"/><mimic joint=\"joint1\"/>",
       "joint \"joint2\": <mimic> is not supported"},
  };
  for (const auto& c : cases) {
    const fs::path f = dir / (std::string(c.name) + ".urdf");
    if (std::string(c.name) != "missing") {
      std::string text = good;
      const auto at = text.find(c.edit_from);
      ASSERT_NE(at, std::string::npos) << c.name;
      text.replace(at, c.edit_from.size(), c.edit_to);
      std::ofstream(f) << text;
    }
    const fs::path scen = dir / (std::string(c.name) + ".toml");
    std::ofstream(scen) << "[plant]\nmodel = \"urdf\"\nurdf = \"" << f.filename().string()
                        << "\"\nbase_link = \"base\"\ntip_link = \"tool0\"\n[reference]\nkind = \"constant\"\nvalue = [0, 0, 0]\n"
                        << "[disturbance]\nkind = \"none\"\n[controller]\nkind = \"none\"\n";
    const fs::path out = dir / (std::string(c.name) + ".h5");
    const auto r = settle_test::sh(settle_test::bin() + " simulate " + scen.string() + " -o " + out.string());
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << c.name << ": " << r.text;
    EXPECT_NE(r.text.find(c.fragment), std::string::npos) << c.name << ": " << r.text;
    EXPECT_NE(r.text.find(scen.string() + ":3: plant.urdf: "), std::string::npos) << c.name << ": " << r.text;
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
  // The scenario's own mistakes: links, the chain, the joint count, the truth, gain lengths.
  std::ofstream(dir / "good.urdf") << good;
  const std::string head = "[plant]\nmodel = \"urdf\"\nurdf = \"good.urdf\"\n";
  const std::string rest = "[reference]\nkind = \"constant\"\nvalue = [0, 0, 0]\n[disturbance]\nkind = \"none\"\n";
  const std::vector<std::pair<std::string, std::string>> scenario_cases = {
      {"base_link = \"nope\"\ntip_link = \"tool0\"\n", "no link \"nope\" (plant.base_link)"},
      {"base_link = \"base\"\ntip_link = \"hand\"\n", ":5: plant.tip_link: "},  // placed at the key at fault
      {"base_link = \"base\"\ntip_link = \"hand\"\n", "no link \"hand\" (plant.tip_link)"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\nq0 = [0, 4, 0]\n",
       "plant.q0: expected every element within the URDF's limits of its joint (got 4 at element 2"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\nposition_limits = \"stop\"\n" + rest + "[solver]\nmode = \"rk4\"\n",
       "plant.position_limits: expected \"record\" with a fixed-step solver.mode"},
      {"base_link = \"link2\"\ntip_link = \"link1\"\n", "link \"link1\" is not below link \"link2\": no chain between them"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\njoints = 2\n", "plant.joints: expected 3 for this URDF chain (3 movable joints) (got 2)"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\n[plant.true]\nmass_scale = [1, 0, 1]\n",
       "plant.true.mass_scale: expected every element > 0 (got 0.0 at element 2)"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\n[plant.true.payload]\nmass = -1\n",
       "plant.true.payload.mass: expected a number >= 0 (got -1.0)"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\n[plant.true.payload]\ninertia = [1, 1, 1, 5, 0, 0]\n",
       "plant.true.payload.inertia: expected a positive semi-definite inertia"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\n[plant.nominal]\nm1 = 1\n",
       "plant.nominal.m1: not used by plant.model = \"urdf\" (a key of plant.model = \"two_link\")"},
      {"base_link = \"base\"\ntip_link = \"tool0\"\n" + rest + "[controller]\np1 = [2, 2]\n",
       "controller.p1: expected an array of 3 numbers (got array of 2 elements)"},
  };
  {  // a device is not read (it would be read forever)
    std::ofstream(dir / "dev.toml") << "[plant]\nmodel = \"urdf\"\nurdf = \"/dev/zero\"\nbase_link = \"base\"\ntip_link = \"tool0\"\n";
    const auto r = settle_test::sh(settle_test::bin() + " simulate " + (dir / "dev.toml").string());
    EXPECT_EQ(r.code, 2) << r.text;
    EXPECT_NE(r.text.find("/dev/zero: cannot read the URDF file (not a regular file)"), std::string::npos) << r.text;
  }
  int k = 0;
  for (const auto& [body, fragment] : scenario_cases) {
    const fs::path scen = dir / ("s" + std::to_string(k++) + ".toml");
    std::ofstream(scen) << head << body << (body.find("[reference]") == std::string::npos ? rest : "");
    const auto r = settle_test::sh(settle_test::bin() + " simulate " + scen.string() + " -o " + (dir / "s.h5").string());
    EXPECT_EQ(r.code, 2) << body << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << r.text;
    EXPECT_NE(r.text.find(fragment), std::string::npos) << r.text;
    EXPECT_FALSE(fs::exists(dir / "s.h5"));
  }
  fs::remove_all(dir);
}

}  // namespace
