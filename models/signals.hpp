// settle/models: references (eq 46 and others) and disturbances (eq 47 and sinusoid sums).
#pragma once

#include <vector>

#include "models/params.hpp"

namespace settle::models {

// q_r with exact first and second derivatives.
class Reference {
 public:
  Reference(const ReferenceParams& p, int joints);
  void eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd) const;
  // Discontinuities in time (a step reference), for the integrator to stop at.
  std::vector<double> discontinuities(double t0, double tf) const;

 private:
  ReferenceParams p_;
  int n_;
};

// tau_d(t), entering the plant as in eq 6 (subtracted from tau_m).
class Disturbance {
 public:
  Disturbance(const DisturbanceParams& p, int joints);
  void eval(double t, VecN& tau_d) const;
  const std::vector<SinusoidTerm>& terms() const { return terms_; }

 private:
  std::vector<SinusoidTerm> terms_;
  int n_;
};

}  // namespace settle::models
