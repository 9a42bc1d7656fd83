// settle/data: the scenario loader and validator (scenario.hpp). The schema is the table below
// plus every controller's declared parameters (models/registry.hpp); docs/scenario_keys.md
// documents it, and tests/test_registry.cpp checks every row's type, default, range and spec
// against it, both ways.
//
// Pipeline: parse the TOML text (syntax errors carry file:line:col) -> apply the --set
// overrides (each value parsed as TOML and inserted into the tree, its nodes tagged with the
// source "--set KEY") -> reject unknown keys (nearest valid key suggested) -> read every key
// of the schema in a fixed order, checking type, vector length, finiteness and range, filling
// defaults -> build the Scenario and, alongside, the resolved TOML table.
//
// Every error is one line, "LOCATION: KEY: what was expected (got WHAT)", where LOCATION is
// "FILE:LINE" for a value from the file and "--set KEY" for a value from an override (the key
// is then not repeated when it is the overridden key itself).
#include "data/scenario.hpp"
#include "data/toml_file.hpp"

#include "data/plugins.hpp"
#include "models/registry.hpp"

#include <fmt/core.h>

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <tuple>

namespace settle::data {
namespace {

using models::VecN;

// ---------------------------------------------------------------------------------------
// The schema. One row per dotted key; schema_rows() and schema_keys() come from it,
// docs/scenario_keys.md follows it. The controllers' rows are their declarations'.
// Keys "disturbance.terms.X" are the keys inside each [[disturbance.terms]] table.
using KeyInfo = KeyDoc;

// controller.kind's options: the registry's built-in controllers, then "plugin".
std::vector<std::string> controller_kinds() {
  std::vector<std::string> k;
  for (const auto& c : models::builtin_controllers()) k.push_back(c.name);
  k.push_back("plugin");
  return k;
}

std::string quoted_list(const std::vector<std::string>& v) {
  std::string t;
  for (const auto& x : v) t += (t.empty() ? "\"" : ", \"") + x + "\"";
  return t;
}

// The solver's methods by name ("bdf", "adams", ...): the choices of solver.method and hold_method.
std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& m : solver::methods()) names.emplace_back(m.name);
  return names;
}

std::vector<std::string> linear_solver_names() {
  std::vector<std::string> names;
  for (const auto& m : solver::linear_solvers()) names.emplace_back(m.name);
  return names;
}

// A schema row from a declared parameter.
KeyInfo row_of(const models::ParamSpec& p) {
  return {p.key, p.type_name(), p.default_text(), p.range_doc(), p.doc, p.source};
}

// The families whose kind key chooses a declared entry (models/registry.hpp).
const std::vector<const models::Family*>& families() {
  static const std::vector<const models::Family*> f = {&models::plant_model_family(), &models::reference_family(),
                                                       &models::disturbance_family(), &models::reaching_law_family()};
  return f;
}

// A family's kind row.
KeyInfo kind_row(const models::Family& f) {
  return {f.kind_key, "string", "\"" + f.def + "\"", f.choices_text(), f.doc, f.source};
}

// "two_link requires 2": the plant models defined for one joint count.
std::string joints_rule() {
  std::string t;
  for (const auto* e : models::plant_model_family().entries)
    if (e->joints) t += fmt::format("{}{} requires {}", t.empty() ? "" : ", ", e->name, e->joints);
  return t;
}

