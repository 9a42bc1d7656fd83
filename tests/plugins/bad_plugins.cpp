// Plugins that go wrong, one per BAD_* definition (tests/test_plugin.cpp): each must give a
// one-line error and exit 2 or 3, never a crash.
#include "models/registry.hpp"

#include <stdexcept>

namespace {

using namespace settle::models;

class Throws final : public Controller {
 public:
  std::string name() const override { return "bad"; }
  void declare(Layout&, Layout&, RootTable&) override {}
  void initial_state(double*) const override {}
  void command(const LoopContext& c, const double*, const int*, VecN& tau_c) override {
#ifdef BAD_COMMAND_THROWS_AT_START
    // Found in review: the first evaluation at t0 ran outside the solver's handlers.
    if (c.t >= 0.0) throw std::invalid_argument("the plugin's command failed on purpose");
#else
    if (c.t > 0.25) throw std::runtime_error("the plugin's command failed on purpose");
#endif
    tau_c.setZero(c.n);
  }
  void derivatives(const LoopContext&, const double*, const int*, const VecN&, const VecN&, double*) override {}
  void root_values(const LoopContext&, const double*, const int*, double*) override {}
  void signals(double*) const override {}
};

ControllerInfo declare() {
#ifdef BAD_DECLARE_THROWS
  throw std::runtime_error("the declaration failed on purpose");
#endif
  ControllerInfo c;
#ifdef BAD_NAME
  c.name = "cffop_fnitsmc";
#else
  c.name = "bad";
#endif
  c.doc = "a plugin that fails";
  c.params = {number("controller.bad.gain", 1.0, at_least(0), "a gain", "-")};
  c.make = [](const ParamValues& p, int, const LoopOptions&) -> std::unique_ptr<Controller> {
#ifdef BAD_FACTORY_THROWS
    throw std::invalid_argument("controller.bad.gain is not usable here");
#endif
    (void)p.number("controller.bad.gain");
    return std::make_unique<Throws>();
  };
  return c;
}

}  // namespace

#ifdef BAD_ABI
extern "C" __attribute__((visibility("default"))) int settle_plugin_abi() { return 999; }
extern "C" __attribute__((visibility("default"))) void settle_plugin_declare(ControllerInfo* out) { *out = declare(); }
#elif defined(BAD_NOT_A_PLUGIN)
extern "C" __attribute__((visibility("default"))) int something_else() { return 0; }
#else
SETTLE_PLUGIN(declare)
#endif
