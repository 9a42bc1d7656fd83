// settle/models: the component registry. Every controller is declared once, here or in a
// plugin: its name, its parameters (type, default, range, unit, doc line, source), what it
// has (a surface, a network, a compensator) and its factory. The scenario loader, the
// schema and docs/scenario_keys.md, verify's setup, tune and the reproduction read these
// declarations; nothing else lists controllers or their keys.
//
// A new built-in controller is one file in models/controllers/ (its class and a function
// `ControllerInfo NAME_controller()`) and one line SETTLE_CONTROLLER(NAME) in
// models/controllers/list.hpp. A plugin declares the same ControllerInfo from a shared
// library (SETTLE_PLUGIN, below).
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "models/closed_loop.hpp"
#include "models/params.hpp"
#include "models/signals.hpp"

namespace settle::models {

// The interval a number (or every element of a vector) must lie in. `text` is how messages
// and the docs say it ("> 0", "in (0, 1)"; "" = any finite number). `above_key` adds a bound
// by another parameter of the same component: the value must exceed that key's value
// (checked once both are read, in declaration order).
struct Bound {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::string text;
  std::string above_key;
  bool ok(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
};
Bound any_finite();
Bound greater(double a);             // > a
Bound at_least(double a);            // >= a
Bound open_interval(double a, double b);  // in (a, b)
Bound greater_than_key(std::string key);  // > the value of key

// One parameter as a scenario writes it.
struct ParamSpec {
  // Records: an array of tables ([[disturbance.terms]]), each with the keys of `fields`.
  // Text: a string (file_path: a file, relative to the scenario; the loader resolves it).
  enum class Type { Number, Integer, Vector, Choice, Records, Text };
  // How the default is formed. Value: `def` (a vector of fixed length, or a number); Repeat:
  // def[0] for every joint; TwoJoint: `def` for two joints, required otherwise; RepeatKey:
  // the value of `def_key` (a number read before) for every joint; Scaled: the number
  // (def[0] × def_key) / def[1], def_key a number read before (the paper's +20 % is 12/10,
  // so that decimal inputs give the nearest double: 1.2 × 1.5 = 1.7999999999999998,
  // (12 × 1.5)/10 = 1.8); FromModel: what the plant model's file says (PlantModelInfo::load);
  // Required: none (Records: none means no records).
  enum class Default { Value, Repeat, TwoJoint, RepeatKey, Scaled, FromModel, Required };

  std::string key;                  // full dotted key, e.g. "controller.a3"
  Type type = Type::Number;
  int length = 0;                   // Vector: fixed length; 0 = one entry per joint
  Default def_kind = Default::Value;
  std::vector<double> def;
  std::string def_key;
  std::string def_choice;           // Choice: the default option
  std::vector<std::string> choices; // Choice: the options
  Bound bound;                      // Number, Vector; Integer: lo..hi
  std::string unit;                 // SI unit of the value ("" = dimensionless or mixed)
  std::string doc;                  // one line
  std::string source;               // where it comes from: "MODEL.md §5, eq 48"
  std::string def_text;             // the default as the docs say it ("" = derived)
  std::string range_text;           // the range as the docs say it ("" = bound.text)
  bool tunable = false;             // a gain `settle tune` and the reproduction's gain tables list
  bool joint_index = false;         // Integer: a 1-based joint number, 1..n
  bool file_path = false;           // Text: a file, relative to the scenario
  std::vector<ParamSpec> fields;    // Records: the keys of each record (keys relative to it)

  // Chained setters for declarations that read as one line each.
  ParamSpec& defaults(std::string text) { def_text = std::move(text); return *this; }
  ParamSpec& range(std::string text) { range_text = std::move(text); return *this; }
  ParamSpec& in(std::string u) { unit = std::move(u); return *this; }
  ParamSpec& tune() { tunable = true; return *this; }
  ParamSpec& repeat_of(std::string key) { def_kind = Default::RepeatKey; def_key = std::move(key); return *this; }
  ParamSpec& scaled_from(std::string key, double num, double den) {
    def_kind = Default::Scaled;
    def_key = std::move(key);
    def = {num, den};
    return *this;
  }
  ParamSpec& required() { def_kind = Default::Required; def.clear(); return *this; }

