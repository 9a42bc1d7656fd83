// settle/models: rigid-arm dynamics M(q) q'' + C(q, q') q' + G(q) (MODEL.md §1, eq 6).
#pragma once

#include <memory>

#include "models/params.hpp"

namespace settle::models {

// A serial arm. Implementations give M, C (Christoffel form: M' - 2C skew-symmetric) and G.
class RobotModel {
 public:
  virtual ~RobotModel() = default;
  virtual int joints() const = 0;
  virtual void mass(const VecN& q, MatN& M) const = 0;
  virtual void coriolis(const VecN& q, const VecN& qd, MatN& C) const = 0;
  virtual void gravity(const VecN& q, VecN& G) const = 0;
  virtual double potential(const VecN& q) const = 0;  // G = dP/dq
  // C(q, q') q' (what the dynamics need; a model may give only this product).
  virtual void coriolis_qd(const VecN& q, const VecN& qd, VecN& c) const {
    MatN C;
    coriolis(q, qd, C);
    c.noalias() = C * qd;
  }
  // C(q, q') q' + G(q) (one recursive Newton-Euler pass for a model that has one).
  virtual void bias(const VecN& q, const VecN& qd, VecN& h) const {
    VecN G;
    coriolis_qd(q, qd, h);
    gravity(q, G);
    h += G;
  }
  // An independent copy (a model may hold evaluation workspace: one per closed loop).
  virtual std::unique_ptr<RobotModel> clone() const = 0;
};

// The two-link arm of Section 5.
class TwoLinkArm final : public RobotModel {
 public:
  explicit TwoLinkArm(const ArmParams& p) : p_(p) {}
  // The trigonometric functions of q the model needs, computed once for every arm at q (the
  // nominal and the true arm share the measured q).
  struct Trig {
    double c1 = 1, c12 = 1, s2 = 0, c2 = 1;  // cos q1, cos(q1 + q2), sin q2, cos q2
  };
  static Trig trig(const VecN& q);
  int joints() const override { return 2; }
  void mass(const VecN& q, MatN& M) const override { mass(trig(q), M); }
  void coriolis(const VecN& q, const VecN& qd, MatN& C) const override { coriolis(trig(q), qd, C); }
  void gravity(const VecN& q, VecN& G) const override { gravity(trig(q), G); }
  void mass(const Trig& k, MatN& M) const;
  void coriolis(const Trig& k, const VecN& qd, MatN& C) const;
  void gravity(const Trig& k, VecN& G) const;
  double potential(const VecN& q) const override;
  std::unique_ptr<RobotModel> clone() const override { return std::make_unique<TwoLinkArm>(*this); }
  const ArmParams& params() const { return p_; }

 private:
  ArmParams p_;
};

}  // namespace settle::models
