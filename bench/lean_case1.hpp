// The lean peer of Case 1: the closed loop a C++ user writes first from the model description
// (the two-link arm of Section 5, eq 6; the reference of eq 46; the disturbance of eq 47;
// CFFOP-FNITSMC, eq 22, 26, 44, 48; Table 1's gains; 20 % heavier true links), with its own
// right-hand side: no settle code, no events, no modes. Every piecewise function takes its
// branch from the state at every evaluation, as such a loop does.
//
// State (10): q (2), q' (2), the surface integral I (2), IAE (2), ISV of tau_m (2).
#pragma once

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>

namespace lean {

struct Case1 {
  // The controller's nominal arm and the true one (m and J 1.2 times the nominal).
  double m1h = 0.5, m2h = 1.5, J1h = 5.0, J2h = 5.0;
  double m1 = 0.6, m2 = 1.8, J1 = 6.0, J2 = 6.0;
  double l1 = 1.0, l2 = 0.8, g = 9.8, tau_max = 30.0;
  // Table 1: FNITSM surface and CFFOP approach law.
  double p1 = 2.0, r1 = 3.0, r2 = 1.3, w1 = 1.2, w2 = 1.5, s1 = 1.0 / 3.0, s2 = 0.5, eps1 = 0.2, eps2 = 0.1;
  double a3 = 15.0, a4 = 1.0, eps4 = 0.1, alpha4 = 2.5, beta3 = 1.0 / 3.0;
  std::array<double, 2> q0{0.5, 1.5};

  static double sig(double x, double a) { return std::copysign(std::pow(std::abs(x), a), x); }
  static double sgn(double x) { return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0; }
  // Theta (eq 22): sig^sigma inside |e| <= eps, eps^(sigma - omega) sig^omega outside.
  static double theta(double e, double w, double s, double eps) {
    return std::abs(e) <= eps ? sig(e, s) : std::pow(eps, s - w) * sig(e, w);
  }
  // Xi as printed (eq 44): sig^beta(s) / eps^beta inside, eps^(beta - alpha) sig^alpha outside.
  double xi(double s) const {
    return std::abs(s) <= eps4 ? sig(s, beta3) / std::pow(eps4, beta3) : std::pow(eps4, beta3 - alpha4) * sig(s, alpha4);
  }
  // q_d of eq 46 and its derivatives.
  static void reference(double t, double* r, double* rd, double* rdd) {
    const double a = std::exp(-t), b = std::exp(-4 * t);
    r[0] = 1.25 - 1.4 * a + 0.35 * b;
    r[1] = 1.25 + a - 0.25 * b;
    rd[0] = 1.4 * a - 1.4 * b;
    rd[1] = -a + b;
    rdd[0] = -1.4 * a + 5.6 * b;
    rdd[1] = a - 4 * b;
  }
  // M, C q' and G of the two-link arm with masses m1, m2 and inertias J1, J2.
  void arm(double m1_, double m2_, double J1_, double J2_, const double* q, const double* qd, double M[2][2], double* h) const {
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]), c1 = std::cos(q[0]), c12 = std::cos(q[0] + q[1]);
    M[0][0] = (m1_ + m2_) * l1 * l1 + m2_ * l2 * l2 + 2 * m2_ * l1 * l2 * c2 + J1_;
    M[0][1] = M[1][0] = m2_ * l2 * l2 + m2_ * l1 * l2 * c2;
    M[1][1] = m2_ * l2 * l2 + J2_;
    const double k = m2_ * l1 * l2 * s2;
    h[0] = -k * qd[1] * qd[1] - 2 * k * qd[0] * qd[1] + (m1_ + m2_) * l1 * g * c1 + m2_ * l2 * g * c12;  // C q' + G
    h[1] = k * qd[0] * qd[0] + m2_ * l2 * g * c12;
  }

  void initial(double* y) const {
    for (int i = 0; i < 10; ++i) y[i] = 0.0;
    y[0] = q0[0];
    y[1] = q0[1];
  }

  // y' = f(t, y); e1 is written to e1 when given.
  void rhs(double t, const double* y, double* dy, double* e1_out = nullptr) const {
    const double* q = y;
    const double* qd = y + 2;
    const double* I = y + 4;
    double r[2], rd[2], rdd[2];
    reference(t, r, rd, rdd);
    double Mh[2][2], hh[2], M[2][2], h[2];
    arm(m1h, m2h, J1h, J2h, q, qd, Mh, hh);
    arm(m1, m2, J1, J2, q, qd, M, h);
    double tau_m[2], v[2];
    for (int i = 0; i < 2; ++i) {
      const double e1 = r[i] - q[i], e1d = rd[i] - qd[i], e2 = e1d + p1 * e1, s = e2 + I[i];
      const double th1 = theta(e1, w1, s1, eps1), th2 = theta(e2, w2, s2, eps2);
      dy[4 + i] = r1 * th1 + r2 * th2;                                   // I'
      v[i] = rdd[i] + p1 * e1d + r1 * th1 + r2 * th2 + a3 * s + a4 * xi(s);  // e_s' + ... (eq 26, 48)
      dy[6 + i] = std::abs(e1);                                          // IAE
      if (e1_out) e1_out[i] = e1;
    }
    for (int i = 0; i < 2; ++i) {
      const double tau_c = Mh[i][0] * v[0] + Mh[i][1] * v[1] + hh[i];
      tau_m[i] = std::max(-tau_max, std::min(tau_max, tau_c));
      dy[8 + i] = tau_m[i] * tau_m[i];                                   // ISV of tau_m
    }
    const double d[2] = {2 * std::sin(t) + 0.5 * std::sin(200 * M_PI * t), 2 * std::cos(2 * t) + 0.5 * std::sin(200 * M_PI * t)};
    Eigen::Matrix2d Mt;
    Mt << M[0][0], M[0][1], M[1][0], M[1][1];
    const Eigen::Vector2d qdd = Mt.inverse() * Eigen::Vector2d(tau_m[0] - h[0] - d[0], tau_m[1] - h[1] - d[1]);
    dy[0] = qd[0];
    dy[1] = qd[1];
    dy[2] = qdd[0];
    dy[3] = qdd[1];
  }
};

}  // namespace lean
