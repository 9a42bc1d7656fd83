// settle/models: the zero controller, tau_c = 0: the open-loop arm (energy tests, free
// response).
#include "models/registry.hpp"

namespace settle::models {
namespace {

class NoController final : public Controller {
 public:
  std::string name() const override { return "none"; }
  void declare(Layout&, Layout&, RootTable&) override {}
  void initial_state(double*) const override {}
  void command(const LoopContext& c, const double*, const int*, VecN& tau_c) override { tau_c.setZero(c.n); }
  void derivatives(const LoopContext&, const double*, const int*, const VecN&, const VecN&, double*) override {}
  void root_values(const LoopContext&, const double*, const int*, double*) override {}
  void signals(double*) const override {}
};

}  // namespace

ControllerInfo none_controller() {
  ControllerInfo c;
  c.name = "none";
  c.doc = "τ_c = 0: the open-loop arm";
  c.source = "-";
  c.make = [](const ParamValues&, int, const LoopOptions&) -> std::unique_ptr<Controller> {
    return std::make_unique<NoController>();
  };
  return c;
}

}  // namespace settle::models
