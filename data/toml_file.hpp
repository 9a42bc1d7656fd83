// settle/data: the files beside a scenario that vary it (a tuning file, a campaign file).
//
// TomlReader reads one TOML document with locations, so that every error is one line
// "FILE:LINE: KEY: what was expected" (InputError, exit 2). KeyRef names one numeric key of a
// scenario, whole or one component, and key_overrides() turns values for such keys into the
// `--set` overrides a scenario loads with.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "data/scenario.hpp"

namespace settle::data {

// Reads one TOML document with locations: every error names FILE:LINE and the dotted key
// (InputError).
class TomlReader {
 public:
  explicit TomlReader(std::string path) : path_(std::move(path)) {}

  std::string at(const toml::node* n) const {
    if (n && n->source().begin.line > 0) return fmt::format("{}:{}", path_, n->source().begin.line);
    return path_;
  }
  [[noreturn]] void fail(const toml::node* n, const std::string& key, const std::string& what) const {
    throw InputError(fmt::format("{}: {}: {}", at(n), key, what));
  }

  // Unknown keys of a table, with the nearest allowed one.
  void only(const toml::table& t, const std::string& prefix, const std::vector<std::string>& allowed) const {
    for (const auto& [k, v] : t) {
      const std::string key(k.str());
      bool ok = false;
      for (const auto& a : allowed) ok = ok || a == key;
      if (ok) continue;
      std::vector<std::string> full;
      for (const auto& a : allowed) full.push_back(prefix + a);
      const std::string hint = data::suggest_key(prefix + key, full);
      fail(&v, prefix + key, "unknown key" + (hint.empty() ? "" : " (" + hint + ")"));
    }
  }

  const toml::table* table(const toml::table& t, const std::string& k, const std::string& key) const {
    const toml::node* n = t.get(k);
    if (!n) return nullptr;
    if (!n->is_table()) fail(n, key, "expected a table");
    return n->as_table();
  }

  std::string str(const toml::table& t, const std::string& k, const std::string& key,
                  const std::string& def, bool required = false) const {
    const toml::node* n = t.get(k);
    if (!n) {
      if (required) fail(&t, key, "missing (required)");
      return def;
    }
    if (!n->is_string()) fail(n, key, "expected a string");
    return n->as_string()->get();
  }

  double num(const toml::table& t, const std::string& k, const std::string& key, double def,
             bool required, double lo, bool lo_open, double hi = INFINITY, const std::string& range = "") const {
    const toml::node* n = t.get(k);
    if (!n) {
      if (required) fail(&t, key, "missing (required)");
      return def;
    }
    double v = 0;
    if (n->is_integer()) v = static_cast<double>(n->as_integer()->get());
    else if (n->is_floating_point()) v = n->as_floating_point()->get();
    else fail(n, key, "expected a number");
    if (!std::isfinite(v)) fail(n, key, fmt::format("expected a finite number (got {})", v));
    if (lo_open ? !(v > lo) : !(v >= lo)) fail(n, key, fmt::format("expected {} (got {:g})", range, v));
    if (!(v <= hi)) fail(n, key, fmt::format("expected {} (got {:g})", range, v));
    return v;
  }

  long integer(const toml::table& t, const std::string& k, const std::string& key, long def, long lo,
               long hi) const {
    const toml::node* n = t.get(k);
    if (!n) return def;
    if (!n->is_integer()) fail(n, key, "expected an integer");
    const long v = static_cast<long>(n->as_integer()->get());
    if (v < lo || v > hi) fail(n, key, fmt::format("expected an integer in {}..{} (got {})", lo, hi, v));
    return v;
  }

  bool boolean(const toml::table& t, const std::string& k, const std::string& key, bool def) const {
    const toml::node* n = t.get(k);
    if (!n) return def;
    if (!n->is_boolean()) fail(n, key, "expected true or false");
    return n->as_boolean()->get();
  }

  std::vector<std::string> strings(const toml::table& t, const std::string& k, const std::string& key) const {
    std::vector<std::string> out;
    const toml::node* n = t.get(k);
    if (!n) return out;
    if (!n->is_array()) fail(n, key, "expected an array of strings \"key=value\"");
    for (const auto& e : *n->as_array()) {
      if (!e.is_string()) fail(&e, key, "expected an array of strings \"key=value\"");
      out.push_back(e.as_string()->get());
    }
    if (const std::string k = repeated_key(out); !k.empty())
      fail(n, key, fmt::format("\"{}\" is set twice in this list: one of the two would have no effect; give it once", k));
    return out;
  }