const std::vector<KeyInfo>& schema() {
  static const std::vector<KeyInfo> rows = {
      // scenario
      {"scenario.name", "string", "file name without extension", "", "scenario name, used in reports and output files", "-"},
      {"scenario.description", "string", "\"\"", "", "free-text description", "-"},
      // plant: plant.model and plant.joints here; each model's keys, each family's kind and
      // keys come from their declarations (models/registry.hpp), inserted after these rows.
      {"plant.model", "string", "", "", "", ""},
      {"plant.joints", "int", "2", "1..8; " + joints_rule(), "number of joints n (length of every per-joint array)", "MODEL.md §1"},
      {"reference.kind", "", "", "", "", ""},
      {"disturbance.kind", "", "", "", "", ""},
      // controller: controller.kind and controller.plugin here; every controller's own keys
      // come from its declaration (models/registry.hpp), inserted after these two rows.
      {"controller.kind", "string", "\"cffop_fnitsmc\"", quoted_list(controller_kinds()), "controller variant (eq 48 / 50 / 49), or a Case 1 baseline: AFNITSMC (the FNITSM surface without p1, τ = M̂(q̈_r + r1Θ1 + r2Θ2 + k̂ sign(s)) + N̂) or ANFTSMC (BASELINES.md), or a plugin (controller.plugin)", "MODEL.md §5, BASELINES.md"},
      {"controller.plugin", "string", "\"\"", "a shared library, relative to the scenario", "the plugin library of controller.kind = \"plugin\" (loaded only with the user's consent: settle --plugin LIB, or its directory in SETTLE_PLUGIN_PATH; docs/plugins.md)", "docs/plugins.md"},
      {"approach.law", "", "", "", "", ""},
      // solver
      {"solver.mode", "string", "\"continuous\"", "\"continuous\", \"sampled\", \"rk4\", \"euler\"", "integration mode", "SOLVER.md"},
      {"solver.method", "string", "\"bdf\"", quoted_list(method_names()), "integrator: CVODES linear multistep (bdf, adams) or ARKODE Runge-Kutta (explicit bs23, dp45, verner56; implicit dirk45); docs/performance.md says which is fastest where", "SOLVER.md item 5"},
      {"solver.hold_method", "string", "\"dp45\"", quoted_list(method_names()), "sampled-data mode: the integrator of the plant between samples (the held input makes it smooth; solver.method is then unused)", "SOLVER.md \"Sampled-data\""},
      {"solver.linear_solver", "string", "\"auto\"", quoted_list(linear_solver_names()), "the Newton systems of bdf and dirk45: a difference-quotient Jacobian with dense LU, or matrix-free GMRES; auto takes dense up to 24 states, GMRES above (measured: docs/performance.md)", "issue 15 item 6"},
      {"solver.rtol", "double", "1e-8", "> 0", "relative tolerance (states and quadratures)", "SOLVER.md"},
      {"solver.atol", "double", "1e-10", "> 0", "absolute tolerance (states and quadratures)", "SOLVER.md"},
      {"solver.t_final", "double", "10 (assumed)", ">= 1e-9", "simulation horizon t_f [s]", "MODEL.md §2"},
      {"solver.output_rate", "double", "1000", ">= 0, at most 1e8 rows over t_final", "uniform output rate [Hz]; 0 = event and end points only", "SOLVER.md item 7"},
      {"solver.step", "double", "1e-3", "> 0, at most 1e9 steps over t_final (sampled, rk4, euler)", "sample period (sampled) or fixed step (euler, rk4) [s]", "SOLVER.md"},
      {"solver.max_step", "double", "0", ">= 0", "maximum step of the integrator [s]; 0 = unlimited", "SOLVER.md"},
      {"solver.max_steps", "int", "50000000", "> 0", "total internal steps over the run", "SOLVER.md"},
      {"solver.max_events", "int", "200000", "> 0", "total located events over the run", "SOLVER.md item 3"},
      {"solver.zeno_events", "int", "100", ">= 2", "this many events within zeno_window is a Zeno burst: stop", "SOLVER.md item 3"},
      {"solver.zeno_window", "double", "1e-9", "> 0", "time span of a Zeno burst [s]", "SOLVER.md item 3"},
      {"solver.max_rhs_evals", "int", "0", ">= 0", "right-hand-side evaluations over the run (Jacobians' included); reaching it stops the run with status step_limit, at the same point on every machine; 0 = unlimited", "-"},
      {"solver.diverge_e1", "double", "0", ">= 0", "divergence bound [rad]: the located instant |e1| of any joint reaches it (|s| on the approach-law model) ends the run with status diverged, a run that has lost the reference; 0 = none", "-"},
      {"solver.max_wall_seconds", "double", "0", ">= 0", "wall-clock safety net [s]: a run it stops is undecided (status wall_limit; a campaign records no measure of it, a tuning evaluation fails), since where it stops depends on the machine; use max_steps, max_rhs_evals or diverge_e1 for limits that decide; 0 = unlimited", "SOLVER.md"},
      {"solver.power_zero_events", "bool", "false", "", "restart at zero crossings of fractional-power arguments", "SOLVER.md item 2"},
      {"solver.arrival", "bool", "true", "", "hold a finite-time arrival: once e1, e1' and the controller's s of a joint enter the arrival band, put the joint on e1 = e1' = 0 and evaluate its fractional powers there, if the field keeps it in the band to t_final (continuous mode; docs/sliding.md)", "issue 12, SOLVER.md item 2"},
      {"solver.arrival_level", "double", "0 (= 1e3 atol)", ">= 0", "half-width of the arrival band in e1 [rad], e1' [rad/s] and s; 0 = 1e3 solver.atol, the smallest level whose crossing the integrator resolves before it crawls", "issue 12"},
  };
  static const std::vector<KeyInfo> all = [] {
    std::vector<KeyInfo> out;
    auto specs = [&](const std::vector<const models::ParamSpec*>& ps) {
      for (const models::ParamSpec* p : ps) {
        out.push_back(row_of(*p));
        for (const auto& f : p->fields) {
          models::ParamSpec full = f;
          full.key = p->key + "." + f.key;
          out.push_back(row_of(full));
        }
      }
    };
    // Every arm model's keys (a key two models read is declared alike), or the approach-law
    // system's.
    auto models_of = [&](bool arm) {
      std::vector<const std::vector<models::ParamSpec>*> lists;
      for (const auto& m : models::builtin_plant_models())
        if (static_cast<bool>(m.arm) == arm) lists.push_back(&m.params);
      specs(models::params_once(lists));
    };
    for (const auto& r : rows) {
      const models::Family* f = nullptr;
      for (const models::Family* g : families())
        if (g->kind_key == r.key) f = g;
      if (f) out.push_back(kind_row(*f));
      else out.push_back(r);
      if (r.key == "plant.joints") models_of(true);
      if (f && f != &models::plant_model_family()) specs(f->params());
      if (r.key == "approach.law") models_of(false);
      if (r.key == "controller.plugin") specs(models::builtin_controller_params());
    }
    return out;
  }();
  return all;
}

constexpr std::string_view kSetPrefix = "--set ";

// A key inside a record of an array of tables ("disturbance.terms.joint").
bool is_term_field(std::string_view key) {
  for (const models::Family* f : families())
    for (const models::ParamSpec* p : f->params())
      if (p->type == models::ParamSpec::Type::Records && key.size() > p->key.size() + 1 &&
          key.substr(0, p->key.size() + 1) == p->key + ".")
        return true;
  return false;
}

// Keys that may appear in the tree (every schema key except the fields inside a term).
const std::vector<std::string>& leaf_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const auto& r : schema())
      if (!is_term_field(r.key)) k.emplace_back(r.key);
    return k;
  }();
  return keys;
}

// Every table of the schema: the proper prefixes of the leaf keys.
const std::set<std::string>& table_keys() {
  static const std::set<std::string> tables = [] {
    std::set<std::string> t;
    for (const auto& k : leaf_keys())
      for (std::size_t p = k.find('.'); p != std::string::npos; p = k.find('.', p + 1))
        t.insert(k.substr(0, p));
    return t;
  }();
  return tables;
}

bool is_leaf(std::string_view key) {
  const auto& k = leaf_keys();
  return std::find(k.begin(), k.end(), key) != k.end();
}
bool is_table(const std::string& key) { return table_keys().count(key) > 0; }

// ---------------------------------------------------------------------------------------
// Suggestions: nearest key by Levenshtein distance over the full dotted keys, also matching
// the same (or a close) leaf name in another table: plant.m1 -> plant.true.m1 or
// plant.nominal.m1.
std::size_t levenshtein(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1] ? 1 : 0)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string_view leaf_of(std::string_view key) {
  const auto p = key.rfind('.');
  return p == std::string_view::npos ? key : key.substr(p + 1);
}

// "did you mean X?" / "did you mean X or Y?", or "" when nothing is close.
std::string suggestion(std::string_view unknown, const std::vector<std::string>& candidates) {
  const std::string_view leaf = leaf_of(unknown);
  struct Scored {
    std::size_t score, full, order;
    const std::string* key;
  };
  std::vector<Scored> scored;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    const std::string& c = candidates[i];
    const std::string_view cleaf = leaf_of(c);
    const std::size_t full = levenshtein(unknown, c);
    // The same leaf in another table ranks first (controller.k1 -> controller.aso.k1), then
    // one edit of the full key or of the leaf, then a prefix of a leaf (amp -> amplitude).
    std::size_t score = leaf == cleaf ? 0 : std::min(full, levenshtein(leaf, cleaf) + 1);
    if (leaf.size() >= 3 && cleaf.substr(0, leaf.size()) == leaf) score = std::min<std::size_t>(score, 2);
    scored.push_back({score, full, i, &c});
  }
  if (scored.empty()) return {};
  std::sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) {
    return std::tie(a.score, a.full, a.order) < std::tie(b.score, b.full, b.order);
  });
  const std::size_t threshold = std::max<std::size_t>(2, leaf.size() / 2);
  if (scored[0].score > threshold) return {};
  std::vector<std::string> best;
  for (const auto& s : scored)
    if (s.score == scored[0].score && best.size() < 3) best.push_back(*s.key);
  std::string out = "did you mean " + best[0];
  for (std::size_t i = 1; i < best.size(); ++i) out += (i + 1 == best.size() ? " or " : ", ") + best[i];
  return out + "?";
}

