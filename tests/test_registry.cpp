// The component registry (models/registry.hpp) against everything that reads it: the
// scenario schema, docs/scenario_keys.md, verify/report.schema.json, the loader and tune.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "data/scenario.hpp"
#include "models/approach_law.hpp"
#include "models/controllers/fnitsm.hpp"
#include "models/registry.hpp"

namespace {

using namespace settle;

std::string source(const std::string& rel) { return std::string(SETTLE_SOURCE_DIR) + "/" + rel; }
std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The cells of every table row of docs/scenario_keys.md, by key.
std::map<std::string, std::vector<std::string>> doc_rows() {
  std::map<std::string, std::vector<std::string>> rows;
  std::istringstream in(slurp(source("docs/scenario_keys.md")));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') { cell += '|'; ++i; continue; }
      if (line[i] == '|') {
        const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
        cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
        cell.clear();
        continue;
      }
      cell += line[i];
    }
    const std::string key = cells.at(0).substr(1, cells.at(0).size() - 2);
    rows[key] = cells;
  }
  return rows;
}

TEST(Registry, EverySchemaRowAgreesWithTheDocsAndBack) {
  const auto docs = doc_rows();
  std::set<std::string> schema;
  for (const auto& r : data::schema_rows()) {
    schema.insert(r.key);
    const auto it = docs.find(r.key);
    if (it == docs.end() || it->second.size() < 6) {
      ADD_FAILURE() << r.key << " is not documented in docs/scenario_keys.md (a row | `key` | type | default | range | meaning | spec |)";
      continue;
    }
    const auto& c = it->second;
    EXPECT_EQ(c[1], r.type) << r.key << ": type";
    EXPECT_EQ(c[2], r.def) << r.key << ": default";
    EXPECT_EQ(c[3], r.range.empty() ? "-" : r.range) << r.key << ": range";
    EXPECT_EQ(c[5], r.section) << r.key << ": spec";
  }
  for (const auto& [key, cells] : docs) EXPECT_TRUE(schema.count(key)) << key << " is documented but not in the schema";
}

TEST(Registry, ControllerKindsAreTheRegistryAndTheReportSchemaAgrees) {
  std::vector<std::string> names;
  for (const auto& c : models::builtin_controllers()) names.push_back(c.name);
  ASSERT_FALSE(names.empty());
  // The loader's choices: every built-in name, then "plugin".
  const data::KeyDoc* kind = nullptr;
  const auto rows = data::schema_rows();
  for (const auto& r : rows)
    if (r.key == "controller.kind") kind = &r;
  ASSERT_NE(kind, nullptr);
  std::string want;
  for (const auto& n : names) want += (want.empty() ? "\"" : ", \"") + n + "\"";
  EXPECT_EQ(kind->range, want + ", \"plugin\"");
  // Every name parses, and the report schema's enum is the registry plus approach_law.
  for (const auto& n : names)
    EXPECT_EQ(data::parse_scenario("[controller]\nkind = \"" + n + "\"\n", "x.toml").controller.name(), n);
  const auto schema = nlohmann::json::parse(slurp(source("verify/report.schema.json")));
  const auto& ctl = schema["properties"]["input"]["properties"]["controller"];
  std::vector<std::string> listed = ctl["anyOf"][0]["enum"].get<std::vector<std::string>>();
  std::vector<std::string> expect = names;
  expect.push_back("approach_law");
  EXPECT_EQ(listed, expect);
  EXPECT_TRUE(std::regex_match("plugin:pd_gravity", std::regex(ctl["anyOf"][1]["pattern"].get<std::string>())));
}

