// Tests of the scenario loader (data/scenario.hpp): the shipped scenario files, defaults,
// every kind of input error and its exact message, --set overrides, and the resolved-TOML
// round trip.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <regex>

#include <toml++/toml.h>

#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "data/scenario.hpp"
#include "models/controllers/fnitsm.hpp"

#ifndef SETTLE_SOURCE_DIR
#error "SETTLE_SOURCE_DIR (the repository root) must be defined"
#endif

namespace {

// The FNITSM family's typed parameters of a loaded scenario.
settle::models::CffopParams fn(const settle::data::Scenario& s) {
  settle::models::CffopParams c = settle::models::fnitsm_params(s.controller.params);
  settle::models::fnitsm_variant(s.controller.name(), &c.variant);
  return c;
}

using settle::data::InputError;
using settle::data::Scenario;
using settle::data::load_scenario;
using settle::data::parse_scenario;
namespace models = settle::models;

std::string source(const std::string& rel) { return std::string(SETTLE_SOURCE_DIR) + "/" + rel; }
std::string shipped(const std::string& name) { return source("data/scenarios/" + name + ".toml"); }
const std::vector<std::string> kShipped = {"paper_case1", "paper_case2_aso", "paper_case2_no_aso"};

// The InputError message of f(), or a marker that makes every comparison fail.
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}
std::string parse_error(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return error_of([&] { parse_scenario(text, "x.toml", overrides); });
}

#define EXPECT_VEC(actual, a, b)                    \
  do {                                              \
    const models::VecN act_ = (actual);             \
    ASSERT_EQ(act_.size(), 2) << #actual;           \
    EXPECT_EQ(act_[0], (a)) << #actual << "[0]";    \
    EXPECT_EQ(act_[1], (b)) << #actual << "[1]";    \
  } while (0)

