// libFuzzer target: any file given as a scenario's plant.urdf either builds the arm (then its
// mass matrix, bias and gravity are evaluated once at q = 0) or is refused with
// std::invalid_argument and a one-line message: no crash, no hang (a loop of joints), no other
// exception. The chain is asked for between the link names the shipped URDFs use.
#include "fuzz_files.hpp"
#include "models/urdf_arm.hpp"

#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = settle_fuzz::write_input("urdf_input", "fuzz.urdf", data, size);
  for (const auto& [base, tip] : {std::pair{"base", "link2"}, std::pair{"base", "tool0"}, std::pair{"base_link", "tool0"}}) {
    try {
      settle::models::UrdfSpec spec;
      spec.path = path;
      spec.base = base;
      spec.tip = tip;
      const settle::models::UrdfArm arm(spec);
      const int n = arm.joints();
      settle::models::VecN q = settle::models::VecN::Zero(n), h;
      settle::models::MatN M;
      arm.mass(q, M);
      arm.bias(q, q, h);
      arm.gravity(q, h);
    } catch (const std::invalid_argument& e) {
      settle_fuzz::one_line(e.what());
    }
  }
  return 0;
}