// ---------------------------------------------------------------------------------------
// Describing values in messages.
std::string one_line(std::string_view s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\u{:04x}", u);  // no raw control bytes
    else out += c;
  }
  return out;
}

std::string quote(std::string_view s) { return "\"" + one_line(s) + "\""; }

std::string num_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (v == std::floor(v) && std::fabs(v) < 1e16) return fmt::format("{:.1f}", v);
  return fmt::format("{}", v);
}

std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "string " + quote(n.as_string()->get());
    case toml::node_type::integer: return fmt::format("integer {}", n.as_integer()->get());
    case toml::node_type::floating_point: {
      const double v = n.as_floating_point()->get();
      return std::isfinite(v) ? "float " + num_text(v) : num_text(v);
    }
    case toml::node_type::boolean: return n.as_boolean()->get() ? "boolean true" : "boolean false";
    case toml::node_type::array: {
      const std::size_t k = n.as_array()->size();
      return fmt::format("array of {} element{}", k, k == 1 ? "" : "s");
    }
    case toml::node_type::table: return "table";
    case toml::node_type::date: return "date";
    case toml::node_type::time: return "time";
    case toml::node_type::date_time: return "date-time";
    default: return "nothing";
  }
}

std::string join_quoted(const std::vector<std::string>& options) {
  std::string out;
  for (std::size_t i = 0; i < options.size(); ++i) out += (i ? ", " : "") + quote(options[i]);
  return out;
}

// A closed / open interval for range checks; an empty text means "any finite number".
using Range = models::Bound;
Range any() { return models::any_finite(); }
Range gt(double a) { return models::greater(a); }
Range ge(double a) { return models::at_least(a); }

VecN rep(int n, double v) { return VecN::Constant(n, v); }
VecN vec2(double a, double b) {
  VecN v(2);
  v << a, b;
  return v;
}


std::string file_stem(const std::string& path) {
  std::string s = std::filesystem::path(path).stem().string();
  return s.empty() ? "scenario" : s;
}

// ---------------------------------------------------------------------------------------
// Why a key without a default is required (the message names it and points at its cause).
struct Why {
  const toml::node* at = nullptr;
  std::string reason;
};

class Loader {
 public:
  Loader(toml::table& root, std::string path, std::set<std::string> override_sources)
      : root_(root), path_(std::move(path)), override_sources_(std::move(override_sources)) {}

  Scenario run();
  void read_arm(Scenario& sc);
  void read_approach(Scenario& sc);
  void read_solver(Scenario& sc);

  // --- locations and errors -----------------------------------------------------------
  std::string where(const toml::source_region& src) const {
    if (src.path && override_sources_.count(*src.path)) return *src.path;
    if (src.begin.line > 0) return fmt::format("{}:{}", path_, src.begin.line);
    return path_;
  }
  std::string where(const toml::node* n) const { return n ? where(n->source()) : path_; }

  [[noreturn]] void fail_at(const std::string& loc, std::string_view key, const std::string& text) const {
    if (loc == std::string(kSetPrefix) + std::string(key)) throw InputError(fmt::format("{}: {}", one_line(loc), one_line(text)));
    throw InputError(fmt::format("{}: {}: {}", one_line(loc), one_line(key), one_line(text)));
  }
  [[noreturn]] void fail(const toml::node* n, std::string_view key, const std::string& expected,
                         const std::string& got) const {
    fail_at(where(n), key, fmt::format("expected {} (got {})", expected, got));
  }

