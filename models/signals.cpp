#include "models/signals.hpp"

#include <fmt/core.h>

#include "models/registry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace settle::models {

namespace {

// eq 46 (MODEL.md §2): q_r1 = 1.25 - 1.4 e^-t + 0.35 e^-4t, q_r2 = 1.25 + e^-t - 0.25 e^-4t.
class PaperEq46 final : public Reference {
 public:
  void eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd, bool) const override {
    qr.resize(2);
    qr_d.resize(2);
    qr_dd.resize(2);
    const double e1 = std::exp(-t), e4 = std::exp(-4.0 * t);
    qr[0] = 1.25 - 1.4 * e1 + 0.35 * e4;
    qr_d[0] = 1.4 * e1 - 1.4 * e4;
    qr_dd[0] = -1.4 * e1 + 5.6 * e4;
    qr[1] = 1.25 + e1 - 0.25 * e4;
    qr_d[1] = -e1 + e4;
    qr_dd[1] = e1 - 4.0 * e4;
  }
};

class Constant final : public Reference {
 public:
  explicit Constant(VecN value) : value_(std::move(value)) {}
  void eval(double, VecN& qr, VecN& qr_d, VecN& qr_dd, bool) const override {
    qr = value_;
    qr_d.setZero(value_.size());
    qr_dd.setZero(value_.size());
  }

 private:
  VecN value_;
};

class Step final : public Reference {
 public:
  Step(VecN initial, VecN final, double at) : initial_(std::move(initial)), final_(std::move(final)), at_(at) {}
  void eval(double, VecN& qr, VecN& qr_d, VecN& qr_dd, bool after_step) const override {
    qr = after_step ? final_ : initial_;
    qr_d.setZero(qr.size());
    qr_dd.setZero(qr.size());
  }
  double step_time() const override { return at_; }

 private:
  VecN initial_, final_;
  double at_;
};

class Sinusoid final : public Reference {
 public:
  Sinusoid(VecN offset, VecN amplitude, VecN omega, VecN phase)
      : offset_(std::move(offset)), amplitude_(std::move(amplitude)), omega_(std::move(omega)), phase_(std::move(phase)) {}
  void eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd, bool) const override {
    const auto n = offset_.size();
    qr.resize(n);
    qr_d.resize(n);
    qr_dd.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const double w = omega_[i], a = amplitude_[i], ph = w * t + phase_[i];
      qr[i] = offset_[i] + a * std::sin(ph);
      qr_d[i] = a * w * std::cos(ph);
      qr_dd[i] = -a * w * w * std::sin(ph);
    }
  }

 private:
  VecN offset_, amplitude_, omega_, phase_;
};

// A point-to-point move from `from` at t0 to `to` at t0 + T along the quintic (minimum-jerk)
// profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − t0)/T: rest to rest with zero acceleration at
// both ends, so q_r, q_r' and q_r'' are continuous (no event), exact.
class Quintic final : public Reference {
 public:
  Quintic(VecN from, VecN to, double t0, double T) : from_(std::move(from)), to_(std::move(to)), t0_(t0), T_(T) {}
  void eval(double t, VecN& qr, VecN& qr_d, VecN& qr_dd, bool) const override {
    const double tau = std::clamp((t - t0_) / T_, 0.0, 1.0);
    const double t2 = tau * tau, t3 = t2 * tau;
    const double s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
    const double ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T_;     // 30τ²(1 − τ)² / T
    const double dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T_ * T_);  // 60τ(1 − τ)(1 − 2τ) / T²
    const VecN d = to_ - from_;
    qr = from_ + s * d;
    qr_d = ds * d;
    qr_dd = dds * d;
  }

 private:
  VecN from_, to_;
  double t0_, T_;
};

// A key the chosen kind requires: no default.
ParamSpec required_by(ParamSpec p, const char* kind) {
  p.required();
  p.def_text = fmt::format("none; required by kind \"{}\"", kind);
  return p;
}
ParamSpec ref_vec(const char* key, const char* kind, const char* doc) {
  return required_by(per_joint(key, 0.0, any_finite(), doc, "-"), kind);
}

// An entry of a family: its declaration and its factory (`field`, ReferenceInfo::make or
// DisturbanceInfo::terms).
template <class Info, class F>
Info entry(const char* name, const char* doc, const char* source, int joints, std::vector<ParamSpec> params, F Info::*field,
           F factory) {
  Info r;
  r.name = name;
  r.doc = doc;
  r.source = source;
  r.joints = joints;
  r.params = std::move(params);
  r.*field = std::move(factory);
  return r;
}

using MakeReference = std::function<std::unique_ptr<Reference>(const ParamValues&, int)>;
ReferenceInfo reference(const char* name, const char* doc, const char* source, int joints, std::vector<ParamSpec> params,
                        MakeReference make) {
  return entry(name, doc, source, joints, std::move(params), &ReferenceInfo::make, std::move(make));
}
using MakeTerms = std::function<std::vector<SinusoidTerm>(const ParamValues&, int)>;
DisturbanceInfo disturbance(const char* name, const char* doc, const char* source, int joints, std::vector<ParamSpec> params,
                            MakeTerms terms) {
  return entry(name, doc, source, joints, std::move(params), &DisturbanceInfo::terms, std::move(terms));
}

}  // namespace

