// settle/models: references (eq 46 and others) and disturbances (eq 47 and sinusoid sums).
// Each kind is declared once in models/signals.cpp (models/registry.hpp, ReferenceInfo and
// DisturbanceInfo): its keys and its factory.
#pragma once

#include <limits>
#include <utility>
#include <vector>

#include "models/params.hpp"

namespace settle::models {

// q_r with exact first and second derivatives.
class Reference {
 public:
  virtual ~Reference() = default;
  // after_step: the branch of a step reference (the loop's "ref_step" side), so that the
  // reference is left-continuous at the step for the integrator.
  virtual void eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd, bool after_step) const = 0;
  // The instant of a step (a root of the loop), NaN for a smooth reference.
  virtual double step_time() const { return std::numeric_limits<double>::quiet_NaN(); }
  bool has_step() const { return step_time() == step_time(); }
};

// tau_d(t), entering the plant as in eq 6 (subtracted from tau_m): a sum of sinusoid terms.
class Disturbance {
 public:
  Disturbance(std::vector<SinusoidTerm> terms, int joints);
  void eval(double t, VecN& tau_d) const;
  const std::vector<SinusoidTerm>& terms() const { return terms_; }

 private:
  std::vector<SinusoidTerm> terms_;
  // The distinct arguments (omega, phase) among the terms, each sine taken once per eval
  // (eq 47's sin(200 pi t) acts on both joints), and each term's index into them.
  std::vector<std::pair<double, double>> args_;
  std::vector<std::size_t> arg_of_;
  int n_;
};

}  // namespace settle::models