// --- field-by-field equality, for the round trip -------------------------------------------
void ExpectVecEq(const models::VecN& a, const models::VecN& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (int i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << what << "[" << i << "]";
}
void ExpectArmEq(const models::ArmParams& a, const models::ArmParams& b, const std::string& w) {
  EXPECT_EQ(a.m1, b.m1) << w;
  EXPECT_EQ(a.m2, b.m2) << w;
  EXPECT_EQ(a.l1, b.l1) << w;
  EXPECT_EQ(a.l2, b.l2) << w;
  EXPECT_EQ(a.J1, b.J1) << w;
  EXPECT_EQ(a.J2, b.J2) << w;
  EXPECT_EQ(a.g, b.g) << w;
}
void ExpectSameScenario(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  EXPECT_EQ(a.power_zero_events, b.power_zero_events);
  // plant
  EXPECT_EQ(a.plant.joints, b.plant.joints);
  ExpectArmEq(a.plant.nominal, b.plant.nominal, "nominal");
  ExpectArmEq(a.plant.truth, b.plant.truth, "truth");
  ExpectVecEq(a.plant.friction.viscous, b.plant.friction.viscous, "friction.viscous");
  ExpectVecEq(a.plant.friction.coulomb, b.plant.friction.coulomb, "friction.coulomb");
  ExpectVecEq(a.plant.friction_nominal.viscous, b.plant.friction_nominal.viscous, "friction_nominal.viscous");
  ExpectVecEq(a.plant.friction_nominal.coulomb, b.plant.friction_nominal.coulomb, "friction_nominal.coulomb");
  ExpectVecEq(a.plant.tau_max, b.plant.tau_max, "tau_max");
  ExpectVecEq(a.plant.q0, b.plant.q0, "q0");
  ExpectVecEq(a.plant.qd0, b.plant.qd0, "qd0");
  // reference, disturbance: the entry and every value read for it
  for (auto [fa, fb, fam] : {std::tuple{&a.reference.params, &b.reference.params, &models::reference_family()},
                             std::tuple{&a.disturbance.params, &b.disturbance.params, &models::disturbance_family()}}) {
    for (const models::ParamSpec* p : fam->params()) {
      ASSERT_EQ(fa->has(p->key), fb->has(p->key)) << p->key;
      if (!fa->has(p->key)) continue;
      if (p->type == models::ParamSpec::Type::Vector) ExpectVecEq(fa->vec(p->key), fb->vec(p->key), p->key.c_str());
      else if (p->type == models::ParamSpec::Type::Number) EXPECT_EQ(fa->number(p->key), fb->number(p->key)) << p->key;
    }
  }
  EXPECT_EQ(a.reference.name(), b.reference.name());
  EXPECT_EQ(a.disturbance.name(), b.disturbance.name());
  const auto ta = a.disturbance.terms(a.plant.joints), tb = b.disturbance.terms(b.plant.joints);
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t i = 0; i < ta.size(); ++i) {
    EXPECT_EQ(ta[i].joint, tb[i].joint);
    EXPECT_EQ(ta[i].amplitude, tb[i].amplitude);
    EXPECT_EQ(ta[i].omega, tb[i].omega);
    EXPECT_EQ(ta[i].phase, tb[i].phase);
  }
  // controller
  EXPECT_EQ(a.controller.name(), b.controller.name());
  const models::CffopParams ca = fn(a), cb = fn(b);
  ExpectVecEq(ca.p1, cb.p1, "p1");
  ExpectVecEq(ca.r1, cb.r1, "r1");
  ExpectVecEq(ca.r2, cb.r2, "r2");
  EXPECT_EQ(ca.omega1, cb.omega1);
  EXPECT_EQ(ca.omega2, cb.omega2);
  EXPECT_EQ(ca.sigma1, cb.sigma1);
  EXPECT_EQ(ca.sigma2, cb.sigma2);
  ExpectVecEq(ca.eps1, cb.eps1, "eps1");
  ExpectVecEq(ca.eps2, cb.eps2, "eps2");
  EXPECT_EQ(ca.approach, cb.approach);
  ExpectVecEq(ca.a3, cb.a3, "a3");
  ExpectVecEq(ca.a4, cb.a4, "a4");
  ExpectVecEq(ca.eps4, cb.eps4, "eps4");
  EXPECT_EQ(ca.alpha4, cb.alpha4);
  EXPECT_EQ(ca.beta3, cb.beta3);
  EXPECT_EQ(ca.xi_form, cb.xi_form);
  ExpectVecEq(ca.a1, cb.a1, "a1");
  ExpectVecEq(ca.a2, cb.a2, "a2");
  EXPECT_EQ(ca.alpha2, cb.alpha2);
  EXPECT_EQ(ca.nodes, cb.nodes);
  ExpectVecEq(ca.gamma_W, cb.gamma_W, "gamma_W");
  EXPECT_EQ(ca.gamma_c, cb.gamma_c);
  EXPECT_EQ(ca.gamma_b, cb.gamma_b);
  EXPECT_EQ(ca.W0, cb.W0);
  EXPECT_EQ(ca.c_min, cb.c_min);
  EXPECT_EQ(ca.c_max, cb.c_max);
  EXPECT_EQ(ca.b0, cb.b0);
  ExpectVecEq(ca.k1, cb.k1, "k1");
  ExpectVecEq(ca.k2, cb.k2, "k2");
  ExpectVecEq(ca.k3, cb.k3, "k3");
  EXPECT_EQ(ca.alpha1, cb.alpha1);
  EXPECT_EQ(ca.beta1, cb.beta1);
  EXPECT_EQ(ca.zeta0, cb.zeta0);
  ExpectVecEq(ca.zeta_init, cb.zeta_init, "zeta_init");
  ExpectVecEq(ca.K1, cb.K1, "K1");
  ExpectVecEq(ca.K2, cb.K2, "K2");
  // solver
  const auto &sa = a.solver, &sb = b.solver;
  EXPECT_EQ(sa.mode, sb.mode);
  EXPECT_EQ(sa.method, sb.method);
  EXPECT_EQ(sa.t0, sb.t0);
  EXPECT_EQ(sa.t_final, sb.t_final);
  EXPECT_EQ(sa.rtol, sb.rtol);
  EXPECT_EQ(sa.atol, sb.atol);
  EXPECT_EQ(sa.output_dt, sb.output_dt);
  EXPECT_EQ(sa.step, sb.step);
  EXPECT_EQ(sa.max_step, sb.max_step);
  EXPECT_EQ(sa.max_steps, sb.max_steps);
  EXPECT_EQ(sa.max_events, sb.max_events);
  EXPECT_EQ(sa.zeno_events, sb.zeno_events);
  EXPECT_EQ(sa.zeno_window, sb.zeno_window);
  EXPECT_EQ(sa.max_wall_seconds, sb.max_wall_seconds);
  EXPECT_EQ(sa.record_event_states, sb.record_event_states);
}

void ExpectRoundTrip(const Scenario& s) {
  SCOPED_TRACE(s.source_path);
  const Scenario r = parse_scenario(s.resolved_toml, "resolved.toml");
  ExpectSameScenario(s, r);
  EXPECT_EQ(s.resolved_toml, r.resolved_toml);  // the resolved form is a fixed point
}

// Every leaf key of a TOML table, dotted (arrays of tables count as one leaf).
void leaves(const toml::table& t, const std::string& prefix, std::set<std::string>& out) {
  for (auto&& [k, v] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table()) leaves(*v.as_table(), key, out);
    else out.insert(key);
  }
}

// --- the shipped scenario files ----------------------------------------------------------

