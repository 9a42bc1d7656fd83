// settle/models: the component registry (registry.hpp).
#include "models/registry.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace settle::models {

#define SETTLE_CONTROLLER(id) ControllerInfo id##_controller();
#include "models/controllers/list.hpp"
#undef SETTLE_CONTROLLER

namespace {

std::string num(double v) {
  if (v == static_cast<double>(static_cast<long long>(v)) && std::abs(v) < 1e15) return fmt::format("{}", static_cast<long long>(v));
  return fmt::format("{}", v);
}

std::string list(const std::vector<double>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + num(v[i]);
  return "[" + out + "]";
}

const char* type_word(ParamSpec::Type t) {
  switch (t) {
    case ParamSpec::Type::Number: return "a number";
    case ParamSpec::Type::Integer: return "an integer";
    case ParamSpec::Type::Vector: return "a vector";
    case ParamSpec::Type::Choice: return "a choice";
    case ParamSpec::Type::Records: return "an array of tables";
    case ParamSpec::Type::Text: return "a string";
  }
  return "?";
}

ParamSpec base(std::string key, ParamSpec::Type t, Bound b, std::string doc, std::string source) {
  ParamSpec s;
  s.key = std::move(key);
  s.type = t;
  s.bound = std::move(b);
  s.doc = std::move(doc);
  s.source = std::move(source);
  return s;
}

}  // namespace

Bound any_finite() { return {}; }
Bound greater(double a) {
  Bound b;
  b.lo = a;
  b.lo_open = true;
  b.text = fmt::format("> {}", a);
  return b;
}
Bound at_least(double a) {
  Bound b;
  b.lo = a;
  b.text = fmt::format(">= {}", a);
  return b;
}
Bound open_interval(double a, double c) {
  Bound b;
  b.lo = a;
  b.hi = c;
  b.lo_open = b.hi_open = true;
  b.text = fmt::format("in ({}, {})", a, c);
  return b;
}
Bound greater_than_key(std::string key) {
  Bound b;
  b.above_key = std::move(key);
  return b;
}

std::string ParamSpec::type_name() const {
  switch (type) {
    case Type::Number: return "double";
    case Type::Integer: return "int";
    case Type::Choice: return "string";
    case Type::Vector: return length > 0 ? fmt::format("array[{}]", length) : "array[n]";
    case Type::Records: return "array of tables";
    case Type::Text: return "string";
  }
  return "?";
}

std::string ParamSpec::default_text() const {
  if (!def_text.empty()) return def_text;
  switch (def_kind) {
    case Default::Required: return "none; required";
    case Default::FromModel: return "from the model's file";
    case Default::RepeatKey: return def_key + " × ones";
    case Default::Scaled:
      return def.at(0) == def.at(1) ? def_key : fmt::format("{} × {}", num(def.at(0) / def.at(1)), def_key);
    case Default::Repeat: return list({def.at(0), def.at(0)});
    case Default::TwoJoint: return list(def) + "; required if n != 2";
    case Default::Value:
      if (type == Type::Choice) return "\"" + def_choice + "\"";
      if (type == Type::Vector) return list(def);
      return num(def.at(0));
  }
  return "?";
}

std::string ParamSpec::range_doc() const {
  if (!range_text.empty()) return range_text;
  if (type == Type::Choice) {
    std::string out;
    for (std::size_t i = 0; i < choices.size(); ++i) out += (i ? ", \"" : "\"") + choices[i] + "\"";
    return out;
  }
  if (type == Type::Records) return "";
  if (type == Type::Text) return file_path ? "a file, relative to the scenario" : "";
  if (type == Type::Integer && joint_index) return "1..n (1-based)";
  if (type == Type::Integer) return fmt::format("{}..{}", num(bound.lo), num(bound.hi));
  std::string t = bound.text;
  if (!bound.above_key.empty()) t += (t.empty() ? "> " : ", > ") + bound.above_key;
  if (type == Type::Vector && !t.empty()) return "each " + t;
  return t.empty() ? "finite" : t;
}