TEST(Registry, SharedKeysAreDeclaredAlikeEverywhere) {
  // A key several controllers read (the FNITSM surface) is one declaration: every copy agrees.
  std::map<std::string, const models::ParamSpec*> first;
  for (const auto& c : models::builtin_controllers())
    for (const auto& p : c.params) {
      auto [it, inserted] = first.emplace(p.key, &p);
      if (inserted) continue;
      const models::ParamSpec& q = *it->second;
      EXPECT_EQ(p.doc, q.doc) << c.name << " " << p.key;
      EXPECT_EQ(p.default_text(), q.default_text()) << c.name << " " << p.key;
      EXPECT_EQ(p.range_doc(), q.range_doc()) << c.name << " " << p.key;
      EXPECT_EQ(p.def, q.def) << c.name << " " << p.key;
      EXPECT_EQ(p.tunable, q.tunable) << c.name << " " << p.key;
    }
}

TEST(Registry, CapabilitiesMatchWhatTheControllerDeclares) {
  // caps.surface means the controller declares the signal "s"; network its weights; compensator zeta.
  for (const auto& c : models::builtin_controllers()) {
    data::Scenario sc = data::parse_scenario("[controller]\nkind = \"" + c.name + "\"\n", "x.toml");
    models::LoopOptions lo;
    auto ctl = sc.controller.make(2, lo);
    models::Layout st, sg;
    models::RootTable roots;
    ctl->declare(st, sg, roots);
    EXPECT_EQ(sg.find("s") != nullptr, c.caps.surface) << c.name;
    EXPECT_EQ(st.find("W_hat") != nullptr, c.caps.network) << c.name;
    EXPECT_EQ(st.find("zeta") != nullptr, c.caps.compensator) << c.name;
    EXPECT_EQ(ctl->name(), c.name);
  }
}

TEST(Registry, TunableKeysAreSchemaKeysOfTheirController) {
  std::set<std::string> schema;
  for (const auto& r : data::schema_rows()) schema.insert(r.key);
  for (const auto& c : models::builtin_controllers()) {
    std::set<std::string> own;
    for (const auto& p : c.params) own.insert(p.key);
    for (const auto& k : c.tunable_keys()) {
      EXPECT_TRUE(schema.count(k)) << c.name << " " << k;
      EXPECT_TRUE(own.count(k)) << c.name << " " << k;
    }
  }
  // The paper's case-2 gains of Table 1 are among CFFOP-FNITSMC-NN-ASO's tunable keys.
  const auto k = models::find_builtin_controller("cffop_fnitsmc_nn_aso")->tunable_keys();
  for (const char* key : {"controller.p1", "controller.r1", "controller.a3", "controller.aso.K1"})
    EXPECT_NE(std::find(k.begin(), k.end(), key), k.end()) << key;
}

TEST(Registry, TypedParametersComeFromTheDeclaredValues) {
  const data::Scenario sc = data::parse_scenario(
      "[controller]\nkind = \"cffop_fnitsmc_nn_aso\"\np1 = [8, 6]\napproach = \"power\"\n"
      "[controller.nn]\nnodes = 7\n[controller.aso]\nzeta0 = 0.02\n",
      "x.toml");
  const models::CffopParams c = models::fnitsm_params(sc.controller.params);
  EXPECT_EQ(c.p1[0], 8.0);
  EXPECT_EQ(c.p1[1], 6.0);
  EXPECT_EQ(c.approach, models::ApproachLaw::Power);
  EXPECT_EQ(c.nodes, 7);
  EXPECT_EQ(c.zeta_init[1], 0.02);  // zeta0 × ones
  EXPECT_EQ(c.gamma_W[0], 100.0);
  EXPECT_THROW(sc.controller.params.number("controller.p1"), std::logic_error);    // a vector, not a number
  EXPECT_THROW(sc.controller.params.number("controller.nope"), std::logic_error);  // not declared
}

const std::vector<const models::Family*>& families() {
  static const std::vector<const models::Family*> f = {&models::plant_model_family(), &models::reference_family(),
                                                       &models::disturbance_family(), &models::reaching_law_family()};
  return f;
}