 private:
  // --- lookup ---------------------------------------------------------------------------
  const toml::node* find(std::string_view key) const {
    const toml::node* n = &root_;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = key.find('.', start);
      const std::string_view part = key.substr(start, dot == std::string_view::npos ? key.npos : dot - start);
      const toml::table* t = n->as_table();
      if (!t) return nullptr;
      n = t->get(part);
      if (!n) return nullptr;
      if (dot == std::string_view::npos) return n;
      start = dot + 1;
    }
  }

  // --- the resolved table ----------------------------------------------------------------
  template <typename V>
  void put(std::string_view key, V&& value) {
    toml::table* t = &resolved_;
    std::size_t start = 0;
    for (std::size_t dot = key.find('.'); dot != std::string_view::npos; dot = key.find('.', start)) {
      const std::string_view part = key.substr(start, dot - start);
      auto [it, inserted] = t->insert(part, toml::table{});
      t = it->second.as_table();
      start = dot + 1;
    }
    t->insert_or_assign(key.substr(start), std::forward<V>(value));
  }
  void put_vec(std::string_view key, const VecN& v) {
    toml::array a;
    for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
    put(key, std::move(a));
  }

  // --- readers from a node (nullptr = absent) ------------------------------------------
  double number_node(const toml::node* n, std::string_view key, std::optional<double> def,
                     const Range& r, const Why& why = {}) const {
    const std::string expected = r.text.empty() ? "a number" : "a number " + r.text;
    if (!n) {
      if (!def) fail(why.at, key, expected + ", " + why.reason, "nothing");
      return *def;
    }
    if (!n->is_number()) fail(n, key, expected, describe(*n));
    const double v = n->is_integer() ? static_cast<double>(n->as_integer()->get())
                                     : n->as_floating_point()->get();
    if (!std::isfinite(v)) fail(n, key, r.text.empty() ? "a finite number" : "a finite number " + r.text, num_text(v));
    if (!r.ok(v)) fail(n, key, expected, num_text(v));
    return v;
  }

  long integer_node(const toml::node* n, std::string_view key, std::optional<long> def, long lo,
                    long hi, const Why& why = {}) const {
    std::string expected = hi >= INT_MAX ? (lo == 1 ? "an integer > 0" : fmt::format("an integer >= {}", lo))
                                          : fmt::format("an integer in {}..{}", lo, hi);
    if (!n) {
      if (!def) fail(why.at, key, expected + ", " + why.reason, "nothing");
      return *def;
    }
    if (!n->is_integer()) fail(n, key, expected, describe(*n));
    const int64_t v = n->as_integer()->get();
    if (v > hi) fail(n, key, fmt::format("an integer in {}..{}", lo, hi), fmt::format("{}", v));
    if (v < lo) fail(n, key, expected, fmt::format("{}", v));
    return static_cast<long>(v);
  }

  // --- readers by key (they also record the final value in the resolved table) ----------
  double number(std::string_view key, std::optional<double> def, const Range& r, const Why& why = {}) {
    const double v = number_node(find(key), key, def, r, why);
    put(key, v);
    return v;
  }

  long integer(std::string_view key, std::optional<long> def, long lo, long hi, const Why& why = {}) {
    const long v = integer_node(find(key), key, def, lo, hi, why);
    put(key, static_cast<int64_t>(v));
    return v;
  }

  // An array of one number per joint, or of `len` numbers when len > 0. A per-joint key also
  // takes one number for every joint (as MATLAB users write a gain): the resolved scenario
  // records it expanded.
  VecN vec(std::string_view key, std::optional<VecN> def, const Range& r, const Why& why = {}, int len = 0) {
    const int n_ = len > 0 ? len : this->n_;
    const toml::node* n = find(key);
    const std::string expected = fmt::format("an array of {} number{}", n_, n_ == 1 ? "" : "s");
    VecN v;
    if (!n) {
      if (!def) fail(why.at, key, expected + ", " + why.reason, "nothing");
      v = *def;
    } else if (len == 0 && n->is_number()) {
      const double x = n->is_integer() ? static_cast<double>(n->as_integer()->get()) : n->as_floating_point()->get();
      if (!std::isfinite(x)) fail(n, key, "a finite number", num_text(x));
      if (!r.ok(x)) fail(n, key, "every element " + r.text, num_text(x));
      v = VecN::Constant(n_, x);
    } else {
      const toml::array* a = n->as_array();
      if (!a) fail(n, key, len > 0 ? expected : expected + " (one per joint) or one number for every joint", describe(*n));
      if (static_cast<int>(a->size()) != n_) fail(n, key, expected, describe(*n));
      v.resize(n_);
      for (int i = 0; i < n_; ++i) {
        const toml::node& e = (*a)[static_cast<std::size_t>(i)];
        if (!e.is_number()) fail(&e, key, expected, fmt::format("{} at element {}", describe(e), i + 1));
        const double x = e.is_integer() ? static_cast<double>(e.as_integer()->get()) : e.as_floating_point()->get();
        if (!std::isfinite(x)) fail(&e, key, "finite numbers", fmt::format("{} at element {}", num_text(x), i + 1));
        if (!r.ok(x)) fail(&e, key, "every element " + r.text, fmt::format("{} at element {}", num_text(x), i + 1));
        v[i] = x;
      }
    }
    put_vec(key, v);
    return v;
  }

  std::string str(std::string_view key, const std::string& def) {
    const toml::node* n = find(key);
    std::string v = def;
    if (n) {
      if (!n->is_string()) fail(n, key, "a string", describe(*n));
      v = n->as_string()->get();
    }
    put(key, v);
    return v;
  }

  // One of `options`; returns its index.
  std::size_t choice(std::string_view key, const std::string& def, const std::vector<std::string>& options) {
    const toml::node* n = find(key);
    std::string v = def;
    const std::string expected = options.size() == 1 ? quote(options[0]) : "one of " + join_quoted(options);
    if (n) {
      if (!n->is_string()) fail(n, key, expected, describe(*n));
      v = n->as_string()->get();
    }
    const auto it = std::find(options.begin(), options.end(), v);
    if (it == options.end()) fail(n, key, expected, quote(v));
    put(key, v);
    return static_cast<std::size_t>(it - options.begin());
  }

  bool boolean(std::string_view key, bool def) {
    const toml::node* n = find(key);
    bool v = def;
    if (n) {
      if (!n->is_boolean()) fail(n, key, "true or false", describe(*n));
      v = n->as_boolean()->get();
    }
    put(key, v);
    return v;
  }

  // --- the passes ------------------------------------------------------------------------
  struct Unknown {
    std::string key;
    toml::source_region src;
  };
  void collect_unknown(const toml::node& v, const toml::key& k, const std::string& path,
                       std::vector<Unknown>& out) const {
    if (const toml::table* t = v.as_table(); t && !t->empty()) {
      for (auto&& [ck, cv] : *t) collect_unknown(cv, ck, path + "." + std::string(ck.str()), out);
      return;
    }
    // A key an override inserted has no source of its own: its value carries the tag.
    out.push_back({path, k.source().path ? k.source() : v.source()});
  }

  void check_structure(const toml::table& t, const std::string& prefix, std::vector<Unknown>& out) const {
    for (auto&& [k, v] : t) {
      const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      // A quoted key with a dot ("plant.g" = ...) is one key named plant.g, not plant.g.
      if (k.str().find('.') != std::string_view::npos)
        fail(&v, path, fmt::format("an unquoted key such as {}", path),
             fmt::format("the quoted key {}", quote(k.str())));
      if (known_leaf(path)) continue;
      if (known_table(path)) {
        if (!v.is_table()) fail(&v, path, "a table", describe(v));
        check_structure(*v.as_table(), path, out);
        continue;
      }
      collect_unknown(v, k, path, out);
    }
  }

  void reject_unknown_keys() const {
    std::vector<Unknown> unknown;
    check_structure(root_, "", unknown);
    if (unknown.empty()) return;
    const auto first = std::min_element(unknown.begin(), unknown.end(), [](const Unknown& a, const Unknown& b) {
      return a.src.begin.line < b.src.begin.line;
    });
    const std::string s = suggestion(first->key, leaves_);
    fail_at(where(first->src), first->key,
            s.empty() ? "unknown key (no similar key; see docs/scenario_keys.md)" : "unknown key (" + s + ")");
  }

  // One declared parameter; `no_default` says why a key without a default is required.
  // `chosen`: the key belongs to the chosen entry of its family (an array of tables of another
  // entry is not required).
  void read_param(const models::ParamSpec& p, const Why& no_default, models::ParamValues& out, bool chosen = true) {
    using T = models::ParamSpec::Type;
    using D = models::ParamSpec::Default;
    const std::string& key = p.key;
    const bool none = p.def_kind == D::Required;
    switch (p.type) {
      case T::Number: {
        std::optional<double> def;
        if (p.def_kind == D::Scaled) def = (p.def.at(0) * out.number(p.def_key)) / p.def.at(1);
        else if (!none) def = p.def.at(0);
        out.set_number(key, number(key, def, p.bound, no_default));
        break;
      }
      case T::Integer:
        out.set_integer(key, integer(key, none ? std::nullopt : std::optional<long>(static_cast<long>(p.def.at(0))),
                                     static_cast<long>(p.bound.lo), p.joint_index ? n_ : static_cast<long>(p.bound.hi),
                                     no_default));
        break;
      case T::Choice:
        out.set_choice(key, p.choices[choice(key, p.def_choice, p.choices)]);
        break;
      case T::Vector: {
        const int len = p.length > 0 ? p.length : n_;
        std::optional<VecN> def;
        switch (p.def_kind) {
          case D::Value: def = Eigen::Map<const Eigen::VectorXd>(p.def.data(), static_cast<Eigen::Index>(p.def.size())); break;
          case D::Repeat: def = rep(len, p.def.at(0)); break;
          case D::TwoJoint: if (len == 2) def = vec2(p.def.at(0), p.def.at(1)); break;
          case D::RepeatKey: def = rep(len, out.number(p.def_key)); break;
          case D::FromModel: {
            const auto it = file_defaults_.find(key);
            if (it != file_defaults_.end()) def = it->second;
            break;
          }
          case D::Scaled: case D::Required: break;
        }
        out.set_vec(key, vec(key, def, p.bound, no_default, p.length));
        break;
      }
      case T::Records:
        out.set_records(key, read_records(p, no_default, chosen && none));
        break;
      case T::Text: {
        const toml::node* n = find(key);
        if (!n && none) fail(no_default.at, key, "a string, " + no_default.reason, "nothing");
        std::string v = str(key, p.def_choice);
        if (p.file_path) {
          if (v.empty()) fail(n, key, "a file name", "an empty string");
          // Relative to the scenario file, recorded absolute in the resolved scenario.
          std::error_code ec;
          std::filesystem::path f(v);
          if (f.is_relative() && std::filesystem::is_regular_file(path_, ec))
            f = std::filesystem::path(path_).parent_path() / f;
          v = std::filesystem::absolute(f, ec).lexically_normal().string();
          put(key, v);
        }
        out.set_text(key, v);
        break;
      }
    }
  }

  // The bounds between parameters (Bound::above_key), once all are read.
  void check_bounds(const std::vector<const models::ParamSpec*>& specs, const models::ParamValues& out) const {
    for (const models::ParamSpec* p : specs) {
      const std::string& other = p->bound.above_key;
      if (other.empty()) continue;
      const double lo = out.number(other), v = out.number(p->key);
      if (v > lo) continue;
      const toml::node* at = find(p->key);
      const toml::node* at_other = find(other);
      // Name the key the file gave: the default of one against a given other is the other's fault.
      if (at || !at_other) fail(at, p->key, fmt::format("a number > {} = {}", other, num_text(lo)), num_text(v));
      fail(at_other, other, fmt::format("a number < {} = {}", p->key, num_text(v)), num_text(lo));
    }
  }

  // Declared parameters, in order, then the bounds between them. A key without any default
  // is required for `required`'s reason, one without a default for this n for no_default_n's.
  void read_params(const std::vector<const models::ParamSpec*>& specs, const Why& no_default_n, const Why& required,
                   models::ParamValues& out) {
    for (const models::ParamSpec* p : specs)
      read_param(*p, p->def_kind == models::ParamSpec::Default::Required ? required : no_default_n, out);
    check_bounds(specs, out);
  }

  // A family's kind key and the keys of its entries (models::Family): the chosen entry's
  // keys, required where they have no default; another entry's keys as the family says.
  const models::ComponentInfo* read_family(const models::Family& f, const Why& no_default_n, models::ParamValues& out) {
    const toml::node* kind_node = find(f.kind_key);
    const std::vector<std::string> names = f.names();
    const std::size_t k = choice(f.kind_key, f.def, names);
    const models::ComponentInfo* e = f.entries[k];
    out.set_choice(f.kind_key, e->name);
    if (f.show_joints && e->joints && e->joints != n_) {
      std::vector<std::string> fit;
      for (const auto* o : f.entries)
        if (!o->joints || o->joints == n_) fit.push_back(quote(o->name));
      std::string alt;
      for (std::size_t i = 0; i < fit.size(); ++i) alt += (i ? (i + 1 == fit.size() ? " or " : ", ") : "") + fit[i];
      fail(kind_node, f.kind_key,
           fmt::format("{} ({} is defined for {} joints, plant.joints = {})", alt, quote(e->name), e->joints, n_),
           quote(e->name));
    }
    const Why need{kind_node, fmt::format("required by {} = \"{}\"", f.kind_key, e->name)};
    const std::vector<const models::ParamSpec*> specs = f.params();
    for (const models::ParamSpec* p : specs) {
      const bool mine = std::any_of(e->params.begin(), e->params.end(), [&](const models::ParamSpec& q) { return q.key == p->key; });
      // An array of tables is always kept in the resolved scenario (empty when not given).
      if (mine || f.every_key || find(p->key) || p->type == models::ParamSpec::Type::Records)
        read_param(*p, p->def_kind == models::ParamSpec::Default::Required ? need : no_default_n, out, mine);
      if (mine && p->type == models::ParamSpec::Type::Records && out.records(p->key).empty())
        fail(find(p->key), p->key, fmt::format("at least one [[{}]] table, {}", p->key, need.reason), "an empty array");
    }
    return e;
  }

  // An array of tables, each with the keys of p.fields; `need` says why it is required.
  std::vector<models::ParamValues> read_records(const models::ParamSpec& p, const Why& need, bool required) {
    using T = models::ParamSpec::Type;
    const std::string& key = p.key;
    const toml::node* n = find(key);
    std::string names;
    for (const auto& f : p.fields) names += (names.empty() ? "" : ", ") + f.key;
    const std::string expected = fmt::format("an array of [[{}]] tables with keys {}", key, names);
    toml::array out;
    std::vector<models::ParamValues> values;
    if (!n) {
      if (required) fail(need.at, key, expected + ", " + need.reason, "nothing");
    } else {
      const toml::array* a = n->as_array();
      if (!a) fail(n, key, expected, describe(*n));
      for (std::size_t i = 0; i < a->size(); ++i) {
        const toml::node& e = (*a)[i];
        const std::string tkey = fmt::format("{}[{}]", key, i + 1);
        const toml::table* t = e.as_table();
        if (!t) fail(&e, tkey, "a table with keys " + names, describe(e));
        // Unknown keys inside a record, the first in the file.
        const toml::key* bad = nullptr;
        for (auto&& kv : *t) {
          // Not a structured binding: clang 14 (the fuzz build) cannot capture one in a lambda.
          const toml::key& k = kv.first;
          if (std::any_of(p.fields.begin(), p.fields.end(), [&](const models::ParamSpec& f) { return f.key == k.str(); })) continue;
          if (!bad || k.source().begin.line < bad->source().begin.line) bad = &k;
        }
        if (bad) {
          std::vector<std::string> cands;
          for (const auto& f : p.fields) cands.push_back(tkey + "." + f.key);
          const std::string s = suggestion(tkey + "." + std::string(bad->str()), cands);
          fail_at(where(bad->source()), tkey + "." + std::string(bad->str()),
                  "unknown key (" + (s.empty() ? "expected one of " + names : s) + ")");
        }
        const Why field_need{&e, fmt::format("required in every [[{}]]", key)};
        models::ParamValues r;
        toml::table rt;
        for (const auto& f : p.fields) {
          const std::string fkey = tkey + "." + f.key;
          const bool none = f.def_kind == models::ParamSpec::Default::Required;
          if (f.type == T::Integer) {
            const long lo = static_cast<long>(f.bound.lo), hi = f.joint_index ? n_ : static_cast<long>(f.bound.hi);
            const long v = integer_node(t->get(f.key), fkey, none ? std::nullopt : std::optional<long>(static_cast<long>(f.def.at(0))),
                                        lo, hi, field_need);
            r.set_integer(f.key, v);
            rt.insert(f.key, static_cast<int64_t>(v));
          } else {
            const double v = number_node(t->get(f.key), fkey, none ? std::nullopt : std::optional<double>(f.def.at(0)), f.bound,
                                         field_need);
            r.set_number(f.key, v);
            rt.insert(f.key, v);
          }
        }
        values.push_back(std::move(r));
        out.push_back(std::move(rt));
      }
    }
    put(key, std::move(out));
    return values;
  }

  // A key of a table the plant model does not read is a mistake, not a silent no-op.
  void reject_other_tables(const models::PlantModelInfo& model) const {
    std::string reads = "[scenario]";
    for (const auto& t : model.tables) reads += ", [" + t + "]";
    for (const auto& k : leaves_) {
      const std::string table = k.substr(0, k.find('.'));
      if (k == "plant.model" || table == "scenario" || table == "solver" ||
          std::find(model.tables.begin(), model.tables.end(), table) != model.tables.end())
        continue;
      if (const toml::node* n = find(k)) {
        std::string other;
        for (const auto& m : models::builtin_plant_models())
          if (other.empty() && std::find(m.tables.begin(), m.tables.end(), table) != m.tables.end()) other = m.name;
        fail_at(where(n->source()), k,
                fmt::format("not used by plant.model = \"{}\" (it reads only {} and [solver]{})", model.name, reads,
                            other.empty() ? "" : fmt::format("; [{}] needs plant.model = \"{}\"", table, other)));
      }
    }
  }

  // The plugin the scenario names (controller.kind = "plugin"), loaded before any key is
  // checked: its declared keys join the schema for this scenario only.
  void prepare_plugin() {
    const toml::node* k = find("controller.kind");
    if (!k || !k->is_string() || k->as_string()->get() != "plugin") return;
    const toml::node* p = find("controller.plugin");
    if (p && !p->is_string()) fail(p, "controller.plugin", "a string: the path of a plugin library", describe(*p));
    std::error_code ec;
    const std::string base = std::filesystem::is_regular_file(path_, ec) ? std::filesystem::path(path_).parent_path().string() : "";
    try {
      plugin_ = &load_plugin(p ? p->as_string()->get() : "", base);
    } catch (const InputError& e) {
      fail_at(where(p ? p : k), "controller.plugin", e.what());
    }
    for (const auto& s : plugin_->params) {
      leaves_.push_back(s.key);
      for (std::size_t d = s.key.find('.'); d != std::string::npos; d = s.key.find('.', d + 1)) tables_.insert(s.key.substr(0, d));
    }
  }
  bool known_leaf(std::string_view key) const { return std::find(leaves_.begin(), leaves_.end(), key) != leaves_.end(); }
  bool known_table(const std::string& key) const { return tables_.count(key) > 0; }

  toml::table& root_;
  std::string path_;
  std::set<std::string> override_sources_;
  toml::table resolved_;
  int n_ = 2;
  const models::ControllerInfo* plugin_ = nullptr;
  std::map<std::string, VecN, std::less<>> file_defaults_;  // the plant model file's (FromModel keys)
  std::vector<std::string> leaves_ = leaf_keys();
  std::set<std::string> tables_ = table_keys();
};