ParamSpec number(std::string key, double def, Bound b, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Number, std::move(b), std::move(doc), std::move(source));
  s.def = {def};
  return s;
}
ParamSpec integer(std::string key, long def, long lo, long hi, std::string doc, std::string source) {
  Bound b;
  b.lo = static_cast<double>(lo);
  b.hi = static_cast<double>(hi);
  ParamSpec s = base(std::move(key), ParamSpec::Type::Integer, b, std::move(doc), std::move(source));
  s.def = {static_cast<double>(def)};
  return s;
}
ParamSpec per_joint(std::string key, double def, Bound b, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Vector, std::move(b), std::move(doc), std::move(source));
  s.def_kind = ParamSpec::Default::Repeat;
  s.def = {def};
  return s;
}
ParamSpec two_joint(std::string key, double a, double c, Bound bound, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Vector, std::move(bound), std::move(doc), std::move(source));
  s.def_kind = ParamSpec::Default::TwoJoint;
  s.def = {a, c};
  return s;
}
ParamSpec fixed(std::string key, std::vector<double> def, Bound b, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Vector, std::move(b), std::move(doc), std::move(source));
  s.length = static_cast<int>(def.size());
  s.def = std::move(def);
  return s;
}
ParamSpec choice(std::string key, std::string def, std::vector<std::string> options, std::string doc,
                 std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Choice, {}, std::move(doc), std::move(source));
  s.def_choice = std::move(def);
  s.choices = std::move(options);
  return s;
}

ParamSpec text(std::string key, std::string def, bool path, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Text, {}, std::move(doc), std::move(source));
  s.def_choice = std::move(def);
  s.file_path = path;
  if (s.def_choice.empty()) s.required();
  else s.def_text = "\"" + s.def_choice + "\"";
  return s;
}
ParamSpec from_model(std::string key, Bound b, std::string def_text, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Vector, std::move(b), std::move(doc), std::move(source));
  s.def_kind = ParamSpec::Default::FromModel;
  s.def_text = std::move(def_text);
  return s;
}
ParamSpec joint_number(std::string key, std::string doc, std::string source) {
  ParamSpec s = integer(std::move(key), 1, 1, kMaxJoints, std::move(doc), std::move(source));
  s.joint_index = true;
  s.required();
  s.def_text = "none; required";
  return s;
}
ParamSpec records(std::string key, std::vector<ParamSpec> fields, std::string doc, std::string source) {
  ParamSpec s = base(std::move(key), ParamSpec::Type::Records, {}, std::move(doc), std::move(source));
  s.def_kind = ParamSpec::Default::Required;
  s.fields = std::move(fields);
  return s;
}

// --- ParamValues -------------------------------------------------------------------------
const ParamValues::Value& ParamValues::get(std::string_view key, ParamSpec::Type t) const {
  const auto it = values_.find(key);
  if (it == values_.end()) throw std::logic_error(fmt::format("parameter {} was not declared", key));
  if (it->second.type != t)
    throw std::logic_error(fmt::format("parameter {} is {}, read as {}", key, type_word(it->second.type), type_word(t)));
  return it->second;
}
double ParamValues::number(std::string_view key) const { return get(key, ParamSpec::Type::Number).x; }
long ParamValues::integer(std::string_view key) const { return get(key, ParamSpec::Type::Integer).i; }
const VecN& ParamValues::vec(std::string_view key) const { return get(key, ParamSpec::Type::Vector).v; }
const std::string& ParamValues::choice(std::string_view key) const { return get(key, ParamSpec::Type::Choice).s; }
const std::vector<ParamValues>& ParamValues::records(std::string_view key) const {
  return get(key, ParamSpec::Type::Records).r;
}
const std::string& ParamValues::text(std::string_view key) const { return get(key, ParamSpec::Type::Text).s; }
void ParamValues::set_text(std::string key, std::string v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Text;
  x.s = std::move(v);
}
void ParamValues::set_records(std::string key, std::vector<ParamValues> v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Records;
  x.r = std::move(v);
}
void ParamValues::set_number(std::string key, double v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Number;
  x.x = v;
}
void ParamValues::set_integer(std::string key, long v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Integer;
  x.i = v;
}
void ParamValues::set_vec(std::string key, VecN v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Vector;
  x.v = std::move(v);
}
void ParamValues::set_choice(std::string key, std::string v) {
  Value& x = values_[std::move(key)];
  x.type = ParamSpec::Type::Choice;
  x.s = std::move(v);
}

