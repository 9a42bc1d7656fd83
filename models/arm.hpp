// settle/models: rigid-arm dynamics M(q) q'' + C(q, q') q' + G(q) (MODEL.md §1, eq 6).
#pragma once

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
};

// The two-link arm of Section 5.
class TwoLinkArm final : public RobotModel {
 public:
  explicit TwoLinkArm(const ArmParams& p) : p_(p) {}
  int joints() const override { return 2; }
  void mass(const VecN& q, MatN& M) const override;
  void coriolis(const VecN& q, const VecN& qd, MatN& C) const override;
  void gravity(const VecN& q, VecN& G) const override;
  double potential(const VecN& q) const override;
  const ArmParams& params() const { return p_; }

 private:
  ArmParams p_;
};

}  // namespace settle::models