TEST(ShippedScenarios, Case1) {
  const Scenario s = load_scenario(shipped("paper_case1"));
  EXPECT_EQ(s.name, "paper_case1");
  EXPECT_EQ(s.source_path, shipped("paper_case1"));
  EXPECT_EQ(s.controller.name(), "cffop_fnitsmc");
  EXPECT_EQ(s.reference.name(), "paper_eq46");
  EXPECT_EQ(s.disturbance.name(), "paper_eq47");
  EXPECT_TRUE(s.disturbance.params.records("disturbance.terms").empty());
  EXPECT_EQ(s.plant.joints, 2);
  EXPECT_VEC(fn(s).p1, 2.0, 2.0);
  EXPECT_VEC(s.plant.q0, 0.5, 1.5);
  EXPECT_VEC(s.plant.qd0, 0.0, 0.0);
  EXPECT_VEC(s.plant.tau_max, 30.0, 30.0);
  EXPECT_EQ(s.plant.nominal.m1, 0.5);
  EXPECT_EQ(s.plant.nominal.m2, 1.5);
  EXPECT_EQ(s.plant.nominal.J2, 5.0);
  EXPECT_EQ(s.plant.truth.m1, 0.6);
  EXPECT_EQ(s.plant.truth.m2, 1.8);
  EXPECT_EQ(s.plant.truth.J1, 6.0);
  EXPECT_EQ(s.plant.truth.J2, 6.0);
  EXPECT_EQ(s.plant.truth.l2, 0.8);
  EXPECT_EQ(s.plant.truth.g, 9.8);
  EXPECT_EQ(s.plant.nominal.g, 9.8);
  EXPECT_EQ(fn(s).sigma1, 1.0 / 3.0);
  EXPECT_EQ(fn(s).beta3, 1.0 / 3.0);
  EXPECT_VEC(fn(s).a3, 15.0, 15.0);
  EXPECT_EQ(fn(s).xi_form, models::XiForm::Paper);
  EXPECT_EQ(fn(s).approach, models::ApproachLaw::Cffop);
  EXPECT_EQ(s.solver.t_final, 10.0);
  EXPECT_EQ(s.solver.output_dt, 1e-3);
  EXPECT_EQ(s.solver.mode, settle::solver::Mode::Continuous);
  EXPECT_EQ(s.solver.method, settle::solver::Method::BS23);  // issue 13: the work-precision diagram
  EXPECT_EQ(s.solver.hold_method, settle::solver::Method::DP45);
  EXPECT_EQ(s.solver.rtol, 1e-7);
  EXPECT_FALSE(s.power_zero_events);
}

TEST(ShippedScenarios, Case2WithAso) {
  const Scenario s = load_scenario(shipped("paper_case2_aso"));
  EXPECT_EQ(s.name, "paper_case2_aso");
  EXPECT_EQ(s.controller.name(), "cffop_fnitsmc_nn_aso");
  EXPECT_VEC(fn(s).p1, 8.0, 6.0);
  EXPECT_EQ(s.plant.truth.m1, 0.6);
  EXPECT_EQ(s.plant.truth.J1, 6.0);
  EXPECT_EQ(s.plant.truth.m2, 2.0);
  EXPECT_EQ(s.plant.truth.J2, 6.5);
  EXPECT_EQ(s.plant.nominal.m2, 1.5);
  EXPECT_VEC(s.plant.q0, 0.2, 2.0);
  EXPECT_EQ(fn(s).nodes, 21);
  EXPECT_VEC(fn(s).gamma_W, 100.0, 50.0);
  EXPECT_EQ(fn(s).gamma_c, 10.0);
  EXPECT_EQ(fn(s).gamma_b, 20.0);
  EXPECT_VEC(fn(s).K1, 0.1, 1.1);
  EXPECT_VEC(fn(s).K2, 0.11, 0.11);
  EXPECT_VEC(fn(s).k1, 0.05, 0.05);
  EXPECT_VEC(fn(s).k2, 1.0, 1.0);
  EXPECT_VEC(fn(s).k3, 0.05, 0.05);
  EXPECT_EQ(fn(s).zeta0, 0.005);
  EXPECT_VEC(fn(s).zeta_init, 0.005, 0.005);
  EXPECT_EQ(fn(s).alpha1, 0.8);
  EXPECT_EQ(fn(s).beta1, 1.5);
  EXPECT_EQ(s.disturbance.name(), "paper_eq47");
}

TEST(ShippedScenarios, Case2WithoutAsoDiffersOnlyInController) {
  const Scenario a = load_scenario(shipped("paper_case2_aso"));
  Scenario b = load_scenario(shipped("paper_case2_no_aso"));
  EXPECT_EQ(b.name, "paper_case2_no_aso");
  EXPECT_EQ(b.controller.name(), "cffop_fnitsmc_nn");
  EXPECT_VEC(fn(b).p1, 8.0, 6.0);
  EXPECT_EQ(b.plant.truth.m2, 2.0);
  EXPECT_EQ(fn(b).nodes, 21);
  b.controller.info = a.controller.info;
  b.name = a.name;
  b.description = a.description;
  ExpectSameScenario(a, b);
}

// "Every parameter explicitly, each with a one-line comment, assumed values marked".
TEST(ShippedScenarios, ListEveryResolvedKeyWithAComment) {
  for (const auto& name : kShipped) {
    SCOPED_TRACE(name);
    const Scenario s = load_scenario(shipped(name));
    std::set<std::string> in_file, resolved;
    leaves(toml::parse_file(shipped(name)), "", in_file);
    leaves(toml::parse(s.resolved_toml), "", resolved);
    for (const auto& k : resolved) EXPECT_TRUE(in_file.count(k)) << k << " is not listed in the file";
    for (const auto& k : in_file) EXPECT_TRUE(resolved.count(k)) << k << " is not a resolved key";

    std::ifstream in(shipped(name));
    std::string line;
    int lineno = 0, assumed = 0;
    while (std::getline(in, line)) {
      ++lineno;
      const auto first = line.find_first_not_of(" \t");
      if (first == std::string::npos || line[first] == '#' || line[first] == '[') continue;
      EXPECT_NE(line.find('#'), std::string::npos) << name << ":" << lineno << " has no comment";
      if (line.find("assumed") != std::string::npos) ++assumed;
    }
    EXPECT_GE(assumed, 10) << "assumed values must be marked";
  }
}