Scenario Loader::run() {
  prepare_plugin();
  reject_unknown_keys();

  Scenario sc;
  sc.source_path = path_;
  sc.name = str("scenario.name", file_stem(path_));
  sc.description = str("scenario.description", "");

  // --- plant (MODEL.md §1-2): the model, and the tables it reads ----------------------
  {
    const models::Family& f = models::plant_model_family();
    sc.plant_model = static_cast<const models::PlantModelInfo*>(f.entries[choice(f.kind_key, f.def, f.names())]);
    reject_other_tables(*sc.plant_model);
  }
  if (sc.plant_model->approach) read_approach(sc);
  else read_arm(sc);
  read_solver(sc);
  // The fixed-step modes locate no event, so they cannot stop at a position limit.
  if (sc.plant.stop_at_limits && (sc.solver.mode == solver::Mode::RK4 || sc.solver.mode == solver::Mode::Euler))
    fail(find("plant.position_limits"), "plant.position_limits",
         "\"record\" with a fixed-step solver.mode (rk4 and euler locate no event to stop at)", quote("stop"));

  std::ostringstream os;
  os << "# settle: fully resolved scenario (every key, defaults filled in, overrides applied)\n"
     << toml_text(resolved_) << "\n";
  sc.resolved_toml = os.str();
  return sc;
}

