// The arm: M symmetric positive definite, M' - 2C skew-symmetric, C q' as printed, G = dP/dq,
// and energy conserved with zero torque and no friction (MODEL.md §1).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "models/arm.hpp"
#include "models/closed_loop.hpp"
#include "models/registry.hpp"
#include "solver/hybrid.hpp"

using namespace settle::models;

namespace {
ArmParams nominal() { return ArmParams{}; }
ArmParams truth() {
  ArmParams p;
  p.m1 *= 1.2; p.m2 *= 1.2; p.J1 *= 1.2; p.J2 *= 1.2;
  return p;
}
VecN vec2(double a, double b) { VecN v(2); v << a, b; return v; }
}  // namespace

TEST(Arm, MassIsSymmetricPositiveDefinite) {
  TwoLinkArm arm(truth());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int k = 0; k < 200; ++k) {
    MatN M;
    arm.mass(vec2(u(rng), u(rng)), M);
    EXPECT_EQ(M(0, 1), M(1, 0));
    const Eigen::MatrixXd Md = M;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Md);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(Arm, MdotMinusTwoCIsSkewSymmetric) {
  TwoLinkArm arm(truth());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int k = 0; k < 100; ++k) {
    const VecN q = vec2(u(rng), u(rng)), qd = vec2(u(rng), u(rng));
    // M' along the motion by a 4th-order central difference.
    const double h = 1e-4;
    MatN Mp2, Mp1, Mm1, Mm2, C;
    arm.mass(q + 2 * h * qd, Mp2); arm.mass(q + h * qd, Mp1);
    arm.mass(q - h * qd, Mm1); arm.mass(q - 2 * h * qd, Mm2);
    const Eigen::MatrixXd Md = (-Mp2 + 8 * Mp1 - 8 * Mm1 + Mm2) / (12 * h);
    arm.coriolis(q, qd, C);
    const Eigen::MatrixXd S = Md - 2 * Eigen::MatrixXd(C);
    EXPECT_LT((S + S.transpose()).norm(), 1e-9 * (1 + Md.norm()));
  }
}

TEST(Arm, CoriolisTimesVelocityIsThePrintedProduct) {
  const ArmParams p = truth();
  TwoLinkArm arm(p);
  const VecN q = vec2(0.4, -1.1), qd = vec2(0.7, -2.3);
  MatN C;
  arm.coriolis(q, qd, C);
  const VecN Cq = C * qd;
  const double h = p.m2 * p.l1 * p.l2 * std::sin(q[1]);
  EXPECT_NEAR(Cq[0], -h * qd[1] * qd[1] - 2 * h * qd[0] * qd[1], 1e-14);
  EXPECT_NEAR(Cq[1], h * qd[0] * qd[0], 1e-14);
}

TEST(Arm, GravityIsGradientOfPotential) {
  TwoLinkArm arm(truth());
  const VecN q = vec2(0.9, 2.2);
  VecN G;
  arm.gravity(q, G);
  const double h = 1e-6;
  for (int i = 0; i < 2; ++i) {
    VecN a = q, b = q;
    a[i] -= h; b[i] += h;
    EXPECT_NEAR((arm.potential(b) - arm.potential(a)) / (2 * h), G[i], 1e-7);
  }
}

TEST(Arm, EnergyConservedWithZeroTorqueAndNoFriction) {
  PlantParams pp;
  pp.nominal = nominal();
  pp.truth = truth();
  pp.tau_max = vec2(30, 30);
  pp.q0 = vec2(0.5, 1.5);
  pp.qd0 = vec2(1.0, -0.5);
  ReferenceConfig rp;
  rp.info = &builtin_references().front();  // eq 46
  ClosedLoop loop(pp, rp.make(2), Disturbance({}, 2), find_builtin_controller("none")->make({}, 2, {}));
  settle::solver::Options o;
  o.t_final = 10.0;
  o.rtol = 1e-12;
  o.atol = 1e-13;
  o.output_dt = 0;
  std::vector<double> x0(loop.num_states());
  loop.initial_state(0, x0.data());
  const double E0 = loop.energy(x0.data());
  const auto sum = settle::solver::integrate(loop, o);
  ASSERT_TRUE(sum.ok()) << sum.message;
  EXPECT_NEAR(sum.t_end, 10.0, 1e-12);
  const double E1 = loop.energy(sum.x_end.data());
  EXPECT_LT(std::abs(E1 - E0), 1e-9 * std::abs(E0)) << "E0 " << E0 << " E1 " << E1;
  // The arm moved: the test is not vacuous.
  EXPECT_GT(std::abs(sum.x_end[0] - x0[0]), 0.1);
}
