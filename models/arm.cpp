#include "models/arm.hpp"

#include <cmath>

namespace settle::models {

TwoLinkArm::Trig TwoLinkArm::trig(const VecN& q) {
  return {std::cos(q[0]), std::cos(q[0] + q[1]), std::sin(q[1]), std::cos(q[1])};
}

void TwoLinkArm::mass(const Trig& k, MatN& M) const {
  const double c2 = k.c2;
  const double a = p_.m2 * p_.l2 * p_.l2, b = p_.m2 * p_.l1 * p_.l2 * c2;
  M.resize(2, 2);
  M(0, 0) = (p_.m1 + p_.m2) * p_.l1 * p_.l1 + a + 2.0 * b + p_.J1;
  M(0, 1) = M(1, 0) = a + b;
  M(1, 1) = a + p_.J2;
}

void TwoLinkArm::coriolis(const Trig& k, const VecN& qd, MatN& C) const {
  // Christoffel form of the paper's C q' (MODEL.md §1), h = m2 l1 l2 sin q2.
  const double h = p_.m2 * p_.l1 * p_.l2 * k.s2;
  C.resize(2, 2);
  C(0, 0) = -h * qd[1];
  C(0, 1) = -h * (qd[0] + qd[1]);
  C(1, 0) = h * qd[0];
  C(1, 1) = 0.0;
}

void TwoLinkArm::gravity(const Trig& k, VecN& G) const {
  const double c1 = k.c1, c12 = k.c12;
  G.resize(2);
  G[0] = (p_.m1 + p_.m2) * p_.l1 * p_.g * c1 + p_.m2 * p_.l2 * p_.g * c12;
  G[1] = p_.m2 * p_.l2 * p_.g * c12;
}

double TwoLinkArm::potential(const VecN& q) const {
  return (p_.m1 + p_.m2) * p_.g * p_.l1 * std::sin(q[0]) +
         p_.m2 * p_.g * p_.l2 * std::sin(q[0] + q[1]);
}

}  // namespace settle::models