TEST(Registry, EveryFamilyIsItsDeclarations) {
  // The kind row of each family is its entries, and every key an entry declares is a schema
  // row; a key several entries read (approach.rho1) is declared alike by each.
  std::map<std::string, const data::KeyDoc*> rows;
  const auto all = data::schema_rows();
  for (const auto& r : all) rows[r.key] = &r;
  for (const models::Family* f : families()) {
    ASSERT_TRUE(rows.count(f->kind_key)) << f->kind_key;
    EXPECT_EQ(rows[f->kind_key]->range, f->choices_text()) << f->kind_key;
    EXPECT_EQ(rows[f->kind_key]->def, "\"" + f->def + "\"") << f->kind_key;
    ASSERT_NE(f->find(f->def), nullptr) << f->kind_key;
    std::map<std::string, const models::ParamSpec*> first;
    for (const models::ComponentInfo* e : f->entries) {
      EXPECT_FALSE(e->doc.empty()) << e->name;
      for (const auto& p : e->params) {
        EXPECT_TRUE(rows.count(p.key)) << e->name << " " << p.key;
        for (const auto& field : p.fields) EXPECT_TRUE(rows.count(p.key + "." + field.key)) << p.key << "." << field.key;
        auto [it, inserted] = first.emplace(p.key, &p);
        if (inserted) continue;
        EXPECT_EQ(p.doc, it->second->doc) << e->name << " " << p.key;
        EXPECT_EQ(p.default_text(), it->second->default_text()) << e->name << " " << p.key;
        EXPECT_EQ(p.range_doc(), it->second->range_doc()) << e->name << " " << p.key;
        // Arm models share keys whose defaults differ by model (tau_max: [30, 30] for
        // two_link, the URDF's effort limits for urdf); their docs text says both.
        if (f != &models::plant_model_family()) EXPECT_EQ(p.def, it->second->def) << e->name << " " << p.key;
      }
    }
  }
  // The report schema's plant models are the registry's.
  const auto schema = nlohmann::json::parse(slurp(source("verify/report.schema.json")));
  EXPECT_EQ(schema["properties"]["input"]["properties"]["model"]["enum"].get<std::vector<std::string>>(),
            models::plant_model_family().names());
}

// A value of each declared type, for a key without a default.
std::string sample_value(const models::ParamSpec& p, int k) {
  switch (p.type) {
    case models::ParamSpec::Type::Vector: return fmt::format("[{}, {}]", 0.3 + 0.1 * k, 0.7 - 0.1 * k);
    case models::ParamSpec::Type::Records: return "[{joint = 2, amplitude = 1.5, omega = 3.0}]";
    default: return fmt::format("{}", 0.5 + 0.25 * k);
  }
}

TEST(Registry, EveryReferenceAndDisturbanceRunsFromItsDeclaredKeys) {
  // Each entry is chosen by name with its required keys given, and its factory builds it;
  // leaving out any one required key names the key and the entry that needs it.
  for (const models::Family* f : {&models::reference_family(), &models::disturbance_family()}) {
    for (const models::ComponentInfo* e : f->entries) {
      std::vector<std::string> given = {f->kind_key + "=\"" + e->name + "\""};
      std::vector<std::string> required;
      int k = 0;
      for (const auto& p : e->params)
        if (p.def_kind == models::ParamSpec::Default::Required) {
          given.push_back(p.key + "=" + sample_value(p, k++));
          required.push_back(p.key);
        }
      const data::Scenario sc = data::parse_scenario("", "x.toml", given);
      if (f == &models::reference_family()) {
        EXPECT_EQ(sc.reference.name(), e->name);
        const auto r = sc.reference.make(2);
        for (double t : {0.0, 0.4, 2.5}) {
          models::VecN q, qd, qdd;
          r->eval(t, q, qd, qdd, t > 1.0);
          ASSERT_EQ(q.size(), 2) << e->name;
          EXPECT_TRUE(q.allFinite() && qd.allFinite() && qdd.allFinite()) << e->name;
        }
        EXPECT_EQ(r->has_step(), e->name == "step") << e->name;
      } else {
        EXPECT_EQ(sc.disturbance.name(), e->name);
        EXPECT_NO_THROW(models::Disturbance(sc.disturbance.terms(2), 2)) << e->name;
      }
      for (std::size_t i = 0; i < required.size(); ++i) {
        std::vector<std::string> less = given;
        less.erase(less.begin() + static_cast<long>(i) + 1);
        try {
          data::parse_scenario("", "x.toml", less);
          ADD_FAILURE() << e->name << " ran without " << required[i];
        } catch (const data::InputError& err) {
          const std::string m = err.what();
          EXPECT_NE(m.find(required[i]), std::string::npos) << m;
          EXPECT_NE(m.find("required by " + f->kind_key + " = \"" + e->name + "\""), std::string::npos) << m;
        }
      }
    }
  }
  // The values reach the factory: the sinusoid is offset + amplitude sin(omega t + phase).
  const auto sc = data::parse_scenario("", "x.toml",
                                       {"reference.kind=\"sinusoid\"", "reference.offset=[1, 2]", "reference.amplitude=[0.5, 0.25]",
                                        "reference.omega=[3, 4]", "reference.phase=[0.1, 0.2]"});
  models::VecN q, qd, qdd;
  sc.reference.make(2)->eval(0.7, q, qd, qdd, false);
  EXPECT_DOUBLE_EQ(q[1], 2 + 0.25 * std::sin(4 * 0.7 + 0.2));
  EXPECT_DOUBLE_EQ(qd[0], 0.5 * 3 * std::cos(3 * 0.7 + 0.1));
  EXPECT_DOUBLE_EQ(qdd[1], -0.25 * 16 * std::sin(4 * 0.7 + 0.2));
}