// --- the registry ------------------------------------------------------------------------
std::vector<std::string> ControllerInfo::tunable_keys() const {
  std::vector<std::string> k;
  for (const auto& p : params)
    if (p.tunable) k.push_back(p.key);
  return k;
}

const std::vector<ControllerInfo>& builtin_controllers() {
  static const std::vector<ControllerInfo> all = {
#define SETTLE_CONTROLLER(id) id##_controller(),
#include "models/controllers/list.hpp"
#undef SETTLE_CONTROLLER
  };
  return all;
}

const ControllerInfo* find_builtin_controller(std::string_view name) {
  for (const auto& c : builtin_controllers())
    if (c.name == name) return &c;
  return nullptr;
}

std::vector<const ParamSpec*> params_once(const std::vector<const std::vector<ParamSpec>*>& lists) {
  std::vector<const ParamSpec*> out;
  for (const auto* list : lists)
    for (const auto& p : *list)
      if (std::none_of(out.begin(), out.end(), [&](const ParamSpec* q) { return q->key == p.key; })) out.push_back(&p);
  return out;
}

std::vector<const ParamSpec*> builtin_controller_params() {
  std::vector<const std::vector<ParamSpec>*> lists;
  for (const auto& c : builtin_controllers()) lists.push_back(&c.params);
  return params_once(lists);
}