// --- defaults ------------------------------------------------------------------------------

TEST(Defaults, EmptyFileGivesTable1) {
  const Scenario s = parse_scenario("", "dir/some_name.toml");
  EXPECT_EQ(s.name, "some_name");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.plant.joints, 2);
  EXPECT_EQ(s.plant.truth.m1, 0.6);   // 1.2 x nominal
  EXPECT_EQ(s.plant.truth.m2, 1.8);
  EXPECT_EQ(s.plant.truth.J1, 6.0);
  EXPECT_EQ(s.plant.truth.l1, 1.0);
  EXPECT_VEC(s.plant.q0, 0.2, 2.0);
  EXPECT_VEC(s.plant.qd0, 0.0, 0.0);
  EXPECT_VEC(s.plant.tau_max, 30.0, 30.0);
  EXPECT_VEC(s.plant.friction.coulomb, 0.0, 0.0);
  EXPECT_EQ(s.reference.name(), "paper_eq46");
  EXPECT_EQ(s.disturbance.name(), "paper_eq47");
  EXPECT_EQ(s.controller.name(), "cffop_fnitsmc");
  EXPECT_VEC(fn(s).p1, 2.0, 2.0);
  EXPECT_VEC(fn(s).r1, 3.0, 3.0);
  EXPECT_VEC(fn(s).r2, 1.3, 1.3);
  EXPECT_VEC(fn(s).eps1, 0.2, 0.2);
  EXPECT_VEC(fn(s).eps2, 0.1, 0.1);
  EXPECT_VEC(fn(s).eps4, 0.1, 0.1);
  EXPECT_VEC(fn(s).a4, 1.0, 1.0);
  EXPECT_EQ(fn(s).alpha4, 2.5);
  EXPECT_EQ(fn(s).omega1, 1.2);
  EXPECT_EQ(fn(s).omega2, 1.5);
  EXPECT_EQ(fn(s).sigma2, 0.5);
  EXPECT_VEC(fn(s).K1, 0.1, 1.1);
  EXPECT_VEC(fn(s).K2, 0.11, 0.11);
  EXPECT_VEC(fn(s).gamma_W, 100.0, 50.0);
  EXPECT_EQ(fn(s).nodes, 21);
  EXPECT_VEC(fn(s).zeta_init, 0.005, 0.005);
  const settle::solver::Options d;
  EXPECT_EQ(s.solver.rtol, d.rtol);
  EXPECT_EQ(s.solver.atol, d.atol);
  EXPECT_EQ(s.solver.t_final, d.t_final);
  EXPECT_EQ(s.solver.output_dt, 1e-3);
  EXPECT_EQ(s.solver.max_steps, d.max_steps);
  EXPECT_EQ(s.solver.zeno_events, d.zeno_events);
}

TEST(Defaults, DerivedFromOtherKeys) {
  const Scenario s = parse_scenario(
      "[plant]\ng = 9.81\n[plant.nominal]\nm2 = 2.5\nJ1 = 4\nl2 = 0.5\n"
      "[controller.aso]\nzeta0 = 0.01\n[solver]\noutput_rate = 0\n",
      "x.toml");
  EXPECT_EQ(s.plant.nominal.g, 9.81);
  EXPECT_EQ(s.plant.truth.g, 9.81);
  EXPECT_EQ(s.plant.truth.m2, 3.0);
  EXPECT_EQ(s.plant.truth.J1, 4.8);
  EXPECT_EQ(s.plant.truth.l2, 0.5);
  EXPECT_VEC(fn(s).zeta_init, 0.01, 0.01);
  EXPECT_EQ(s.solver.output_dt, 0.0);
}

// --- errors: one line, "FILE:LINE: KEY: expected ... (got ...)" ------------------------------

TEST(Errors, UnknownKeySuggestsNearest) {
  EXPECT_EQ(parse_error("[controller]\n\na33 = [1, 2]\n"),
            "x.toml:3: controller.a33: unknown key (did you mean controller.a3?)");
  EXPECT_EQ(parse_error("[contoller]\na3 = [1, 2]\n"),
            "x.toml:2: contoller.a3: unknown key (did you mean controller.a3?)");
  // The same leaf in another table.
  EXPECT_EQ(parse_error("[controller]\nk1 = [1, 2]\n"),
            "x.toml:2: controller.k1: unknown key (did you mean controller.aso.k1, controller.anftsmc.k1 or approach.k1?)");
  EXPECT_EQ(parse_error("[plant]\nm1 = 0.5\n"),
            "x.toml:2: plant.m1: unknown key (did you mean plant.true.m1 or plant.nominal.m1?)");
  EXPECT_EQ(parse_error("zzzqqq = 1\n"),
            "x.toml:1: zzzqqq: unknown key (no similar key; see docs/scenario_keys.md)");
  // The first unknown key in the file is reported.
  EXPECT_EQ(parse_error("[solver]\nrtol = 1e-6\nrtoll = 1\n[controller]\nalpha44 = 1\n"),
            "x.toml:3: solver.rtoll: unknown key (did you mean solver.rtol?)");
  const std::string msg = error_of([] { load_scenario(shipped("paper_case1"), {"controller.nn.gama_W=[1, 1]"}); });
  EXPECT_NE(msg.find("did you mean controller.nn.gamma_W?"), std::string::npos) << msg;
}