  // The docs' words: "double", "int", "string", "array[n]", "array[3]".
  std::string type_name() const;
  // The default and range as the docs and the schema say them.
  std::string default_text() const;
  std::string range_doc() const;
};

ParamSpec number(std::string key, double def, Bound b, std::string doc, std::string source);
ParamSpec integer(std::string key, long def, long lo, long hi, std::string doc, std::string source);
ParamSpec per_joint(std::string key, double def, Bound b, std::string doc, std::string source);
// A per-joint vector whose default is given for two joints only (required for other n).
ParamSpec two_joint(std::string key, double a, double b, Bound bound, std::string doc, std::string source);
ParamSpec fixed(std::string key, std::vector<double> def, Bound b, std::string doc, std::string source);
ParamSpec choice(std::string key, std::string def, std::vector<std::string> options, std::string doc,
                 std::string source);
// A string; a file path (relative to the scenario) when `path`. Required when def is empty.
ParamSpec text(std::string key, std::string def, bool path, std::string doc, std::string source);
// A per-joint vector whose default the plant model's file gives (PlantModelInfo::load).
ParamSpec from_model(std::string key, Bound b, std::string def_text, std::string doc, std::string source);
// A 1-based joint number, required.
ParamSpec joint_number(std::string key, std::string doc, std::string source);
// An array of tables, each with the keys of `fields` (their keys are the record's own: "joint").
ParamSpec records(std::string key, std::vector<ParamSpec> fields, std::string doc, std::string source);

// The values of a component's parameters as the loader read them (defaults filled in).
// Reading a key the component did not declare is a programming error (std::logic_error).
class ParamValues {
 public:
  double number(std::string_view key) const;
  long integer(std::string_view key) const;
  const VecN& vec(std::string_view key) const;
  const std::string& choice(std::string_view key) const;
  const std::vector<ParamValues>& records(std::string_view key) const;
  const std::string& text(std::string_view key) const;
  bool has(std::string_view key) const { return values_.find(key) != values_.end(); }

  void set_number(std::string key, double v);
  void set_integer(std::string key, long v);
  void set_vec(std::string key, VecN v);
  void set_choice(std::string key, std::string v);
  void set_records(std::string key, std::vector<ParamValues> v);
  void set_text(std::string key, std::string v);