const std::vector<ReferenceInfo>& builtin_references() {
  static const std::vector<ReferenceInfo> all = {
      reference("paper_eq46", "the paper's reference, eq 46", "MODEL.md §2, eq 46", 2, {},
                [](const ParamValues&, int) { return std::make_unique<PaperEq46>(); }),
      reference("constant", "q_r = value", "-", 0,
                {ref_vec("reference.value", "constant", "constant reference q_r = value [rad]")},
                [](const ParamValues& p, int) { return std::make_unique<Constant>(p.vec("reference.value")); }),
      reference("step", "q_r = initial before step_time, final from it on", "-", 0,
                {ref_vec("reference.initial", "step", "step reference before step_time [rad]"),
                 ref_vec("reference.final", "step", "step reference after step_time [rad]"),
                 required_by(number("reference.step_time", 0.0, at_least(0), "instant of the step [s]", "-"), "step")},
                [](const ParamValues& p, int) {
                  return std::make_unique<Step>(p.vec("reference.initial"), p.vec("reference.final"),
                                                p.number("reference.step_time"));
                }),
      reference("sinusoid", "q_r = offset + amplitude sin(omega t + phase)", "-", 0,
                {ref_vec("reference.offset", "sinusoid", "q_r = offset + amplitude sin(omega t + phase): offset [rad]"),
                 ref_vec("reference.amplitude", "sinusoid", "sinusoid reference amplitude [rad]"),
                 ref_vec("reference.omega", "sinusoid", "sinusoid reference angular frequency [rad/s]"),
                 ref_vec("reference.phase", "sinusoid", "sinusoid reference phase [rad]")},
                [](const ParamValues& p, int) {
                  return std::make_unique<Sinusoid>(p.vec("reference.offset"), p.vec("reference.amplitude"),
                                                    p.vec("reference.omega"), p.vec("reference.phase"));
                }),
      reference("quintic", "rest-to-rest move from `from` to `to` along 10τ³ − 15τ⁴ + 6τ⁵ (minimum jerk)", "issue 15", 0,
                {ref_vec("reference.from", "quintic", "quintic move: start position [rad]"),
                 ref_vec("reference.to", "quintic", "quintic move: end position [rad]"),
                 number("reference.start", 0.0, at_least(0), "quintic move: start time t0 [s]", "-"),
                 required_by(number("reference.duration", 1.0, greater(0), "quintic move: duration T [s]", "-"), "quintic")},
                [](const ParamValues& p, int) {
                  return std::make_unique<Quintic>(p.vec("reference.from"), p.vec("reference.to"), p.number("reference.start"),
                                                   p.number("reference.duration"));
                }),
  };
  return all;
}

const std::vector<DisturbanceInfo>& builtin_disturbances() {
  static const std::vector<DisturbanceInfo> all = {
      disturbance("none", "τ_d = 0", "-", 0, {}, [](const ParamValues&, int) { return std::vector<SinusoidTerm>{}; }),
      disturbance("paper_eq47", "the paper's disturbance, eq 47", "MODEL.md §1, eq 47", 2, {},
                  [](const ParamValues&, int) {
                    const double w = 200.0 * std::numbers::pi;
                    // tau_d1 = 2 sin t + 0.5 sin(200 pi t), tau_d2 = 2 cos 2t + 0.5 sin(200 pi t)
                    return std::vector<SinusoidTerm>{{0, 2.0, 1.0, 0.0}, {0, 0.5, w, 0.0},
                                                     {1, 2.0, 2.0, std::numbers::pi / 2}, {1, 0.5, w, 0.0}};
                  }),
      disturbance("sinusoids", "a sum of sinusoid terms per joint", "MODEL.md §1", 0,
                  {records("disturbance.terms",
                           {joint_number("joint", "joint the term acts on", "-"),
                            required_by(number("amplitude", 0.0, any_finite(), "term amplitude [N m]", "-"), "sinusoids")
                                .defaults("none; required"),
                            required_by(number("omega", 0.0, any_finite(), "term angular frequency [rad/s]", "-"), "sinusoids")
                                .defaults("none; required"),
                            number("phase", 0.0, any_finite(), "term phase [rad]", "-")},
                           "[[disturbance.terms]]: τ_d,joint += amplitude sin(omega t + phase)", "MODEL.md §1")
                       .defaults("[] (at least one term required by kind \"sinusoids\")")},
                  [](const ParamValues& p, int) {
                    std::vector<SinusoidTerm> out;
                    for (const ParamValues& r : p.records("disturbance.terms"))
                      out.push_back({static_cast<int>(r.integer("joint")) - 1, r.number("amplitude"), r.number("omega"),
                                     r.number("phase")});
                    return out;
                  }),
  };
  return all;
}

const Family& reference_family() {
  static const Family f = make_family(builtin_references(), "reference.kind", "paper_eq46", false, "reference q_r(t)",
                                    "MODEL.md §2, eq 46");
  return f;
}
const Family& disturbance_family() {
  static const Family f = make_family(builtin_disturbances(), "disturbance.kind", "paper_eq47", false,
                                    "external disturbance τ_d, subtracted from τ_m", "MODEL.md §1, eq 47");
  return f;
}

std::unique_ptr<Reference> ReferenceConfig::make(int joints) const {
  if (!info) throw std::logic_error("no reference chosen");
  if (info->joints && info->joints != joints)
    throw std::invalid_argument(fmt::format("reference {} is defined for {} joints", info->name, info->joints));
  return info->make(params, joints);
}

std::vector<SinusoidTerm> DisturbanceConfig::terms(int joints) const {
  if (!info) throw std::logic_error("no disturbance chosen");
  if (info->joints && info->joints != joints)
    throw std::invalid_argument(fmt::format("disturbance {} is defined for {} joints", info->name, info->joints));
  return info->terms(params, joints);
}

Disturbance::Disturbance(std::vector<SinusoidTerm> terms, int joints) : terms_(std::move(terms)), n_(joints) {
  for (const auto& s : terms_)
    if (s.joint < 0 || s.joint >= joints) throw std::invalid_argument("disturbance term joint out of range");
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