void Loader::read_approach(Scenario& sc) {
  sc.model = Model::ApproachLaw;
  const Why none{};
  models::ParamValues v;
  read_family(models::reaching_law_family(), none, v);
  read_params(models::params_once({&sc.plant_model->params}), none, none, v);
  sc.plant_model->approach(v, sc.approach);
}

void Loader::read_arm(Scenario& sc) {
  sc.model = Model::Arm;
  const models::PlantModelInfo& model = *sc.plant_model;
  const Why need_model{find("plant.model"), fmt::format("required by plant.model = \"{}\"", model.name)};
  // A key only another arm model reads (plant.true.mass_scale for two_link) is a mistake.
  for (const auto& other : models::builtin_plant_models()) {
    if (&other == &model || !other.arm) continue;
    for (const auto& p : other.params) {
      const bool mine = std::any_of(model.params.begin(), model.params.end(), [&](const auto& q) { return q.key == p.key; });
      if (const toml::node* n = find(p.key); n && !mine)
        fail_at(where(n), p.key, fmt::format("not used by plant.model = \"{}\" (a key of plant.model = \"{}\")", model.name, other.name));
    }
  }
  models::ParamValues v;
  // A model read from a file: its file keys first, then the file says n and the defaults.
  std::optional<models::PlantFile> file;
  const models::ParamSpec* file_key = nullptr;
  if (model.load) {
    for (const auto& p : model.params)
      if (p.type == models::ParamSpec::Type::Text) {
        read_param(p, need_model, v);
        if (p.file_path && !file_key) file_key = &p;
      }
    try {
      file = model.load(v);
    } catch (const std::invalid_argument& e) {
      // A message that names a key of the model ("(plant.tip_link)") is placed at that key.
      std::string key = file_key ? file_key->key : "plant.model";
      const std::string m = e.what();
      for (const auto& p : model.params)
        if (m.find("(" + p.key + ")") != std::string::npos && find(p.key)) key = p.key;
      fail_at(where(find(key)), key, m);
    }
    file_defaults_ = file->defaults;
  }
  const int declared = file ? file->joints : model.joints;
  const long joints = integer("plant.joints", declared ? declared : 2, 1, models::kMaxJoints);
  if (declared && joints != declared)
    fail(find("plant.joints"), "plant.joints",
         file ? fmt::format("{} for this URDF chain ({} movable joints)", declared, declared)
              : fmt::format("{} for plant.model = \"{}\"", declared, model.name),
         fmt::format("{}", joints));
  n_ = static_cast<int>(joints);
  const Why no_default{find("plant.joints"), fmt::format("required: no default for plant.joints = {}", n_)};

  {
    std::vector<const models::ParamSpec*> specs = models::params_once({&model.params});
    if (model.load)  // its file keys are read already
      std::erase_if(specs, [](const models::ParamSpec* p) { return p->type == models::ParamSpec::Type::Text; });
    read_params(specs, no_default, need_model, v);
    try {
      model.arm(v, n_, sc.plant);
    } catch (const std::invalid_argument& e) {
      // "KEY: what" names the key; anything else is the file's.
      const std::string m = e.what();
      const std::string key = m.substr(0, m.find(": "));
      if (m.rfind("plant.", 0) == 0 && m.find(": ") != std::string::npos)
        fail_at(where(find(key)), key, m.substr(key.size() + 2));
      fail_at(where(find(file_key ? file_key->key : "plant.model")), file_key ? file_key->key : "plant.model", m);
    }
  }
  // --- reference (MODEL.md §2) and disturbance (MODEL.md §1, eq 47) ---------------------
  sc.reference.info = static_cast<const models::ReferenceInfo*>(read_family(models::reference_family(), no_default, sc.reference.params));
  sc.disturbance.info =
      static_cast<const models::DisturbanceInfo*>(read_family(models::disturbance_family(), no_default, sc.disturbance.params));

  // --- controller (MODEL.md §4-9, Table 1): the registry's declarations ----------------
  {
    const std::vector<std::string> kinds = controller_kinds();
    const std::string kind = kinds[choice("controller.kind", "cffop_fnitsmc", kinds)];
    // Kept in the resolved scenario only when it matters (a plugin) or was given.
    if (kind == "plugin" || find("controller.plugin")) str("controller.plugin", "");
    sc.controller.info = kind == "plugin" ? plugin_ : models::find_builtin_controller(kind);
    std::vector<const models::ParamSpec*> specs = models::builtin_controller_params();
    if (plugin_) {
      // The resolved scenario records the library it ran, wherever it is read again.
      put("controller.plugin", plugin_->plugin);
      for (const auto& s : plugin_->params) specs.push_back(&s);
    }
    // Another controller's key without a default for this n (a two-joint default) is read
    // only when given: a 3-joint scenario does not need the network gains of a controller
    // it does not run.
    const auto& own = sc.controller.info ? sc.controller.info->params : std::vector<models::ParamSpec>{};
    std::vector<const models::ParamSpec*> read;
    for (const models::ParamSpec* p : specs) {
      const bool mine = std::any_of(own.begin(), own.end(), [&](const models::ParamSpec& q) { return q.key == p->key; });
      const bool no_default_here = p->def_kind == models::ParamSpec::Default::Required ||
                                   (p->def_kind == models::ParamSpec::Default::TwoJoint && n_ != 2);
      if (mine || !no_default_here || find(p->key)) read.push_back(p);
    }
    // A key without a default is required whatever plant.joints is (a plugin's).
    read_params(read, no_default, Why{find("controller.kind"), "required by controller.kind = \"plugin\" (no default)"},
                sc.controller.params);
  }
}