  // A number or an array of numbers; its length in *len (0 for a scalar).
  std::vector<double> numbers(const toml::node& n, const std::string& key, std::size_t* len) const {
    std::vector<double> out;
    auto one = [&](const toml::node& e) {
      if (e.is_integer()) return static_cast<double>(e.as_integer()->get());
      if (e.is_floating_point() && std::isfinite(e.as_floating_point()->get())) return e.as_floating_point()->get();
      fail(&e, key, "expected a finite number or an array of them");
    };
    if (n.is_array()) {
      for (const auto& e : *n.as_array()) out.push_back(one(e));
      *len = out.size();
    } else {
      out.push_back(one(n));
      *len = 0;
    }
    return out;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// A TOML document as text, every float in the shortest form that reads back to the same double
// (0.2, not 0.20000000000000001, which is how toml++ 3.3 built without float charconv prints
// them), tables and arrays of tables as toml++ lays them out. It parses back to an equal table.
std::string toml_text(const toml::table& t);

// The text of a file and its TOML document; InputError "PATH: cannot read the NOUN file (why)"
// or "PATH:LINE:COL: TOML syntax error: ..." when it cannot be read or parsed.
toml::table read_toml_file(const std::string& path, const std::string& noun, std::string* text);

// The resolved value of a scenario key in a loaded scenario: a number or a vector of them.
// Empty when the key is not numeric; *found says whether the key is there at all.
std::vector<double> resolved_numbers(const Scenario& sc, const std::string& key, bool* found);
bool is_vector_key(const Scenario& sc, const std::string& key);

// One numeric scenario key: a scalar, a vector as a whole (every component one value), or one
// component of a vector.
struct KeyRef {
  std::string key;        // e.g. "controller.a3", or a field of an array of tables, "disturbance.terms[0].amplitude"
  int component = -1;     // 0-based component of a vector key; -1: the scalar, or the whole vector
  int width = 1;          // the key's number of components (1 for a scalar)
  std::string name() const;  // "controller.a3" or "controller.a3[2]" (1-based)
};
// The overrides "key=value" or "key=[v1,v2,...]" that give each ref its value x[i] on top of
// `base` (the other components of a vector keep the base's), one per key, in the order of first
// appearance; numbers with 17 significant digits, so that they round-trip exactly. The fields
// of an array of tables (a 0-based index, as toml++'s paths) make one override of the whole
// array, the other entries as the base has them.
std::vector<std::string> key_overrides(const Scenario& base, const std::vector<KeyRef>& refs,
                                       const std::vector<double>& x);

// The one canonical element a numeric key path names in `base`, so that two spellings of the
// same element compare equal: "plant.q0[1]" (a component of a vector, 0-based as toml++'s
// paths) is {"plant.q0", component 1}, the same as "plant.q0" with component 1 (0-based here);
// a scalar or a whole vector keeps component -1, and a field of an array of tables keeps its
// index in the key ("disturbance.terms[0].amplitude"). width: the vector's length (1 for a
// scalar). InputError "KEY: WHY" when the key is not a numeric key of `base`, or names a
// component twice or out of range (the caller adds the file and line).
KeyRef canonical_ref(const Scenario& base, const std::string& key, int component);
// Whether two canonical refs set overlapping elements: the same element, or a whole vector
// and any of its components.
bool overlaps(const KeyRef& a, const KeyRef& b);
// The key of an override "key=value" (trimmed), "" when it has no '='.
std::string override_key(const std::string& override_text);
// A file's input, parameter or the like (`ref`, canonical) is declared once: fail at `at`,
// key `what`, when it overlaps one declared before it (`seen`), or when it is a whole key that
// an override of the file's `sets` also gives, which would then have no effect (an override of
// a vector under one of its components is the base of the other components, and is kept).
// `noun` names what is declared ("an input", "tuned").
void refuse_twice(const TomlReader& r, const toml::node* at, const std::string& what, const KeyRef& ref,
                  const std::vector<KeyRef>& seen, const std::vector<std::string>& sets, const std::string& noun);

}  // namespace settle::data
