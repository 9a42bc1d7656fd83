// settle/data: the scenario schema, its loader and validator.
//
// A scenario is a TOML file (data/scenarios/*.toml). The loader rejects unknown keys (naming
// the nearest valid key), wrong types, wrong vector lengths and out-of-range values, each
// with the file, line and key, before anything is simulated or written. Any value can be
// overridden with `--set key=value` (the value in TOML syntax: `controller.a3=[20,20]`).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "models/params.hpp"
#include "models/registry.hpp"
#include "solver/hybrid.hpp"

namespace settle::data {

// Bad input: a one-line message "file:line: key: what was expected". Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What is simulated: an arm in closed loop, or the scalar approach-law system (plant.model's
// declaration, models/registry.hpp, says which).
enum class Model { Arm, ApproachLaw };

struct Scenario {
  std::string name;
  std::string description;
  const models::PlantModelInfo* plant_model = nullptr;  // plant.model's declaration
  Model model = Model::Arm;
  models::ApproachParams approach;   // plant.model = "approach_law" only
  models::PlantParams plant;         // the rest: an arm only
  models::ReferenceConfig reference;     // reference.kind's declaration and the values read for it
  models::DisturbanceConfig disturbance; // disturbance.kind's

  models::ControllerConfig controller;   // controller.kind's declaration and the values read for it
  solver::Options solver;
  // Restart the integrator at zero crossings of fractional-power arguments (SOLVER.md 2).
  bool power_zero_events = false;
  // Hold finite-time arrivals (issue 12) in a band of this half-width (0: 1e3 solver.atol).
  bool arrival = true;
  // The divergence bound solver.diverge_e1 [rad] on every joint's |e1| (|s| on the approach-law
  // model): its located crossing ends the run, status diverged; 0 = none.
  double diverge_e1 = 0.0;
  double arrival_level = 0.0;
  // The fully resolved scenario (every key, defaults filled in, overrides applied) as TOML.
  std::string resolved_toml;
  std::string source_path;
  // What drives the plant, as reports name it: the controller (NAME or plugin:NAME), or
  // "approach_law" for the scalar approach-law system, which has none.
  std::string controller_name() const { return model == Model::ApproachLaw ? "approach_law" : controller.name(); }
  // plant.model, as reports name it.
  std::string model_name() const { return plant_model ? plant_model->name : "two_link"; }
};

// Load, apply overrides ("dotted.key=toml-value"), validate. Throws InputError.
Scenario load_scenario(const std::string& path,
                       const std::vector<std::string>& overrides = {});
// Same, from text (path is used in messages only).
Scenario parse_scenario(const std::string& text, const std::string& path,
                        const std::vector<std::string>& overrides = {});

// The first key that two overrides of one list both set ("" when none does): a list the user
// wrote (--set, a file's set = [...]) gives each key once, since one of the two would silently
// have no effect.
std::string repeated_key(const std::vector<std::string>& overrides);

// "did you mean X?" (or "X or Y"), naming the candidates nearest to an unknown dotted key
// (same leaf in another table first, then edit distance); "" when none is close.
std::string suggest_key(std::string_view unknown, const std::vector<std::string>& candidates);

// One row of the schema, as docs/scenario_keys.md shows it: key, type, default, range (""
// when any value of the type is accepted), meaning, and the spec section ("-" for none). The
// controllers' rows come from their declarations (models/registry.hpp).
struct KeyDoc {
  std::string key, type, def, range, meaning, section;
};
std::vector<KeyDoc> schema_rows();

// Every valid dotted key of the schema, with its one-line documentation.
std::vector<std::pair<std::string, std::string>> schema_keys();

}  // namespace settle::data
