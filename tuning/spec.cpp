// settle/tuning: the tuning-file loader (spec.hpp; every key in docs/tuning.md).
#include "tuning/spec.hpp"

#include <fmt/core.h>

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "verify/verify.hpp"

namespace settle::tuning {

using data::InputError;
using data::resolved_numbers;
using data::is_vector_key;
using Reader = data::TomlReader;

std::string Part::name() const { return joint < 0 ? metric : fmt::format("{}[{}]", metric, joint + 1); }

std::string Constraint::name() const {
  switch (kind) {
    case Kind::PeakError: return fmt::format("peak |e1| after {:g} s <= {:g}", after, max);
    case Kind::SettlingTime: return fmt::format("settling time into |e1| <= {:g} <= {:g} s", band, max);
    case Kind::SaturatedFraction: return fmt::format("saturated fraction <= {:g}", max);
    case Kind::Part: return fmt::format("{} / start <= {:g} ({})", part, max, every ? "every case" : "mean over cases");
    case Kind::Greater:
      return fmt::format("{} > {}{}", lhs, rhs_is_key ? rhs : fmt::format("{:g}", rhs_value),
                         margin != 0 ? fmt::format(" + {:g}", margin) : "");
  }
  return "";
}

namespace {

struct AlgorithmName {
  Algorithm a;
  const char* name;
};
constexpr AlgorithmName kAlgorithms[] = {
    {Algorithm::LnBobyqa, "LN_BOBYQA"},   {Algorithm::LnSbplx, "LN_SBPLX"},
    {Algorithm::LnCobyla, "LN_COBYLA"},   {Algorithm::GnIsres, "GN_ISRES"},
    {Algorithm::GnCrs2Lm, "GN_CRS2_LM"},  {Algorithm::GnDirectL, "GN_DIRECT_L"},
    {Algorithm::CeresLm, "ceres_lm"},     {Algorithm::CeresDogleg, "ceres_dogleg"},
};


Case read_case(const Reader& r, const toml::node& n, const std::string& key, std::size_t index,
               const std::vector<std::string>& base_set) {
  if (!n.is_table()) r.fail(&n, key, "expected a table [[" + key + "]]");
  const toml::table& t = *n.as_table();
  r.only(t, key + ".", {"name", "set"});
  Case c;
  c.name = r.str(t, "name", key + ".name", fmt::format("{}{}", key, index + 1));
  c.overrides = r.strings(t, "set", key + ".set");
  // A case's set goes on top of tuning.set: the same key in both would silently replace it.
  std::vector<std::string> both = base_set;
  both.insert(both.end(), c.overrides.begin(), c.overrides.end());
  if (const std::string k = data::repeated_key(both); !k.empty())
    r.fail(t.get("set"), key + ".set", fmt::format("\"{}\" is also set in tuning.set: give it once, in one of them", k));
  c.line = static_cast<int>(t.source().begin.line);
  return c;
}

}  // namespace

const char* to_string(Algorithm a) {
  for (const auto& e : kAlgorithms)
    if (e.a == a) return e.name;
  return "?";
}
bool is_global(Algorithm a) {
  return a == Algorithm::GnIsres || a == Algorithm::GnCrs2Lm || a == Algorithm::GnDirectL;
}
bool is_ceres(Algorithm a) { return a == Algorithm::CeresLm || a == Algorithm::CeresDogleg; }
bool takes_constraints(Algorithm a) { return a == Algorithm::LnCobyla || a == Algorithm::GnIsres; }

double to_unit(const Param& p, double x) {
  if (p.scale == Scale::Log) return std::log(x / p.lower) / std::log(p.upper / p.lower);
  return (x - p.lower) / (p.upper - p.lower);
}

double from_unit(const Param& p, double z) {
  // The bounds come back exactly at z = 0 and z = 1 (no round-off past them).
  if (z <= 0) return p.lower;
  if (z >= 1) return p.upper;
  if (p.scale == Scale::Log) return p.lower * std::exp(z * std::log(p.upper / p.lower));
  return p.lower + z * (p.upper - p.lower);
}

std::vector<double> Spec::start() const {
  std::vector<double> x;
  for (const auto& p : params) x.push_back(p.start);
  return x;
}

std::vector<double> Spec::values_at(const std::vector<double>& z) const {
  std::vector<double> x;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const Param& p = params[i];
    x.push_back(z[i] == to_unit(p, p.start) ? p.start : from_unit(p, z[i]));
  }
  return x;
}