void Loader::read_solver(Scenario& sc) {
  // --- solver (SOLVER.md) ----------------------------------------------------------------
  {
    auto& S = sc.solver;
    const solver::Options d;
    {
      const std::vector<std::string> modes = {"continuous", "sampled", "rk4", "euler"};
      const std::string m = modes[choice("solver.mode", "continuous", modes)];
      if (!solver::parse_mode(m, &S.mode))
        fail(find("solver.mode"), "solver.mode", "a mode known to the solver", quote(m));
      const std::vector<std::string> methods = method_names();
      const std::string me = methods[choice("solver.method", "bdf", methods)];
      if (!solver::parse_method(me, &S.method))
        fail(find("solver.method"), "solver.method", "a method known to the solver", quote(me));
      const std::string hm = methods[choice("solver.hold_method", "dp45", methods)];
      if (!solver::parse_method(hm, &S.hold_method))
        fail(find("solver.hold_method"), "solver.hold_method", "a method known to the solver", quote(hm));
      const std::vector<std::string> solvers = linear_solver_names();
      const std::string ls = solvers[choice("solver.linear_solver", "auto", solvers)];
      if (!solver::parse_linear_solver(ls, &S.linear_solver))
        fail(find("solver.linear_solver"), "solver.linear_solver", "a linear solver known to the solver", quote(ls));
    }
    S.rtol = number("solver.rtol", d.rtol, gt(0));
    S.atol = number("solver.atol", d.atol, gt(0));
    S.t_final = number("solver.t_final", d.t_final, ge(1e-9));
    const double rate = number("solver.output_rate", d.output_dt > 0 ? 1.0 / d.output_dt : 0.0, ge(0));
    S.output_dt = rate > 0 ? 1.0 / rate : 0.0;
    if (rate * S.t_final > 1e8)
      fail(find("solver.output_rate"), "solver.output_rate",
           fmt::format("a rate giving at most 1e8 output rows over t_final = {} s", num_text(S.t_final)),
           num_text(rate));
    S.step = number("solver.step", d.step, gt(0));
    if (S.mode != solver::Mode::Continuous && S.t_final / S.step > 1e9)
      fail(find("solver.step"), "solver.step",
           fmt::format("a step giving at most 1e9 steps over t_final = {} s", num_text(S.t_final)),
           num_text(S.step));
    S.max_step = number("solver.max_step", d.max_step, ge(0));
    S.max_steps = integer("solver.max_steps", d.max_steps, 1, LONG_MAX);
    S.max_events = integer("solver.max_events", d.max_events, 1, LONG_MAX);
    S.zeno_events = static_cast<int>(integer("solver.zeno_events", d.zeno_events, 2, INT_MAX));
    S.zeno_window = number("solver.zeno_window", d.zeno_window, gt(0));
    S.max_rhs_evals = integer("solver.max_rhs_evals", d.max_rhs_evals, 0, LONG_MAX);
    S.max_wall_seconds = number("solver.max_wall_seconds", d.max_wall_seconds, ge(0));
    sc.diverge_e1 = number("solver.diverge_e1", 0.0, ge(0));
    sc.power_zero_events = boolean("solver.power_zero_events", false);
    sc.arrival = boolean("solver.arrival", true);
    sc.arrival_level = number("solver.arrival_level", 0.0, ge(0));
    std::string err;
    if (!S.IsValid(&err)) throw InputError(fmt::format("{}: solver: invalid options: {}", path_, one_line(err)));
  }
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return std::string(s.substr(b, e - b + 1));
}