void check_plugin_declaration(const ControllerInfo& info) {
  auto plain = [](const std::string& t, bool dots) {
    return !t.empty() && std::all_of(t.begin(), t.end(), [&](char c) {
      return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || (dots && c == '.');
    });
  };
  const bool name_ok = info.name.size() <= 64 && plain(info.name, false) &&
                       std::none_of(info.name.begin(), info.name.end(), [](char c) { return c >= 'A' && c <= 'Z'; });
  if (!name_ok) throw std::invalid_argument("its name is not 1 to 64 of a-z, 0-9 and _");
  if (find_builtin_controller(info.name) || info.name == "plugin" || info.name == "kind")
    throw std::invalid_argument(fmt::format("its name \"{}\" is a built-in controller.kind or key", info.name));
  const std::string prefix = "controller." + info.name + ".";
  for (const ParamSpec* b : builtin_controller_params())
    if (b->key.rfind(prefix, 0) == 0 || b->key == "controller." + info.name)
      throw std::invalid_argument(fmt::format("its name \"{}\" is a built-in table or key of [controller]", info.name));
  if (!info.make) throw std::invalid_argument("it declares no factory (ControllerInfo::make)");
  std::vector<const ParamSpec*> seen;
  auto earlier = [&](const std::string& key) -> const ParamSpec* {
    for (const ParamSpec* q : seen)
      if (q->key == key) return q;
    return nullptr;
  };
  using T = ParamSpec::Type;
  using D = ParamSpec::Default;
  for (const auto& p : info.params) {
    if (p.key.rfind(prefix, 0) != 0 || p.key.size() == prefix.size() || p.key.size() > 128 || !plain(p.key, true) ||
        p.key.back() == '.' || p.key.find("..") != std::string::npos)
      throw std::invalid_argument(fmt::format("a parameter key is not a dotted key of a-z, A-Z, 0-9 and _ under {}", prefix));
    const std::string& k = p.key;
    if (earlier(k)) throw std::invalid_argument(fmt::format("its parameter {} is declared twice", k));
    if (p.doc.empty()) throw std::invalid_argument(fmt::format("its parameter {} has no doc line", k));
    if (p.type == T::Records || p.type == T::Text || p.joint_index || !p.fields.empty() || p.def_kind == D::FromModel)
      throw std::invalid_argument(
          fmt::format("its parameter {} is an array of tables, a string, a joint number or a plant file's default, which controllers cannot declare", k));
    const std::size_t want = p.type == T::Vector ? (p.def_kind == D::TwoJoint ? 2 : p.def_kind == D::Value ? p.def.size() : 1) : 1;
    if (p.def_kind != D::Required && p.def_kind != D::RepeatKey && p.type != T::Choice && p.def.size() != want)
      throw std::invalid_argument(fmt::format("its parameter {} has {} default values, not {}", k, p.def.size(), want));
    for (double v : p.def)
      if (!std::isfinite(v)) throw std::invalid_argument(fmt::format("its parameter {} has a non-finite default", k));
    if (p.type == T::Vector) {
      if (p.length < 0 || p.length > kMaxJoints)
        throw std::invalid_argument(fmt::format("its parameter {} has length {}, not 0 (per joint) to {}", k, p.length, kMaxJoints));
      if (p.def_kind == D::Value && static_cast<int>(p.def.size()) != p.length)
        throw std::invalid_argument(fmt::format("its parameter {} has a fixed default of {} values and length {}", k, p.def.size(), p.length));
      if (p.length > 0 && p.def_kind != D::Value && p.def_kind != D::Required)
        throw std::invalid_argument(fmt::format("its parameter {} of fixed length needs a fixed default or none", k));
    } else if (p.def_kind != D::Value && p.def_kind != D::Required) {
      throw std::invalid_argument(fmt::format("its parameter {} is a scalar with a per-joint default", k));
    }
    if (p.type == T::Integer && !(std::isfinite(p.bound.lo) && std::isfinite(p.bound.hi) && p.bound.lo <= p.bound.hi &&
                                  std::abs(p.bound.lo) < 1e15 && std::abs(p.bound.hi) < 1e15))
      throw std::invalid_argument(fmt::format("its integer parameter {} needs finite bounds lo <= hi", k));
    if (p.type == T::Choice) {
      if (p.choices.empty() || std::find(p.choices.begin(), p.choices.end(), p.def_choice) == p.choices.end())
        throw std::invalid_argument(fmt::format("its parameter {} defaults to a value that is not one of its choices", k));
    }
    if (p.def_kind == D::RepeatKey) {
      const ParamSpec* q = earlier(p.def_key);
      if (!q || q->type != T::Number)
        throw std::invalid_argument(fmt::format("its parameter {} repeats {}, which is not a number declared before it", k, p.def_key));
    }
    if (!p.bound.above_key.empty()) {
      const ParamSpec* q = nullptr;
      for (const auto& r : info.params)
        if (r.key == p.bound.above_key) q = &r;
      if (p.type != T::Number || !q || q->type != T::Number)
        throw std::invalid_argument(fmt::format("its parameter {} is bounded by {}, which is not a number it declares", k, p.bound.above_key));
    }
    seen.push_back(&p);
  }
}

// --- the other families ------------------------------------------------------------------
const ComponentInfo* Family::find(std::string_view name) const {
  for (const ComponentInfo* e : entries)
    if (e->name == name) return e;
  return nullptr;
}

std::vector<std::string> Family::names() const {
  std::vector<std::string> n;
  for (const ComponentInfo* e : entries) n.push_back(e->name);
  return n;
}

std::string Family::choices_text() const {
  std::string t;
  for (const ComponentInfo* e : entries) {
    t += (t.empty() ? "\"" : ", \"") + e->name + "\"";
    if (show_joints && e->joints) t += fmt::format(" (n = {})", e->joints);
  }
  return t;
}

std::vector<const ParamSpec*> Family::params() const {
  std::vector<const std::vector<ParamSpec>*> lists;
  for (const ComponentInfo* e : entries) lists.push_back(&e->params);
  return params_once(lists);
}

std::unique_ptr<Controller> ControllerConfig::make(int joints, const LoopOptions& opts) const {
  if (!info) throw std::logic_error("no controller chosen");
  return info->make(params, joints, opts);
}

const Capabilities& ControllerConfig::caps() const {
  static const Capabilities none;
  return info ? info->caps : none;
}

}  // namespace settle::models