TEST(Errors, WrongType) {
  EXPECT_EQ(parse_error("[solver]\nt_final = \"10\"\n"),
            "x.toml:2: solver.t_final: expected a number >= 1e-09 (got string \"10\")");
  EXPECT_EQ(parse_error("[controller.nn]\nnodes = 21.0\n"),
            "x.toml:2: controller.nn.nodes: expected an integer in 2..4096 (got float 21.0)");
  EXPECT_EQ(parse_error("[controller]\na3 = \"15\"\n"),
            "x.toml:2: controller.a3: expected an array of 2 numbers (one per joint) or one number for every joint (got string \"15\")");
  EXPECT_EQ(parse_error("[controller]\na3 = -15\n"), "x.toml:2: controller.a3: expected every element >= 0 (got -15.0)");
  EXPECT_EQ(parse_error("[controller]\np1 = [1, \"2\"]\n"),
            "x.toml:2: controller.p1: expected an array of 2 numbers (got string \"2\" at element 2)");
  EXPECT_EQ(parse_error("[controller]\nkind = 3\n"),
            "x.toml:2: controller.kind: expected one of \"none\", \"cffop_fnitsmc\", \"cffop_fnitsmc_nn\", "
            "\"cffop_fnitsmc_nn_aso\", \"afnitsmc\", \"anftsmc\", \"plugin\" (got integer 3)");
  EXPECT_EQ(parse_error("[solver]\npower_zero_events = 1\n"),
            "x.toml:2: solver.power_zero_events: expected true or false (got integer 1)");
  EXPECT_EQ(parse_error("controller = 5\n"), "x.toml:1: controller: expected a table (got integer 5)");
  EXPECT_EQ(parse_error("[solver]\nmode = \"rk5\"\n"),
            "x.toml:2: solver.mode: expected one of \"continuous\", \"sampled\", \"rk4\", \"euler\" (got \"rk5\")");
  // Integers are accepted where doubles are expected.
  EXPECT_EQ(parse_scenario("[solver]\nt_final = 3\n", "x.toml").solver.t_final, 3.0);
}

TEST(Errors, WrongLength) {
  EXPECT_EQ(parse_error("[controller]\np1 = [1, 2, 3]\n"),
            "x.toml:2: controller.p1: expected an array of 2 numbers (got array of 3 elements)");
  EXPECT_EQ(parse_error("[plant]\nq0 = [0.1]\n"),
            "x.toml:2: plant.q0: expected an array of 2 numbers (got array of 1 element)");
  EXPECT_EQ(parse_error("[plant]\njoints = 3\n"), "x.toml:2: plant.joints: expected 2 for plant.model = \"two_link\" (got 3)");
  EXPECT_EQ(parse_error("[plant]\njoints = 9\n"), "x.toml:2: plant.joints: expected an integer in 1..8 (got 9)");
}

TEST(Errors, NonFinite) {
  EXPECT_EQ(parse_error("[controller]\na3 = [nan, 1]\n"),
            "x.toml:2: controller.a3: expected finite numbers (got nan at element 1)");
  EXPECT_EQ(parse_error("[plant]\nq0 = [0.1,\n  -inf]\n"),
            "x.toml:3: plant.q0: expected finite numbers (got -inf at element 2)");
  EXPECT_EQ(parse_error("[plant]\ng = inf\n"), "x.toml:2: plant.g: expected a finite number > 0 (got inf)");
  EXPECT_EQ(parse_error("[controller.nn]\nW0 = nan\n"), "x.toml:2: controller.nn.W0: expected a finite number (got nan)");
}

TEST(Errors, Ranges) {
  EXPECT_EQ(parse_error("[controller]\nsigma2 = 1.5\n"),
            "x.toml:2: controller.sigma2: expected a number in (0, 1) (got 1.5)");
  EXPECT_EQ(parse_error("[controller]\nomega1 = 0.9\n"),
            "x.toml:2: controller.omega1: expected a number >= 1 (got 0.9)");
  EXPECT_EQ(parse_error("[controller]\nr1 = [3, -1]\n"),
            "x.toml:2: controller.r1: expected every element >= 0 (got -1.0 at element 2)");
  EXPECT_EQ(parse_error("[controller]\np1 = [0, 1]\n"),
            "x.toml:2: controller.p1: expected every element > 0 (got 0.0 at element 1)");
  EXPECT_EQ(parse_error("[controller.aso]\nbeta1 = 1\n"),
            "x.toml:2: controller.aso.beta1: expected a number > 1 (got 1.0)");
  EXPECT_EQ(parse_error("[controller.nn]\nc_max = -3\n"),
            "x.toml:2: controller.nn.c_max: expected a number > controller.nn.c_min = -2.0 (got -3.0)");
  EXPECT_EQ(parse_error("[plant]\ntau_max = [30, 0]\n"),
            "x.toml:2: plant.tau_max: expected every element > 0 (got 0.0 at element 2)");
  EXPECT_EQ(parse_error("[solver]\nzeno_events = 1\n"),
            "x.toml:2: solver.zeno_events: expected an integer >= 2 (got 1)");
  // sigma1 = sigma2/(2 - sigma2) is a claim to verify, not a load error.
  EXPECT_EQ(fn(parse_scenario("[controller]\nsigma1 = 0.4\n", "x.toml")).sigma1, 0.4);
}