// Apply one "--set dotted.key=value" to the parsed tree. Returns the source tag of its nodes.
std::string apply_override(toml::table& root, const std::string& ov, const Loader& where) {
  const auto eq = ov.find('=');
  if (eq == std::string::npos)
    throw InputError(fmt::format("--set {}: expected dotted.key=value with the value in TOML syntax (got no '=')", one_line(ov)));
  const std::string key = trim(std::string_view(ov).substr(0, eq));
  const std::string value = trim(std::string_view(ov).substr(eq + 1));
  const std::string tag = std::string(kSetPrefix) + key;
  if (key.empty())
    throw InputError(fmt::format("--set {}: expected dotted.key=value with the value in TOML syntax (got an empty key)", one_line(ov)));
  if (is_table(key))
    throw InputError(fmt::format("--set {}: expected a key, not a table (set its keys one at a time, e.g. {})", key,
                                 *std::find_if(leaf_keys().begin(), leaf_keys().end(), [&](const std::string& k) {
                                   return k.rfind(key + ".", 0) == 0;
                                 })));
  // controller.NAME.KEY may be a plugin's key: the loader checks it once the plugin is loaded.
  const std::size_t d2 = key.find('.', 11);
  const bool plugin_key = key.rfind("controller.", 0) == 0 && d2 != std::string::npos && !is_table(key.substr(0, d2)) &&
                          !is_leaf(key.substr(0, d2));
  if (!is_leaf(key) && !plugin_key) {
    const std::string s = suggestion(key, leaf_keys());
    throw InputError(fmt::format("--set {}: unknown key ({})", one_line(key),
                                 s.empty() ? "no similar key; see docs/scenario_keys.md" : s));
  }
  if (value.empty()) throw InputError(fmt::format("{}: expected a value in TOML syntax after '=' (got nothing)", tag));
  toml::table parsed;
  try {
    parsed = toml::parse(std::string_view("v = " + value), std::string_view(tag));
  } catch (const toml::parse_error& e) {
    // A bare word is a string without its quotes, which the shell took away or which were never
    // written: say how to write it.
    const bool word = std::isalpha(static_cast<unsigned char>(value.front())) &&
                      value.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-.") == std::string::npos;
    if (word)
      throw InputError(fmt::format("{}: {} is not a TOML value: a string needs its quotes, which the shell removes unless the "
                                   "whole argument is quoted: --set '{}=\"{}\"'", tag, quote(value), key, value));
    throw InputError(fmt::format("{}: expected a value in TOML syntax, e.g. 1.5, [1, 2] or \"text\" (got {}: {})", tag,
                                 quote(value), one_line(e.description())));
  }
  if (parsed.size() != 1 || !parsed.contains("v"))
    throw InputError(fmt::format("{}: expected a single TOML value (got {})", tag, quote(value)));

  // Walk to the parent table, creating missing tables.
  toml::table* t = &root;
  std::string path;
  std::size_t start = 0;
  for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
    const std::string part = key.substr(start, dot - start);
    path += (path.empty() ? "" : ".") + part;
    toml::node* child = t->get(part);
    if (!child) child = &t->insert(part, toml::table{}).first->second;
    if (!child->is_table()) where.fail(child, path, "a table", describe(*child));
    t = child->as_table();
    start = dot + 1;
  }
  t->insert_or_assign(key.substr(start), std::move(*parsed.get("v")));  // keeps its source tag
  return tag;
}

}  // namespace

namespace {
Scenario parse_text(const std::string& text, const std::string& path,
                    const std::vector<std::string>& overrides, bool from_file) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(path));
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, b.line, b.column, one_line(e.description())));
  }
  // A file without a single key is a failed write or the wrong path far more often than a
  // request for every default; an empty text (parse_scenario) does mean the defaults.
  if (from_file && root.empty())
    throw InputError(fmt::format("{}: expected a scenario with at least one key, e.g. [scenario] name = \"...\" "
                                 "(got {})", one_line(path), text.find_first_not_of(" \t\r\n") == std::string::npos
                                                                  ? "an empty file" : "only comments"));
  std::set<std::string> tags;
  for (const auto& ov : overrides) {
    const Loader where(root, path, tags);
    tags.insert(apply_override(root, ov, where));
  }
  Loader loader(root, path, tags);
  return loader.run();
}
}  // namespace

Scenario parse_scenario(const std::string& text, const std::string& path,
                        const std::vector<std::string>& overrides) {
  return parse_text(text, path, overrides, false);
}

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  const std::string shown = one_line(path);
  if (std::filesystem::is_directory(path, ec))
    throw InputError(fmt::format("{}: cannot read scenario file ({})", shown, std::strerror(EISDIR)));
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(fmt::format("{}: cannot read scenario file (not a regular file)", shown));
  constexpr std::uintmax_t kMaxBytes = 16u << 20;
  const auto bytes = std::filesystem::file_size(path, ec);
  if (!ec && bytes > kMaxBytes)
    throw InputError(fmt::format("{}: cannot read scenario file (larger than 16 MiB)", shown));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot read scenario file ({})", shown, std::strerror(errno)));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: cannot read scenario file ({})", shown, std::strerror(errno)));
  return parse_text(ss.str(), path, overrides, true);
}

std::string suggest_key(std::string_view unknown, const std::vector<std::string>& candidates) {
  return suggestion(unknown, candidates);
}

std::vector<KeyDoc> schema_rows() { return schema(); }

std::vector<std::pair<std::string, std::string>> schema_keys() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& r : schema()) {
    std::string doc = fmt::format("{} ({}; default {}", r.meaning, r.type, r.def);
    if (!r.range.empty()) doc += fmt::format("; {}", r.range);
    doc += ")";
    if (std::string_view(r.section) != "-") doc += fmt::format(" [{}]", r.section);
    out.emplace_back(r.key, doc);
  }
  return out;
}

}  // namespace settle::data
