// A controller plugin for settle: computed torque with PD feedback,
//
//   tau_c = M-hat(q) (q_r'' + Kd (q_r' - q') + Kp (q_r - q)) + N-hat(q, q'),
//
// the textbook baseline against which sliding-mode designs are usually judged. It is built
// against the installed settle package (CMakeLists.txt beside this file) and loaded at run
// time by a scenario with controller.kind = "plugin" and controller.plugin = the library,
// with the user's consent (settle simulate --plugin LIB, or SETTLE_PLUGIN_PATH).
#include "models/registry.hpp"  // settle's installed headers (find_package(settle))

#include <stdexcept>

namespace {

using settle::models::VecN;

class ComputedTorque final : public settle::models::Controller {
 public:
  ComputedTorque(VecN kp, VecN kd, int n) : kp_(std::move(kp)), kd_(std::move(kd)), n_(n) {}

  std::string name() const override { return "computed_torque"; }

  void declare(settle::models::Layout&, settle::models::Layout& signals, settle::models::RootTable&) override {
    sig_e_ = signals.add("e", n_, 1, "rad", "tracking error q_r - q");
    sig_v_ = signals.add("v", n_, 1, "rad/s^2", "commanded acceleration q_r'' + Kd (q_r' - q') + Kp (q_r - q)");
  }
  void initial_state(double*) const override {}

  void command(const settle::models::LoopContext& c, const double*, const int*, VecN& tau_c) override {
    e_ = c.qr - c.q;
    v_ = c.qr_dd + kd_.cwiseProduct(c.qr_d - c.qd) + kp_.cwiseProduct(e_);
    tau_c = c.M_hat * v_ + c.N_hat;
  }
  void derivatives(const settle::models::LoopContext&, const double*, const int*, const VecN&, const VecN&,
                   double*) override {}
  void root_values(const settle::models::LoopContext&, const double*, const int*, double*) override {}
  void signals(double* out) const override {
    for (int i = 0; i < n_; ++i) {
      out[sig_e_ + i] = e_[i];
      out[sig_v_ + i] = v_[i];
    }
  }

 private:
  VecN kp_, kd_, e_, v_;
  int n_;
  int sig_e_ = 0, sig_v_ = 0;
};

settle::models::ControllerInfo declare() {
  using namespace settle::models;
  ControllerInfo c;
  c.name = "computed_torque";
  c.doc = "computed torque with PD feedback: τ = M̂ (q̈_r + Kd ė + Kp e) + N̂, e = q_r − q";
  c.source = "examples/computed_torque";
  c.params = {
      per_joint("controller.computed_torque.kp", 100.0, at_least(0), "proportional gain Kp", "-").in("1/s^2").tune(),
      per_joint("controller.computed_torque.kd", 20.0, at_least(0), "derivative gain Kd", "-").in("1/s").tune(),
  };
  c.make = [](const ParamValues& p, int joints, const LoopOptions&) -> std::unique_ptr<Controller> {
    return std::make_unique<ComputedTorque>(p.vec("controller.computed_torque.kp"),
                                            p.vec("controller.computed_torque.kd"), joints);
  };
  return c;
}

}  // namespace

SETTLE_PLUGIN(declare)