TEST(Registry, QuinticMoveIsRestToRestWithExactDerivatives) {
  const auto sc = data::parse_scenario("", "x.toml",
                                       {"reference.kind=\"quintic\"", "reference.from=[0.2, -1]", "reference.to=[1.4, 0.5]",
                                        "reference.start=0.5", "reference.duration=2"});
  const auto r = sc.reference.make(2);
  models::VecN q, qd, qdd;
  for (double t : {0.0, 0.5, 2.5, 4.0}) {
    r->eval(t, q, qd, qdd, false);
    EXPECT_DOUBLE_EQ(q[1], t <= 0.5 ? -1.0 : 0.5) << t;
    EXPECT_EQ(qd.norm(), 0.0) << t;
    EXPECT_EQ(qdd.norm(), 0.0) << t;
  }
  r->eval(1.5, q, qd, qdd, false);  // the midpoint: half way, at the peak speed 15/8 (to − from)/T
  EXPECT_NEAR(q[0], 0.8, 1e-15);
  EXPECT_NEAR(qd[0], 15.0 / 8.0 * 1.2 / 2.0, 1e-14);
  EXPECT_NEAR(qdd[0], 0.0, 1e-14);
  for (double t : {0.7, 1.1, 1.9, 2.3}) {  // the derivatives against central differences
    const double h = 1e-5;
    models::VecN a, ad, add, b, bd, bdd;
    r->eval(t - h, a, ad, add, false);
    r->eval(t + h, b, bd, bdd, false);
    r->eval(t, q, qd, qdd, false);
    EXPECT_NEAR((b[1] - a[1]) / (2 * h), qd[1], 1e-9) << t;
    EXPECT_NEAR((bd[1] - ad[1]) / (2 * h), qdd[1], 1e-8) << t;
  }
}

