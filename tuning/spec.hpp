// settle/tuning: the tuning file (docs/tuning.md), its loader and validator.
//
// A tuning file names a base scenario, optional training and held-out validation sets (each
// scenario is the base with `--set`-style overrides), the gains to tune (scenario keys with
// bounds and a linear or log scale; a vector key tied or per component), the objective
// (weighted IAE / ITAE / ISV, normalised by their values at the starting gains, mean or worst
// over the training set), constraints, and the algorithm with its budget. The loader checks
// everything, including that every scenario loads at the bounds, before anything is run; an
// error is one line "FILE:LINE: KEY: what was expected" (data::InputError, exit 2).
#pragma once

#include <string>
#include <vector>

#include "data/scenario.hpp"
#include "data/toml_file.hpp"

namespace settle::tuning {

enum class Scale { Linear, Log };

// One tuned parameter: a scenario key, or one component of a vector key.
// (KeyRef: key, component, width and name(); component -1 is the scalar, or a tied vector.)
struct Param : data::KeyRef {
  double lower = 0, upper = 0;
  Scale scale = Scale::Linear;
  double start = 0;       // the starting value (the base scenario's unless given)
  int line = 0;           // of its [[param]] table in the tuning file
};

// A named scenario of a set: the base with overrides.
struct Case {
  std::string name;
  std::vector<std::string> overrides;
  int line = 0;  // of its [[training]] / [[validation]] table in the tuning file (0: none)
};

// One term of the objective: a metric with a weight, summed over joints or for one joint.
struct Part {
  std::string metric;   // "iae", "itae", "isv"
  int joint = -1;       // -1: summed over joints; else 0-based joint
  double weight = 1;
  std::string name() const;  // "iae" or "iae[1]"
};

enum class Aggregate { Mean, Worst };

// A verify check the chosen gains must pass ([[constraint]] kind = "verify"). Checks need
// whole verification runs (reruns at tighter tolerances, the 1 ms settings), too costly for
// every evaluation, so they gate the choice instead: the feasible evaluations are verified in
// order of objective, on the base scenario, and the first that passes every gate is the best.
struct Gate {
  std::string check;       // a verify::check_ids() id
  bool allow_warn = false; // a warn counts as a pass
  int candidates = 5;      // how many of the best evaluations to try
};

struct Constraint {
  enum class Kind { PeakError, SettlingTime, SaturatedFraction, Greater, Part } kind = Kind::PeakError;
  double after = 0, band = 0, max = 0;   // peak_error: after, max; settling_time: band, max
  std::string lhs, rhs;                  // greater: scenario keys (rhs may be a number)
  double rhs_value = 0;                  // greater: rhs when it is a number
  bool rhs_is_key = false;
  double margin = 0;
  std::string part;                      // part: an objective part's name ("iae", "isv[2]")
  std::size_t part_index = 0;            // part: its index in Spec::parts
  bool every = true;                     // part: on every case (false: on the mean over cases)
  std::string name() const;              // e.g. "peak_error(after 2 s) <= 0.01"
};

enum class Algorithm { LnBobyqa, LnSbplx, LnCobyla, GnIsres, GnCrs2Lm, GnDirectL, CeresLm, CeresDogleg };
const char* to_string(Algorithm a);      // "LN_BOBYQA", ..., "ceres_lm", "ceres_dogleg"
bool is_global(Algorithm a);
bool is_ceres(Algorithm a);
bool takes_constraints(Algorithm a);     // LN_COBYLA, GN_ISRES

struct Settings {
  Algorithm algorithm = Algorithm::LnBobyqa;
  bool polish = false;                   // a local algorithm after the global one
  Algorithm polish_algorithm = Algorithm::LnBobyqa;
  int polish_evaluations = 0;            // of max_evaluations
  int max_evaluations = 100;
  double max_wall = 0;                   // s, 0 = none
  unsigned seed = 1;
  double xtol_rel = 1e-4, ftol_rel = 1e-6;
  double initial_step = 0.1;             // fraction of the scaled range [0, 1]
  int population = 0;                    // 0: NLopt's default
  int threads = 0;                       // 0: hardware threads
  double ceres_step = 1e-3;              // central-difference step on the scaled parameter
  int ceres_iterations = 50;
};

struct Spec {
  std::string name, description;
  std::string path;                      // the tuning file
  std::string text;                      // its text (recorded in tune.h5; resume compares it)
  std::string base_path;                 // the base scenario, resolved against the file
  std::vector<std::string> base_overrides;
  data::Scenario base;                   // loaded with base_overrides
  std::vector<Case> training, validation;  // training empty in the file: the base alone
  std::vector<Param> params;
  std::vector<Part> parts;
  std::string isv_of = "tau_m";          // two-link: "tau_m" or "tau_c"
  Aggregate aggregate = Aggregate::Mean;
  double penalty = 1e3;
  std::vector<Constraint> constraints;
  std::vector<Gate> gates;
  Settings settings;

  // The scenario overrides that set the parameters to x (one per key; a per-component
  // parameter rewrites its key's whole vector with the other components at the base).
  std::vector<std::string> overrides(const std::vector<double>& x) const;
  // The scenario of a set case at parameters x (base overrides, case overrides, x).
  data::Scenario scenario(const Case& c, const std::vector<double>& x) const;
  std::vector<double> start() const;
  // The parameter values at scaled z; the start's z gives the start exactly (no round-off
  // through log and exp, which would move the simulations by their parameter sensitivity).
  std::vector<double> values_at(const std::vector<double>& z) const;
  // The value(s) of a numeric scenario key in the base scenario at parameters x.
  std::vector<double> values(const std::string& key, const std::vector<double>& x) const;
};

// Load and validate a tuning file. Throws data::InputError.
Spec load_spec(const std::string& path);

// Scaled coordinate z in [0, 1] of a parameter value and back.
double to_unit(const Param& p, double x);
double from_unit(const Param& p, double z);

}  // namespace settle::tuning