std::vector<std::string> Spec::overrides(const std::vector<double>& x) const {
  return data::key_overrides(base, std::vector<data::KeyRef>(params.begin(), params.end()), x);
}

std::vector<double> Spec::values(const std::string& key, const std::vector<double>& x) const {
  const data::Scenario sc = scenario({"", {}}, x);
  bool found = false;
  return resolved_numbers(sc, key, &found);
}

data::Scenario Spec::scenario(const Case& c, const std::vector<double>& x) const {
  std::vector<std::string> ov = base_overrides;
  ov.insert(ov.end(), c.overrides.begin(), c.overrides.end());
  const auto px = overrides(x);
  ov.insert(ov.end(), px.begin(), px.end());
  return data::load_scenario(base_path, ov);
}

Spec load_spec(const std::string& path) {
  namespace fs = std::filesystem;
  Spec s;
  s.path = path;
  const toml::table root = data::read_toml_file(path, "tuning", &s.text);
  const Reader r(path);
  r.only(root, "", {"tuning", "training", "validation", "param", "objective", "constraint", "algorithm"});

  // [tuning]
  const toml::table* tu = r.table(root, "tuning", "tuning");
  if (!tu) r.fail(&root, "tuning", "missing (required: the [tuning] table with base = \"SCENARIO.toml\")");
  r.only(*tu, "tuning.", {"name", "description", "base", "set"});
  s.name = r.str(*tu, "name", "tuning.name", fs::path(path).stem().string());
  s.description = r.str(*tu, "description", "tuning.description", "");
  const std::string base = r.str(*tu, "base", "tuning.base", "", true);
  s.base_path = fs::path(base).is_absolute() ? base : (fs::path(path).parent_path() / base).lexically_normal().string();
  s.base_overrides = r.strings(*tu, "set", "tuning.set");
  try {
    s.base = data::load_scenario(s.base_path, s.base_overrides);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: tuning.base: {}", r.at(tu->get("base")), e.what()));
  }
  const bool approach = s.base.model == data::Model::ApproachLaw;
  const int joints = approach ? 1 : s.base.plant.joints;

  // [[training]], [[validation]]
  for (const char* set : {"training", "validation"}) {
    auto& out = std::string(set) == "training" ? s.training : s.validation;
    if (const toml::node* n = root.get(set)) {
      if (!n->is_array_of_tables()) r.fail(n, set, fmt::format("expected an array of tables [[{}]]", set));
      std::size_t i = 0;
      for (const auto& e : *n->as_array()) out.push_back(read_case(r, e, set, i++, s.base_overrides));
    }
  }
  if (s.training.empty()) s.training.push_back({"base", {}});
  {
    std::set<std::string> seen;
    for (const auto* set : {&s.training, &s.validation})
      for (const auto& c : *set)
        if (!seen.insert(c.name).second)
          throw InputError(fmt::format("{}:{}: {}.name: the case name \"{}\" is used twice", path, c.line,
                                       set == &s.training ? "training" : "validation", c.name));
  }

  // [[param]]
  const toml::node* pn = root.get("param");
  if (!pn) r.fail(&root, "param", "missing (required: at least one [[param]] with key, lower, upper)");
  if (!pn->is_array_of_tables()) r.fail(pn, "param", "expected an array of tables [[param]]");
  // Every override of the file: a tuned key that one of them sets would silently lose to it
  // or beat it.
  std::vector<std::string> sets = s.base_overrides;
  for (const auto* cases : {&s.training, &s.validation})
    for (const auto& c : *cases) sets.insert(sets.end(), c.overrides.begin(), c.overrides.end());
  std::vector<data::KeyRef> tuned;
  for (const auto& e : *pn->as_array()) {
    const toml::table& t = *e.as_table();
    r.only(t, "param.", {"key", "lower", "upper", "scale", "tie", "component", "start"});
    Param p;
    p.key = r.str(t, "key", "param.key", "", true);
    p.line = static_cast<int>(t.source().begin.line);
    bool found = false;
    std::vector<double> base_v = resolved_numbers(s.base, p.key, &found);
    if (!found) {
      std::vector<std::string> all;
      for (const auto& [k, doc] : data::schema_keys()) all.push_back(k);
      const std::string hint = data::suggest_key(p.key, all);
      r.fail(t.get("key"), "param.key", fmt::format("\"{}\" is not a key of the base scenario{}", p.key,
                                                    hint.empty() ? "" : " (" + hint + ")"));
    }
    if (base_v.empty()) r.fail(t.get("key"), "param.key", fmt::format("\"{}\" is not a numeric key", p.key));
    // The one element it names: "controller.a3[1]" is controller.a3's second component.
    data::KeyRef ref;
    try {
      ref = data::canonical_ref(s.base, p.key, -1);
    } catch (const InputError& e) {
      r.fail(t.get("key"), "param.key", e.what());
    }
    const int named = ref.component;
    if (named >= 0) {
      if (t.get("component") || t.get("tie"))
        r.fail(t.get(t.get("component") ? "component" : "tie"), "param.key", fmt::format("\"{}\" already names one component", p.key));
      p.key = ref.key;
      base_v = resolved_numbers(s.base, p.key, &found);
    }
    const bool vec = is_vector_key(s.base, p.key);
    p.width = static_cast<int>(base_v.size());
    p.lower = r.num(t, "lower", "param.lower", 0, true, -INFINITY, false, INFINITY, "a finite number");
    p.upper = r.num(t, "upper", "param.upper", 0, true, -INFINITY, false, INFINITY, "a finite number");
    if (!(p.upper > p.lower)) r.fail(t.get("upper"), "param.upper", fmt::format("expected > param.lower = {:g} (got {:g})", p.lower, p.upper));
    const std::string scale = r.str(t, "scale", "param.scale", "linear");
    if (scale == "log") p.scale = Scale::Log;
    else if (scale != "linear") r.fail(t.get("scale"), "param.scale", fmt::format("expected \"linear\" or \"log\" (got \"{}\")", scale));
    if (p.scale == Scale::Log && !(p.lower > 0)) r.fail(t.get("lower"), "param.lower", "expected > 0 with scale = \"log\"");
    const bool tie = r.boolean(t, "tie", "param.tie", true);
    if (t.get("component") && !vec) r.fail(t.get("component"), "param.component", "the key is a scalar, not a vector");
    const long comp = r.integer(t, "component", "param.component", 0, 1, vec ? p.width : 0);
    if (t.get("component") && t.get("tie")) r.fail(t.get("component"), "param.component", "give either component or tie, not both");
    // The parameters this entry makes: one (a scalar, a tied vector, one component) or one
    // per component (tie = false).
    std::vector<int> comps;
    if (!vec) comps = {-1};
    else if (named >= 0) comps = {named};
    else if (comp > 0) comps = {static_cast<int>(comp - 1)};
    else if (tie) comps = {-1};
    else for (int j = 0; j < p.width; ++j) comps.push_back(j);
    std::vector<double> starts;
    if (const toml::node* sn = t.get("start")) {
      std::size_t len = 0;
      starts = r.numbers(*sn, "param.start", &len);
      if (len != 0 && len != comps.size())
        r.fail(sn, "param.start", fmt::format("expected a number or an array of {} (got {})", comps.size(), len));
    }
    for (std::size_t k = 0; k < comps.size(); ++k) {
      Param q = p;
      q.component = comps[k];
      if (!vec) q.width = 1;
      const std::string id = q.name();
      // A key is tuned once: as a whole, or by distinct components.
      data::refuse_twice(r, t.get("key"), "param.key", q, tuned, sets, "tuned");
      tuned.push_back(q);
      if (!starts.empty()) q.start = starts[starts.size() == 1 ? 0 : k];
      else if (q.component >= 0) q.start = base_v[static_cast<std::size_t>(q.component)];
      else {
        q.start = base_v[0];
        for (double v : base_v)
          if (v != base_v[0])
            r.fail(t.get("key"), "param.key",
                   fmt::format("\"{}\" has different components in the base scenario; tie them with param.start or "
                               "tune them with tie = false", q.key));
      }
      if (q.start < q.lower || q.start > q.upper)
        r.fail(t.get(t.get("start") ? "start" : "key"), "param.start",
               fmt::format("the start of {} = {:g} is outside [{:g}, {:g}]", id, q.start, q.lower, q.upper));
      s.params.push_back(q);
    }
  }

  // [objective]
  const toml::table* ob = r.table(root, "objective", "objective");
  static const toml::table empty;
  const toml::table& o = ob ? *ob : empty;
  r.only(o, "objective.", {"iae", "itae", "isv", "isv_of", "aggregate", "penalty"});
  const std::map<std::string, double> defaults = {{"iae", 1.0}, {"itae", 0.0}, {"isv", 1.0}};
  for (const char* m : {"iae", "itae", "isv"}) {
    const std::string key = std::string("objective.") + m;
    const toml::node* n = o.get(m);
    if (!n) {
      if (defaults.at(m) > 0) s.parts.push_back({m, -1, defaults.at(m)});
      continue;
    }
    std::size_t len = 0;
    const std::vector<double> w = r.numbers(*n, key, &len);
    if (len != 0 && len != static_cast<std::size_t>(joints))
      r.fail(n, key, fmt::format("expected a weight or an array of {} per-joint weights (got {})", joints, len));
    for (std::size_t j = 0; j < w.size(); ++j) {
      if (w[j] < 0) r.fail(n, key, fmt::format("expected weights >= 0 (got {:g})", w[j]));
      if (w[j] > 0) s.parts.push_back({m, len ? static_cast<int>(j) : -1, w[j]});
    }
  }
  if (s.parts.empty()) r.fail(ob ? ob : &root, "objective", "every weight is 0: nothing to minimise");
  s.isv_of = r.str(o, "isv_of", "objective.isv_of", "tau_m");
  if (s.isv_of != "tau_m" && s.isv_of != "tau_c")
    r.fail(o.get("isv_of"), "objective.isv_of", fmt::format("expected \"tau_m\" or \"tau_c\" (got \"{}\")", s.isv_of));
  if (approach && o.get("isv_of")) r.fail(o.get("isv_of"), "objective.isv_of", "the approach-law model has one input u");
  if (approach)
    for (const auto& p : s.parts)
      if (p.metric == "itae") r.fail(o.get("itae"), "objective.itae", "the approach-law model records IAE and ISV only");
  const std::string agg = r.str(o, "aggregate", "objective.aggregate", "mean");
  if (agg == "worst") s.aggregate = Aggregate::Worst;
  else if (agg != "mean") r.fail(o.get("aggregate"), "objective.aggregate", fmt::format("expected \"mean\" or \"worst\" (got \"{}\")", agg));
  s.penalty = r.num(o, "penalty", "objective.penalty", 1e3, false, 0, true, INFINITY, "> 0");

  // [[constraint]]
  if (const toml::node* cn = root.get("constraint")) {
    if (!cn->is_array_of_tables()) r.fail(cn, "constraint", "expected an array of tables [[constraint]]");
    for (const auto& e : *cn->as_array()) {
      const toml::table& t = *e.as_table();
      Constraint c;
      const std::string kind = r.str(t, "kind", "constraint.kind", "", true);
      const double tf = s.base.solver.t_final;
      if (kind == "settling_time")
        for (const auto& o : s.constraints)
          if (o.kind == Constraint::Kind::SettlingTime)
            r.fail(t.get("kind"), "constraint.kind", "one settling_time constraint at most (their located levels would mix)");
      if (kind == "peak_error") {
        r.only(t, "constraint.", {"kind", "after", "max"});
        c.kind = Constraint::Kind::PeakError;
        c.after = r.num(t, "after", "constraint.after", 0, true, 0, false, tf, fmt::format("in [0, t_final = {:g}]", tf));
        c.max = r.num(t, "max", "constraint.max", 0, true, 0, true, INFINITY, "> 0");
      } else if (kind == "settling_time") {
        r.only(t, "constraint.", {"kind", "band", "max"});
        c.kind = Constraint::Kind::SettlingTime;
        c.band = r.num(t, "band", "constraint.band", 0, true, 0, true, INFINITY, "> 0");
        c.max = r.num(t, "max", "constraint.max", 0, true, 0, true, tf, fmt::format("in (0, t_final = {:g}]", tf));
      } else if (kind == "saturated_fraction") {
        r.only(t, "constraint.", {"kind", "max"});
        if (approach) r.fail(&t, "constraint.kind", "saturated_fraction is defined for the arm only");
        c.kind = Constraint::Kind::SaturatedFraction;
        c.max = r.num(t, "max", "constraint.max", 0, true, 0, true, 1, "in (0, 1]");
      } else if (kind == "greater") {
        r.only(t, "constraint.", {"kind", "lhs", "rhs", "margin"});
        c.kind = Constraint::Kind::Greater;
        c.lhs = r.str(t, "lhs", "constraint.lhs", "", true);
        bool found = false;
        if (resolved_numbers(s.base, c.lhs, &found).empty())
          r.fail(t.get("lhs"), "constraint.lhs", fmt::format("\"{}\" is not a numeric key of the base scenario", c.lhs));
        const toml::node* rn = t.get("rhs");
        if (!rn) r.fail(&t, "constraint.rhs", "missing (required: a scenario key or a number)");
        if (rn->is_string()) {
          c.rhs = rn->as_string()->get();
          c.rhs_is_key = true;
          const auto lv = resolved_numbers(s.base, c.lhs, &found);
          const auto rv = resolved_numbers(s.base, c.rhs, &found);
          if (rv.empty()) r.fail(rn, "constraint.rhs", fmt::format("\"{}\" is not a numeric key of the base scenario", c.rhs));
          if (rv.size() != lv.size() && rv.size() != 1 && lv.size() != 1)
            r.fail(rn, "constraint.rhs", fmt::format("{} has {} components, {} has {}", c.rhs, rv.size(), c.lhs, lv.size()));
        } else {
          c.rhs_value = r.num(t, "rhs", "constraint.rhs", 0, true, -INFINITY, false, INFINITY, "a finite number");
        }
        c.margin = r.num(t, "margin", "constraint.margin", 0, false, 0, false, INFINITY, ">= 0");
      } else if (kind == "verify") {
        r.only(t, "constraint.", {"kind", "check", "allow_warn", "candidates"});
        Gate g;
        g.check = r.str(t, "check", "constraint.check", "", true);
        const auto& ids = verify::check_ids();
        if (std::find(ids.begin(), ids.end(), g.check) == ids.end()) {
          const std::string hint = data::suggest_key(g.check, ids);
          std::string all;
          for (const auto& i : ids) all += (all.empty() ? "" : ", ") + i;
          r.fail(t.get("check"), "constraint.check",
                 fmt::format("\"{}\" is not a verify check{} (the checks: {})", g.check, hint.empty() ? "" : " (" + hint + ")", all));
        }
        g.allow_warn = r.boolean(t, "allow_warn", "constraint.allow_warn", false);
        g.candidates = static_cast<int>(r.integer(t, "candidates", "constraint.candidates", 5, 1, 1000));
        s.gates.push_back(g);
        continue;
      } else if (kind == "part") {
        r.only(t, "constraint.", {"kind", "part", "max", "over"});
        c.kind = Constraint::Kind::Part;
        c.part = r.str(t, "part", "constraint.part", "", true);
        bool found = false;
        std::string names;
        for (std::size_t p = 0; p < s.parts.size(); ++p) {
          names += (p ? ", " : "") + ("\"" + s.parts[p].name() + "\"");
          if (s.parts[p].name() == c.part) {
            c.part_index = p;
            found = true;
          }
        }
        if (!found) r.fail(t.get("part"), "constraint.part", fmt::format("expected a part of the objective: {} (got \"{}\")", names, c.part));
        c.max = r.num(t, "max", "constraint.max", 0, true, 0, true, INFINITY, "> 0");
        const std::string over = r.str(t, "over", "constraint.over", "every");
        if (over != "every" && over != "mean")
          r.fail(t.get("over"), "constraint.over", fmt::format("expected \"every\" or \"mean\" (got \"{}\")", over));
        c.every = over == "every";
      } else {
        r.fail(t.get("kind"), "constraint.kind",
               fmt::format("expected \"peak_error\", \"settling_time\", \"saturated_fraction\", \"greater\", \"part\" or \"verify\" (got \"{}\")", kind));
      }
      s.constraints.push_back(c);
    }
  }

  // [algorithm]
  const toml::table* al = r.table(root, "algorithm", "algorithm");
  const toml::table& a = al ? *al : empty;
  r.only(a, "algorithm.", {"name", "polish", "polish_evaluations", "max_evaluations", "max_wall", "seed", "xtol_rel",
                           "ftol_rel", "initial_step", "population", "threads", "ceres_step", "ceres_iterations"});
  auto algorithm = [&](const char* k, const std::string& def) {
    const std::string name = r.str(a, k, std::string("algorithm.") + k, def);
    std::string all;
    for (const auto& e : kAlgorithms) {
      if (name == e.name) return e.a;
      all += std::string(all.empty() ? "" : ", ") + "\"" + e.name + "\"";
    }
    r.fail(a.get(k), std::string("algorithm.") + k, fmt::format("expected one of {} (got \"{}\")", all, name));
  };
  Settings& st = s.settings;
  st.algorithm = algorithm("name", "LN_BOBYQA");
  if (a.get("polish")) {
    st.polish = true;
    st.polish_algorithm = algorithm("polish", "");
    if (!is_global(st.algorithm))
      r.fail(a.get("polish"), "algorithm.polish", "a polish follows a global algorithm (GN_*)");
    if (is_global(st.polish_algorithm) || is_ceres(st.polish_algorithm))
      r.fail(a.get("polish"), "algorithm.polish", "expected a local NLopt algorithm (LN_*)");
  }
  st.max_evaluations = static_cast<int>(r.integer(a, "max_evaluations", "algorithm.max_evaluations", 100, 1, 10000000));
  st.polish_evaluations = static_cast<int>(r.integer(a, "polish_evaluations", "algorithm.polish_evaluations",
                                                     st.polish ? st.max_evaluations / 4 : 0, 0, st.max_evaluations - 1));
  if (a.get("polish_evaluations") && !st.polish)
    r.fail(a.get("polish_evaluations"), "algorithm.polish_evaluations", "given without algorithm.polish");
  st.max_wall = r.num(a, "max_wall", "algorithm.max_wall", 0, false, 0, false, INFINITY, ">= 0 (0 = no limit)");
  st.seed = static_cast<unsigned>(r.integer(a, "seed", "algorithm.seed", 1, 0, 4294967295L));
  st.xtol_rel = r.num(a, "xtol_rel", "algorithm.xtol_rel", 1e-4, false, 0, false, 1, "in [0, 1]");
  st.ftol_rel = r.num(a, "ftol_rel", "algorithm.ftol_rel", 1e-6, false, 0, false, 1, "in [0, 1]");
  st.initial_step = r.num(a, "initial_step", "algorithm.initial_step", 0.1, false, 0, true, 1, "in (0, 1]");
  st.population = static_cast<int>(r.integer(a, "population", "algorithm.population", 0, 0, 100000));
  st.threads = static_cast<int>(r.integer(a, "threads", "algorithm.threads", 0, 0, 256));
  st.ceres_step = r.num(a, "ceres_step", "algorithm.ceres_step", 1e-3, false, 0, true, 0.1, "in (0, 0.1]");
  st.ceres_iterations = static_cast<int>(r.integer(a, "ceres_iterations", "algorithm.ceres_iterations", 50, 1, 100000));
  if (!s.constraints.empty()) {
    for (Algorithm used : {st.algorithm, st.polish ? st.polish_algorithm : Algorithm::LnCobyla})
      if (!takes_constraints(used))
        r.fail(a.get("name") ? a.get("name") : &root, "algorithm.name",
               fmt::format("{} takes bounds only, and the file has [[constraint]]s: use LN_COBYLA or GN_ISRES "
                           "(and LN_COBYLA as the polish)", to_string(used)));
  }
  if (is_ceres(st.algorithm) && s.aggregate != Aggregate::Mean)
    r.fail(o.get("aggregate"), "objective.aggregate", "Ceres minimises a sum of squares: it needs \"mean\"");
  if (is_ceres(st.algorithm) && !(s.base.solver.output_dt > 0))
    r.fail(a.get("name"), "algorithm.name",
           "Ceres' residuals are taken on the uniform output rows: the base needs solver.output_rate > 0");

  // Every case must load at the start and at each bound of each parameter (so that a bad
  // key, value or combination fails here, not in the middle of a run).
  std::vector<std::vector<double>> probes = {s.start()};
  for (std::size_t i = 0; i < s.params.size(); ++i)
    for (double b : {s.params[i].lower, s.params[i].upper}) {
      auto x = s.start();
      x[i] = b;
      probes.push_back(x);
    }
  for (const auto* set : {&s.training, &s.validation})
    for (const Case& c : *set)
      for (std::size_t k = 0; k < probes.size(); ++k) {
        try {
          (void)s.scenario(c, probes[k]);
        } catch (const InputError& e) {
          // Named at the parameter whose bound the scenario refuses, or at the case.
          const bool bound = k > 0;
          const Param* p = bound ? &s.params[(k - 1) / 2] : nullptr;
          const std::string key = bound ? ((k - 1) % 2 ? "param.upper" : "param.lower")
                                        : (set == &s.training ? "training.set" : "validation.set");
          const int line = bound ? p->line : c.line;
          const std::string at = bound ? fmt::format("{} = {:g}", p->name(), probes[k][(k - 1) / 2]) : "the start";
          throw InputError(fmt::format("{}{}: {}: case \"{}\" is refused at {}: {}", path, line > 0 ? fmt::format(":{}", line) : "",
                                       key, c.name, at, e.what()));
        }
      }
  return s;
}

}  // namespace settle::tuning