TEST(Errors, RequiredByKind) {
  EXPECT_EQ(parse_error("[reference]\nkind = \"constant\"\n"),
            "x.toml:2: reference.value: expected an array of 2 numbers, required by reference.kind = \"constant\" "
            "(got nothing)");
  EXPECT_EQ(parse_error("[reference]\nkind = \"step\"\ninitial = [0, 0]\nfinal = [1, 1]\n"),
            "x.toml:2: reference.step_time: expected a number >= 0, required by reference.kind = \"step\" (got nothing)");
  EXPECT_EQ(parse_error("[disturbance]\nkind = \"sinusoids\"\n"),
            "x.toml:2: disturbance.terms: expected an array of [[disturbance.terms]] tables with keys joint, "
            "amplitude, omega, phase, required by disturbance.kind = \"sinusoids\" (got nothing)");
  // Keys of other kinds are allowed (and unused).
  const Scenario s = parse_scenario("[reference]\nkind = \"constant\"\nvalue = [1, 2]\namplitude = [0, 0]\n", "x.toml");
  EXPECT_EQ(s.reference.name(), "constant");
  EXPECT_VEC(s.reference.params.vec("reference.value"), 1.0, 2.0);
}

TEST(Errors, DisturbanceTerms) {
  const std::string head = "[disturbance]\nkind = \"sinusoids\"\n[[disturbance.terms]]\n";
  const Scenario s = parse_scenario(head + "joint = 2\namplitude = 1.5\nomega = 3\n"
                                           "[[disturbance.terms]]\njoint = 1\namplitude = 2\nomega = 1\nphase = 0.5\n",
                                    "x.toml");
  ASSERT_EQ(s.disturbance.terms(2).size(), 2u);
  EXPECT_EQ(s.disturbance.terms(2)[0].joint, 1);  // 1-based in the file, 0-based in memory
  EXPECT_EQ(s.disturbance.terms(2)[0].amplitude, 1.5);
  EXPECT_EQ(s.disturbance.terms(2)[0].phase, 0.0);
  EXPECT_EQ(s.disturbance.terms(2)[1].joint, 0);
  EXPECT_EQ(s.disturbance.terms(2)[1].phase, 0.5);
  ExpectRoundTrip(s);
  EXPECT_EQ(parse_error(head + "joint = 3\namplitude = 1\nomega = 1\n"),
            "x.toml:4: disturbance.terms[1].joint: expected an integer in 1..2 (got 3)");
  EXPECT_EQ(parse_error(head + "joint = 1\namp = 1\nomega = 1\n"),
            "x.toml:5: disturbance.terms[1].amp: unknown key (did you mean disturbance.terms[1].amplitude?)");
  EXPECT_EQ(parse_error(head + "joint = 1\namplitude = 1\n"),
            "x.toml:3: disturbance.terms[1].omega: expected a number, required in every [[disturbance.terms]] "
            "(got nothing)");
}

TEST(Errors, TomlSyntax) {
  const std::string msg = parse_error("[solver]\nrtol = [1, 2\natol = 3\n");
  EXPECT_EQ(msg.rfind("x.toml:3:1: TOML syntax error: ", 0), 0u) << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
}

TEST(Errors, MissingFileAndDirectory) {
  EXPECT_EQ(error_of([] { load_scenario("/nonexistent/dir/x.toml"); }),
            "/nonexistent/dir/x.toml: cannot read scenario file (No such file or directory)");
  const std::string dir = source("data/scenarios");
  EXPECT_EQ(error_of([&] { load_scenario(dir); }), dir + ": cannot read scenario file (Is a directory)");
}

// --- --set overrides ------------------------------------------------------------------------

TEST(Overrides, AppliedBeforeValidation) {
  const Scenario s = load_scenario(shipped("paper_case1"), {"controller.a3=[20,20]", "solver.t_final = 2.5",
                                                            "controller.xi_form=\"continuous\""});
  EXPECT_VEC(fn(s).a3, 20.0, 20.0);
  EXPECT_EQ(s.solver.t_final, 2.5);
  EXPECT_EQ(fn(s).xi_form, models::XiForm::Continuous);
  EXPECT_NE(s.resolved_toml.find("a3 = [ 20.0, 20.0 ]"), std::string::npos) << s.resolved_toml;
  // Inserting a key absent from the file, into a table absent from the file.
  const Scenario e = parse_scenario("", "x.toml", {"controller.nn.nodes=5", "controller.nn.nodes=7"});
  EXPECT_EQ(fn(e).nodes, 7);  // the last override wins
  // A whole array of terms.
  const Scenario d = parse_scenario("", "x.toml", {"disturbance.kind=\"sinusoids\"",
                                                   "disturbance.terms=[{joint=2, amplitude=1, omega=4}]"});
  ASSERT_EQ(d.disturbance.terms(2).size(), 1u);
  EXPECT_EQ(d.disturbance.terms(2)[0].joint, 1);
  EXPECT_EQ(d.disturbance.terms(2)[0].omega, 4.0);
  ExpectRoundTrip(s);
}