 private:
  struct Value {
    ParamSpec::Type type = ParamSpec::Type::Number;
    double x = 0.0;
    long i = 0;
    VecN v;
    std::string s;
    std::vector<ParamValues> r;
  };
  const Value& get(std::string_view key, ParamSpec::Type t) const;
  std::map<std::string, Value, std::less<>> values_;
};

// What a controller has, for the checks that apply to it (verify) and the reports.
struct Capabilities {
  bool surface = false;      // a sliding variable s per joint (signal "s", tracked("s")): |s| levels, switching checks
  bool fnitsm = false;       // the paper's FNITSM surface (eq 22): the paper's parameter conditions apply
  bool cffop = false;        // the CFFOP approach law (eq 44) unless controller.approach = "power"
  bool network = false;      // the ARBFNN (eq 14, 20, 37): the network checks
  bool compensator = false;  // the ASO (eq 25, 29): Theorem 1, the Lyapunov checks
};

using ControllerFactory =
    std::function<std::unique_ptr<Controller>(const ParamValues& p, int joints, const LoopOptions& opts)>;

struct ControllerInfo {
  std::string name;                // controller.kind; a plugin's is reported as "plugin:NAME"
  std::string doc;                 // one line
  std::string source;              // "MODEL.md §5, eq 48"
  Capabilities caps;
  std::vector<ParamSpec> params;   // the keys it reads, in reading order
  ControllerFactory make;
  std::string plugin;              // "" built in; else the library it came from
  // The name reports and HDF5 files record: NAME, or plugin:NAME.
  std::string report_name() const { return plugin.empty() ? name : "plugin:" + name; }
  // Its tunable keys, in declaration order.
  std::vector<std::string> tunable_keys() const;
};

// The parameters of several declarations, each key once (its first declaration), in order: the
// rows of a family whose entries share keys. A single list gives its parameters' addresses.
std::vector<const ParamSpec*> params_once(const std::vector<const std::vector<ParamSpec>*>& lists);

// The built-in controllers, in the order of controller.kind's choices.
const std::vector<ControllerInfo>& builtin_controllers();
// A built-in controller by name, or nullptr.
const ControllerInfo* find_builtin_controller(std::string_view name);
// Every parameter of the built-in controllers, each key once (the first declaration), in
// order. Two declarations of one key must agree (tests/test_registry.cpp checks it).
std::vector<const ParamSpec*> builtin_controller_params();

// Checks a plugin's declaration (its name, its keys under controller.NAME., its factory);
// throws std::invalid_argument with the reason.
void check_plugin_declaration(const ControllerInfo& info);

// What a controller of the scenario is: its declaration and the values read for it.
struct ControllerConfig {
  const ControllerInfo* info = nullptr;  // owned by the registry or a loaded plugin: lives to exit
  ParamValues params;
  std::unique_ptr<Controller> make(int joints, const LoopOptions& opts) const;
  const Capabilities& caps() const;
  std::string name() const { return info ? info->report_name() : "none"; }
};

// --- the other families ------------------------------------------------------------------
// Plant models, references, disturbances and reaching laws. An entry is declared once: its
// name (the value of its family's kind key), doc line, source, the joint count it is defined
// for, its parameters and its factory. The loader, the schema and docs/scenario_keys.md read
// these declarations; a new reference is one entry in models/signals.cpp.
struct ComponentInfo {
  std::string name;
  std::string doc;                 // one line
  std::string source;
  int joints = 0;                  // the one joint count it is defined for; 0 = any
  std::vector<ParamSpec> params;   // the keys it reads, in reading order
};

// A family: its kind key and the default entry. `every_key`: every entry's keys are read,
// defaults filled in (the reaching laws, like the controllers); otherwise the chosen entry's
// keys are read and another entry's only when given (checked, kept, unused).
struct Family {
  std::string kind_key;            // "reference.kind"
  std::string def;                 // the default entry's name
  bool every_key = false;
  bool show_joints = true;         // the choices say "(n = 2)" of an entry for one joint count
  std::string doc, source;         // the kind key's row
  std::vector<const ComponentInfo*> entries;
  const ComponentInfo* find(std::string_view name) const;
  // "\"paper_eq46\" (n = 2), \"constant\", ...": the kind key's range as the docs say it.
  std::string choices_text() const;
  std::vector<std::string> names() const;
  // Every entry's parameters, each key once (the first declaration), in order.
  std::vector<const ParamSpec*> params() const;
};

// q_r(t) (MODEL.md §2): eq 46 and the others.
struct ReferenceInfo : ComponentInfo {
  std::function<std::unique_ptr<Reference>(const ParamValues& p, int joints)> make;
};
// tau_d(t) (MODEL.md §1): every built-in disturbance is a sum of sinusoid terms.
struct DisturbanceInfo : ComponentInfo {
  std::function<std::vector<SinusoidTerm>(const ParamValues& p, int joints)> terms;
};
// The reaching law u(s) of the scalar approach-law system (MODEL.md §12).
struct ReachingLawInfo : ComponentInfo {
  ReachingLaw law = ReachingLaw::Cffop;
};
// What plant.model names: a closed-loop arm, or the scalar approach-law system. `tables` are
// the scenario tables it reads besides [scenario], [solver] and plant.model; a key of another
// model's table is refused. Exactly one of arm and approach is set.
// What a plant model's file says (load): its joint count and the defaults of its FromModel keys.
struct PlantFile {
  int joints = 0;
  std::map<std::string, VecN, std::less<>> defaults;
};
struct PlantModelInfo : ComponentInfo {
  std::vector<std::string> tables;
  // A model read from a file (urdf): its Text keys are read first, then load() says the joint
  // count and the FromModel defaults; it throws std::invalid_argument naming the file and the
  // element. Unset: joints is the declared count (or plant.joints).
  std::function<PlantFile(const ParamValues& text_keys)> load;
  std::function<void(const ParamValues& p, int joints, PlantParams& out)> arm;
  std::function<void(const ParamValues& p, ApproachParams& out)> approach;
};

template <class Info>
Family make_family(const std::vector<Info>& infos, std::string kind_key, std::string def, bool every_key, std::string doc,
                   std::string source) {
  Family f;
  f.kind_key = std::move(kind_key);
  f.def = std::move(def);
  f.every_key = every_key;
  f.doc = std::move(doc);
  f.source = std::move(source);
  for (const auto& i : infos) f.entries.push_back(&i);
  return f;
}

const std::vector<ReferenceInfo>& builtin_references();
const std::vector<DisturbanceInfo>& builtin_disturbances();
const std::vector<ReachingLawInfo>& builtin_reaching_laws();
const std::vector<PlantModelInfo>& builtin_plant_models();
const Family& reference_family();
const Family& disturbance_family();
const Family& reaching_law_family();    // approach.law
const Family& plant_model_family();     // plant.model (its params: the plant's keys)
// The name of a reaching law ("cffop", ...).
const std::string& reaching_law_name(ReachingLaw law);

// A chosen entry and the values read for it.
template <class Info>
struct ComponentConfig {
  const Info* info = nullptr;      // owned by the registry: lives to exit
  ParamValues params;
  std::string name() const { return info ? info->name : ""; }
};
struct ReferenceConfig : ComponentConfig<ReferenceInfo> {
  std::unique_ptr<Reference> make(int joints) const;
};
struct DisturbanceConfig : ComponentConfig<DisturbanceInfo> {
  std::vector<SinusoidTerm> terms(int joints) const;
};

// --- plugins -----------------------------------------------------------------------------
// A plugin is a shared library built against the installed settle package (examples/) with
// exactly one SETTLE_PLUGIN(function) line, `function` returning its ControllerInfo. The ABI
// version changes whenever ControllerInfo, ParamSpec, ParamValues, Controller or LoopContext
// change; a library built for another version is refused when it is loaded.
constexpr int kPluginAbi = 2;

}  // namespace settle::models

#define SETTLE_PLUGIN(declare_fn)                                                                     \
  extern "C" __attribute__((visibility("default"))) int settle_plugin_abi() { return ::settle::models::kPluginAbi; } \
  extern "C" __attribute__((visibility("default"))) void settle_plugin_declare(::settle::models::ControllerInfo* out) { \
    *out = declare_fn();                                                                               \
  }