TEST(Registry, ReachingLawsReadOnlyTheKeysTheyDeclare) {
  // A law's declared keys are the ones its u(s) reads: changing any other key of the family
  // leaves u(s) unchanged at every s, and changing a declared gain or power changes it.
  const models::Family& f = models::reaching_law_family();
  auto u_of = [](const std::vector<std::string>& set) {
    std::vector<std::string> all = {"plant.model=\"approach_law\""};
    all.insert(all.end(), set.begin(), set.end());
    // The run sets the super-twisting hold level from atol; the system alone needs one.
    if (std::none_of(set.begin(), set.end(), [](const std::string& x) { return x.rfind("approach.sta_hold", 0) == 0; }))
      all.push_back("approach.sta_hold=1e-6");
    const data::Scenario sc = data::parse_scenario("", "x.toml", all);
    const models::ApproachLawSystem sys(sc.approach);
    std::vector<double> u;
    for (double s : {0.05, 0.3, 0.9, 2.0})
      for (bool outer : {false, true}) u.push_back(sys.law(s, 0.2, outer, 1.0));
    return u;
  };
  for (const models::ComponentInfo* e : f.entries) {
    const std::string law = "approach.law=\"" + e->name + "\"";
    const auto base = u_of({law});
    for (const models::ParamSpec* p : f.params()) {
      if (p->type != models::ParamSpec::Type::Number) continue;
      const bool mine = std::any_of(e->params.begin(), e->params.end(), [&](const auto& q) { return q.key == p->key; });
      const double v = p->def.at(0) * 1.37 + 0.11;
      const auto moved = u_of({law, fmt::format("{}={}", p->key, v)});
      if (!mine) EXPECT_EQ(moved, base) << e->name << " reads " << p->key << ", which it does not declare";
      // v(0), the hold level and k2 (of v' = −k2 sign(s)) act on the run, not on u(s).
      else if (p->key != "approach.v0" && p->key != "approach.sta_hold" && p->key != "approach.k2")
        EXPECT_NE(moved, base) << e->name << " declares " << p->key << " but u(s) does not read it";
    }
  }
}

TEST(Registry, PluginDeclarationsAreChecked) {
  models::ControllerInfo c;
  c.name = "pd";
  c.make = [](const models::ParamValues&, int, const models::LoopOptions&) { return std::unique_ptr<models::Controller>(); };
  c.params = {models::per_joint("controller.pd.kp", 1.0, models::at_least(0), "gain", "-")};
  EXPECT_NO_THROW(models::check_plugin_declaration(c));
  auto bad = c;
  bad.name = "cffop_fnitsmc";
  EXPECT_THROW(models::check_plugin_declaration(bad), std::invalid_argument);
  bad = c;
  bad.name = "PD-1";
  EXPECT_THROW(models::check_plugin_declaration(bad), std::invalid_argument);
  bad = c;
  bad.params[0].key = "controller.a3";  // a built-in key
  EXPECT_THROW(models::check_plugin_declaration(bad), std::invalid_argument);
  bad = c;
  bad.make = nullptr;
  EXPECT_THROW(models::check_plugin_declaration(bad), std::invalid_argument);
  // Found in review: declarations the loader could not read safely are refused up front.
  auto with = [&](models::ParamSpec p) {
    auto d = c;
    d.params.push_back(std::move(p));
    return d;
  };
  using models::at_least;
  for (const auto& d : {
           with(models::fixed("controller.pd.w", std::vector<double>(9, 0.0), at_least(0), "nine", "-")),  // > kMaxJoints
           with([] { auto p = models::number("controller.pd.x", 1.0, at_least(0), "x", "-"); p.def.clear(); return p; }()),
           with(models::per_joint("controller.pd.z", 0.0, at_least(0), "z", "-").repeat_of("controller.pd.later")),
           with(models::number("controller.pd.y", 1.0, models::greater_than_key("controller.pd.none"), "y", "-")),
           with(models::number("controller.pd.kp", 1.0, at_least(0), "twice", "-")),
           with(models::number("controller.pd.bad\nkey", 1.0, at_least(0), "newline", "-")),
           with([] { auto p = models::integer("controller.pd.n", 1, 0, 9, "n", "-"); p.bound.hi = INFINITY; return p; }()),
       })
    EXPECT_THROW(models::check_plugin_declaration(d), std::invalid_argument) << d.params.back().key;
  for (const char* name : {"nn", "aso", "kind", "plugin", "anftsmc", "p1"}) {
    auto d = c;
    d.name = name;
    for (auto& p : d.params) p.key = "controller." + std::string(name) + ".kp";
    EXPECT_THROW(models::check_plugin_declaration(d), std::invalid_argument) << name;
  }
}

}  // namespace
