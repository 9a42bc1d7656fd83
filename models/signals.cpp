#include "models/signals.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace settle::models {

Reference::Reference(const ReferenceParams& p, int joints) : p_(p), n_(joints) {
  if (p.kind == ReferenceKind::PaperEq46 && joints != 2)
    throw std::invalid_argument("reference paper_eq46 is defined for 2 joints");
}

void Reference::eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd, bool after_step) const {
  qr.setZero(n_);
  qr_d.setZero(n_);
  qr_dd.setZero(n_);
  switch (p_.kind) {
    case ReferenceKind::PaperEq46: {
      const double e1 = std::exp(-t), e4 = std::exp(-4.0 * t);
      qr[0] = 1.25 - 1.4 * e1 + 0.35 * e4;
      qr_d[0] = 1.4 * e1 - 1.4 * e4;
      qr_dd[0] = -1.4 * e1 + 5.6 * e4;
      qr[1] = 1.25 + e1 - 0.25 * e4;
      qr_d[1] = -e1 + e4;
      qr_dd[1] = e1 - 4.0 * e4;
      break;
    }
    case ReferenceKind::Constant:
      qr = p_.value;
      break;
    case ReferenceKind::Step:
      qr = after_step ? p_.final : p_.initial;
      break;
    case ReferenceKind::Sinusoid:
      for (int i = 0; i < n_; ++i) {
        const double w = p_.omega[i], a = p_.amplitude[i], ph = w * t + p_.phase[i];
        qr[i] = p_.offset[i] + a * std::sin(ph);
        qr_d[i] = a * w * std::cos(ph);
        qr_dd[i] = -a * w * w * std::sin(ph);
      }
      break;
  }
}

Disturbance::Disturbance(const DisturbanceParams& p, int joints) : n_(joints) {
  switch (p.kind) {
    case DisturbanceKind::None:
      break;
    case DisturbanceKind::PaperEq47: {
      if (joints != 2) throw std::invalid_argument("disturbance paper_eq47 is defined for 2 joints");
      const double w = 200.0 * std::numbers::pi;
      // tau_d1 = 2 sin t + 0.5 sin(200 pi t), tau_d2 = 2 cos 2t + 0.5 sin(200 pi t)
      terms_ = {{0, 2.0, 1.0, 0.0}, {0, 0.5, w, 0.0},
                {1, 2.0, 2.0, std::numbers::pi / 2}, {1, 0.5, w, 0.0}};
      break;
    }
    case DisturbanceKind::Sinusoids:
      terms_ = p.terms;
      for (const auto& s : terms_)
        if (s.joint < 0 || s.joint >= joints) throw std::invalid_argument("disturbance term joint out of range");
      break;
  }
  for (const auto& s : terms_) {
    const std::pair<double, double> a{s.omega, s.phase};
    auto it = std::find(args_.begin(), args_.end(), a);
    arg_of_.push_back(static_cast<std::size_t>(it - args_.begin()));
    if (it == args_.end()) args_.push_back(a);
  }
}

void Disturbance::eval(double t, VecN& tau_d) const {
  tau_d.setZero(n_);
  std::array<double, 16> small;
  std::vector<double> large;
  double* sines = small.data();
  if (args_.size() > small.size()) {
    large.resize(args_.size());
    sines = large.data();
  }
  for (std::size_t k = 0; k < args_.size(); ++k) sines[k] = std::sin(args_[k].first * t + args_[k].second);
  for (std::size_t k = 0; k < terms_.size(); ++k) tau_d[terms_[k].joint] += terms_[k].amplitude * sines[arg_of_[k]];
}

}  // namespace settle::models