TEST(Overrides, BadOverridesRejected) {
  EXPECT_EQ(parse_error("", {"controller.a3=\"x\""}),
            "--set controller.a3: expected an array of 2 numbers (one per joint) or one number for every joint (got string \"x\")");
  EXPECT_EQ(parse_error("", {"controller.a3=[1, 2, 3]"}),
            "--set controller.a3: expected an array of 2 numbers (got array of 3 elements)");
  EXPECT_EQ(parse_error("", {"controller.sigma2=1.5"}), "--set controller.sigma2: expected a number in (0, 1) (got 1.5)");
  EXPECT_EQ(parse_error("", {"controller.a33=[1, 2]"}), "--set controller.a33: unknown key (did you mean controller.a3?)");
  EXPECT_EQ(parse_error("", {"controller.a3"}),
            "--set controller.a3: expected dotted.key=value with the value in TOML syntax (got no '=')");
  EXPECT_EQ(parse_error("", {"controller.nn=3"}),
            "--set controller.nn: expected a key, not a table (set its keys one at a time, e.g. controller.nn.nodes)");
  const std::string syntax = parse_error("", {"controller.a3=[1,"});
  EXPECT_EQ(syntax.rfind("--set controller.a3: expected a value in TOML syntax", 0), 0u) << syntax;
  EXPECT_EQ(parse_error("", {"controller.a3=[1, 2]\nx = 3"}),
            "--set controller.a3: expected a single TOML value (got \"[1, 2]\\nx = 3\")");
  EXPECT_EQ(parse_error("", {"disturbance.kind=\"sinusoids\"", "disturbance.terms=[{joint=1, amplitude=2, omega=\"x\"}]"}),
            "--set disturbance.terms: disturbance.terms[1].omega: expected a number (got string \"x\")");
  // The file's own errors still carry file:line when an override is present.
  EXPECT_EQ(parse_error("[controller]\nsigma2 = 2\n", {"controller.a3=[1, 2]"}),
            "x.toml:2: controller.sigma2: expected a number in (0, 1) (got 2.0)");
}

// --- resolved TOML and the schema -------------------------------------------------------------

TEST(Resolved, RoundTripIsIdentical) {
  for (const auto& name : kShipped) ExpectRoundTrip(load_scenario(shipped(name)));
  ExpectRoundTrip(parse_scenario("", "empty.toml"));
  ExpectRoundTrip(parse_scenario(
      "[reference]\nkind = \"step\"\ninitial = [0.1, 0.2]\nfinal = [1, 2]\nstep_time = 0.7\n"
      "[solver]\nmode = \"rk4\"\nmethod = \"adams\"\noutput_rate = 3\npower_zero_events = true\n"
      "[controller]\nkind = \"none\"\napproach = \"power\"\nsigma1 = 0.1\n",
      "x.toml"));
  ExpectRoundTrip(parse_scenario(
      "[reference]\nkind = \"sinusoid\"\noffset = [1, 1]\namplitude = [0.1, 0.2]\nomega = [1, 2]\nphase = [0, 0.3]\n"
      "[plant.friction]\ncoulomb = [0.3, 0.1]\n",
      "x.toml"));
}

TEST(Resolved, EveryResolvedKeyIsInTheSchemaAndTheDocs) {
  std::set<std::string> schema;
  for (const auto& [key, doc] : settle::data::schema_keys()) {
    EXPECT_TRUE(schema.insert(key).second) << "duplicate " << key;
    EXPECT_FALSE(doc.empty()) << key;
    EXPECT_EQ(doc.find('\n'), std::string::npos) << key;
  }
  std::set<std::string> resolved;
  leaves(toml::parse(load_scenario(shipped("paper_case2_aso")).resolved_toml), "", resolved);
  for (const auto& k : resolved) EXPECT_TRUE(schema.count(k)) << k;

  std::ifstream in(source("docs/scenario_keys.md"));
  ASSERT_TRUE(in) << "docs/scenario_keys.md";
  std::stringstream ss;
  ss << in.rdbuf();
  for (const auto& k : schema) EXPECT_NE(ss.str().find("`" + k + "`"), std::string::npos) << k << " is not documented";
}

}  // namespace

// Found in review: quoted dotted keys, control bytes in messages, integer upper bounds,
// output grids too fine, inputs that are not regular files.
TEST(Errors, SetUnderABuiltInKeyIsUnknownNotAPluginKey) {
  // controller.NAME.KEY may be a plugin's key, checked once the plugin loads; but not under a
  // built-in key such as controller.p1 (found in review).
  const std::string e = parse_error("", {"controller.p1.x=1"});
  EXPECT_EQ(e.rfind("--set controller.p1.x: unknown key", 0), 0u) << e;
}

TEST(Errors, QuotedDottedKeyIsRejected) {
  EXPECT_EQ(parse_error("\"plant.g\" = -5.0\n"),
            "x.toml:1: plant.g: expected an unquoted key such as plant.g (got the quoted key \"plant.g\")");
  EXPECT_EQ(parse_error("[plant]\n\"nominal.m1\" = 1.0\n"),
            "x.toml:2: plant.nominal.m1: expected an unquoted key such as plant.nominal.m1 (got the quoted key \"nominal.m1\")");
}

TEST(Errors, ControlBytesAreEscapedInMessages) {
  const std::string e = parse_error("[solver]\nmode = \"\\u001b[31mX\"\n");
  EXPECT_EQ(e.find('\x1b'), std::string::npos) << e;
  EXPECT_NE(e.find("\\u001b[31mX"), std::string::npos) << e;
}

TEST(Errors, IntegerAboveItsRangeNamesTheRange) {
  EXPECT_EQ(parse_error("[controller.nn]\nnodes = 9999999999\n"),
            "x.toml:2: controller.nn.nodes: expected an integer in 2..4096 (got 9999999999)");
}

TEST(Errors, OutputGridTooFineIsRejectedAtItsKey) {
  EXPECT_EQ(parse_error("[solver]\noutput_rate = 1e10\n"),
            "x.toml:2: solver.output_rate: expected a rate giving at most 1e8 output rows over t_final = 10.0 s (got 10000000000.0)");
  EXPECT_EQ(parse_error("[solver]\nt_final = 1e-320\n"),
            "x.toml:2: solver.t_final: expected a number >= 1e-09 (got 1e-320)");
}

TEST(Errors, NonRegularFileIsRejected) {
  try {
    settle::data::load_scenario("/dev/zero");
    FAIL() << "no error";
  } catch (const settle::data::InputError& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: cannot read scenario file (not a regular file)");
  }
}

// A per-joint key takes one number for every joint, as MATLAB users write a gain; the resolved
// scenario records it expanded, and it loads as the array does.
TEST(Scenario, AScalarForAPerJointKeyAppliesToEveryJoint) {
  const Scenario a = parse_scenario("[controller]\na3 = 20.0\n", "x.toml");
  const Scenario b = parse_scenario("[controller]\na3 = [20.0, 20.0]\n", "x.toml");
  EXPECT_EQ(a.resolved_toml, b.resolved_toml);
  EXPECT_NE(a.resolved_toml.find("a3 = [ 20.0, 20.0 ]"), std::string::npos) << a.resolved_toml;
  // Integers too, and through --set; a fixed-length vector (not per joint) still wants its array.
  const Scenario c = parse_scenario("", "x.toml", {"controller.a3=20"});
  EXPECT_EQ(c.resolved_toml, b.resolved_toml);
  EXPECT_NE(parse_error("[controller.anftsmc]\ngamma = 2.0\n").find("controller.anftsmc.gamma: expected an array of 3 numbers (got float 2.0)"),
            std::string::npos);
}

// The resolved scenario prints every number in the shortest form that reads back exactly, and
// reads back to the same scenario.
TEST(Scenario, ResolvedNumbersAreTheShortestThatRoundTrip) {
  for (const auto& name : kShipped) {
    const Scenario s = load_scenario(shipped(name));
    // No float with a run of 0s or 9s before its last digit (0.20000000000000001).
    EXPECT_FALSE(std::regex_search(s.resolved_toml, std::regex(R"(\.[0-9]*(0{6,}|9{6,})[1-9])"))) << name << ":\n" << s.resolved_toml;
    const Scenario again = parse_scenario(s.resolved_toml, "resolved.toml");
    EXPECT_EQ(again.resolved_toml, s.resolved_toml) << name;
  }
  // Arrays of tables and strings that need quoting read back too.
  const Scenario terms = parse_scenario(
      "[scenario]\nname = \"it's \\\"quoted\\\" \\u00e9\"\n[disturbance]\nkind = \"sinusoids\"\n"
      "[[disturbance.terms]]\njoint = 1\namplitude = 0.1\nomega = 3.0\n[[disturbance.terms]]\njoint = 2\namplitude = 2.5\nomega = 0.7\nphase = 0.3\n",
      "x.toml");
  const Scenario terms_again = parse_scenario(terms.resolved_toml, "resolved.toml");
  EXPECT_EQ(terms_again.resolved_toml, terms.resolved_toml);
  EXPECT_EQ(terms_again.name, "it's \"quoted\" \u00e9");
  EXPECT_NE(terms.resolved_toml.find("[[disturbance.terms]]"), std::string::npos) << terms.resolved_toml;
  EXPECT_NE(terms.resolved_toml.find("amplitude = 0.1\n"), std::string::npos) << terms.resolved_toml;
  const Scenario p = parse_scenario("[controller]\neps1 = [0.2, 0.1]\n[plant]\ng = 9.8\n", "x.toml");
  EXPECT_NE(p.resolved_toml.find("eps1 = [ 0.2, 0.1 ]"), std::string::npos) << p.resolved_toml;
  EXPECT_NE(p.resolved_toml.find("g = 9.8\n"), std::string::npos) << p.resolved_toml;
  // Every double survives: the shortest form is exact, not rounded.
  const double hard[] = {0.1 + 0.2, 1.0 / 3.0, 5e-324, 1.7976931348623157e308, 1e-9, 123456789.0};
  for (double x : hard) {
    const Scenario q = parse_scenario(fmt::format("[plant]\ng = {:.17g}\n", x), "x.toml");
    EXPECT_EQ(q.plant.nominal.g, x);
    EXPECT_EQ(parse_scenario(q.resolved_toml, "r.toml").plant.nominal.g, x) << q.resolved_toml;
  }
}
