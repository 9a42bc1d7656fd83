// settle campaign (issue 16) against independent truth: tabulated Clopper-Pearson bounds, the
// approach law's closed-form reaching times and the failure set they imply, the samplers'
// defining properties, bit-identical tables on any threads, shards and after a resume or an
// interrupt, and bad input as one line naming the key.
#include <gtest/gtest.h>

#include <boost/random/sobol.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include <fmt/format.h>

#include "campaign/falsify.hpp"
#include "campaign/run.hpp"
#include "campaign/sampling.hpp"
#include "cli_helpers.hpp"
#include "models/approach_law.hpp"
#include "verify/checks.hpp"

using namespace settle;
using namespace settle::campaign;
namespace fs = std::filesystem;

namespace {

const std::string kApproach = std::string(SETTLE_SOURCE_DIR) + "/data/campaigns/approach_reaching.toml";

fs::path scratch() { return settle_test::scratch_dir("campaign"); }

// A campaign file in the scratch directory over the shipped approach-law scenario.
std::string write_campaign(const std::string& name, const std::string& body) {
  const fs::path p = scratch() / (name + ".toml");
  std::ofstream(p) << "[campaign]\nbase = \"" << SETTLE_SOURCE_DIR << "/data/scenarios/approach_fig3.toml\"\n" << body;
  return p.string();
}

// The map of the approach law's reaching time over (s(0), rho2): its claim's boundary has a
// closed form.
const std::string kMap = R"([[input]]
key = "approach.s0"
low = 0.5
high = 4.0
[[input]]
key = "approach.rho2"
low = 0.5
high = 2.0
[[claim]]
name = "reaches_by_0.9s"
kind = "settles_by"
by = 0.9
)";

Results run_all(const Spec& spec, const std::string& out, int threads, Shard shard = {}, std::size_t max = 0) {
  Results r(spec);
  RunOptions o;
  o.threads = threads;
  o.shard = shard;
  o.max_samples = max;
  run(spec, r, out, o);
  return r;
}

}  // namespace

TEST(Campaign, ClopperPearsonMatchesTabulatedBounds) {
  double lo, hi, one;
  // 0 of 10 at 95 %: [0, 1 - 0.025^(1/10)] two-sided, 1 - 0.05^(1/10) one-sided.
  clopper_pearson(0, 10, 0.95, &lo, &hi, &one);
  EXPECT_EQ(lo, 0.0);
  EXPECT_NEAR(hi, 0.3085, 5e-5);
  EXPECT_NEAR(one, 1 - std::pow(0.05, 0.1), 1e-9);
  // 5 of 20 and 3 of 50 at 95 % (the exact interval's standard tables).
  clopper_pearson(5, 20, 0.95, &lo, &hi, &one);
  EXPECT_NEAR(lo, 0.0866, 5e-5);
  EXPECT_NEAR(hi, 0.4910, 5e-5);
  clopper_pearson(3, 50, 0.95, &lo, &hi, &one);
  EXPECT_NEAR(lo, 0.0125, 5e-5);
  EXPECT_NEAR(hi, 0.1655, 5e-5);
  // 10 of 10 mirrors 0 of 10.
  clopper_pearson(10, 10, 0.95, &lo, &hi, &one);
  EXPECT_NEAR(lo, 1 - 0.3085, 5e-5);
  EXPECT_EQ(hi, 1.0);
  // Zero failures in 100: the rule of three's exact form, at 95 % and 99 %.
  clopper_pearson(0, 100, 0.95, &lo, &hi, &one);
  EXPECT_NEAR(one, 1 - std::pow(0.05, 0.01), 1e-9);
  clopper_pearson(0, 100, 0.99, &lo, &hi, &one);
  EXPECT_NEAR(one, 1 - std::pow(0.01, 0.01), 1e-9);
}

TEST(Campaign, SamplersHaveTheirDefiningProperties) {
  // Latin hypercube: in every input, each of the n strata holds exactly one sample.
  {
    const Spec spec = load_spec(write_campaign("lhs", R"(
[sampling]
method = "latin_hypercube"
samples = 50
seed = 3
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
[[input]]
key = "approach.rho1"
distribution = "log_uniform"
low = 0.5
high = 2.0
)"));
    const Design d(spec);
    for (std::size_t j = 0; j < 2; ++j) {
      std::set<long> strata;
      for (std::size_t i = 0; i < 50; ++i) {
        const double u = d.unit(i)[j];
        ASSERT_GT(u, 0.0);
        ASSERT_LT(u, 1.0);
        strata.insert(static_cast<long>(std::floor(u * 50)));
      }
      EXPECT_EQ(strata.size(), 50u);
    }
    for (std::size_t i = 0; i < 50; ++i) {
      const auto x = d.values(i);
      EXPECT_GE(x[1], 0.5);
      EXPECT_LE(x[1], 2.0);
    }
    // Deterministic in (seed, i): a second design gives the same points.
    const Design again(spec);
    for (std::size_t i = 0; i < 50; ++i) EXPECT_EQ(d.unit(i), again.unit(i));
  }
  // Sobol: sample i is point i of Boost's sequence, whichever sample is asked first.
  {
    const Spec spec = load_spec(write_campaign("sobol", R"(
[sampling]
method = "sobol"
samples = 64
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
[[input]]
key = "approach.rho2"
distribution = "truncated_normal"
mean = 1.0
sd = 0.5
low = 0.2
high = 1.5
)"));
    const Design d(spec);
    boost::random::sobol seq(2);
    for (std::size_t i = 0; i < 64; ++i) {
      const double a = static_cast<double>(seq()) * 0x1p-64, b = static_cast<double>(seq()) * 0x1p-64;
      const auto u = d.unit(i);
      EXPECT_EQ(u[0], a) << i;
      EXPECT_EQ(u[1], b) << i;
      const auto x = d.values(i);
      EXPECT_GE(x[1], 0.2);
      EXPECT_LE(x[1], 1.5);
    }
    EXPECT_EQ(d.unit(0)[0], 0.5);  // Boost skips the leading zero point
    EXPECT_NEAR(d.values(0)[0], 2.25, 1e-15);
  }
  // Grid: the product of the points, the ends included, the last input fastest.
  {
    const Spec spec = load_spec(write_campaign("grid", R"(
[sampling]
method = "grid"
points = 3
[[input]]
key = "approach.s0"
low = 1.0
high = 3.0
[[input]]
key = "approach.rho1"
low = 0.5
high = 1.5
points = 5
)"));
    ASSERT_EQ(spec.samples, 15u);
    const Design d(spec);
    EXPECT_EQ(d.values(0), (std::vector<double>{1.0, 0.5}));
    EXPECT_EQ(d.values(4), (std::vector<double>{1.0, 1.5}));
    EXPECT_EQ(d.values(5), (std::vector<double>{2.0, 0.5}));
    EXPECT_EQ(d.values(14), (std::vector<double>{3.0, 1.5}));
  }
  // A normal input's quantile: the median at u = 1/2, mean + sd at Phi(1).
  Input n;
  n.distribution = Distribution::Normal;
  n.mean = 2.0;
  n.sd = 0.5;
  EXPECT_NEAR(n.from_unit(0.5), 2.0, 1e-15);
  EXPECT_NEAR(n.from_unit(0.8413447460685429), 2.5, 1e-12);
}

// Every sample's settling time of |s| into 1e-6 is the closed form of the CFFOP law from its
// s(0) (to the output spacing of 1e-4 s), and the claim "reaches by 1.2 s" fails on exactly
// the samples whose closed-form time exceeds 1.2 s.
TEST(Campaign, ApproachReachingTimesAreTheClosedFormAndTheFailureSetIsExact) {
  const Spec spec = load_spec(kApproach);
  ASSERT_EQ(spec.claims.size(), 2u);
  const Results r = run_all(spec, (scratch() / "approach.h5").string(), 2);
  ASSERT_EQ(r.completed(), r.n);
  std::size_t expected_failures = 0, near_edge = 0;
  for (std::size_t i = 0; i < r.n; ++i) {
    const data::Scenario sc = spec.scenario({r.x[i]});
    const double T = models::law_travel_time(sc.approach, std::abs(sc.approach.s0), spec.s_band);
    const double measured = r.measure[4][i];
    EXPECT_GE(measured, T - 1e-9) << "sample " << i << " s0 " << r.x[i];
    EXPECT_LE(measured, T + 1.0001e-4) << "sample " << i << " s0 " << r.x[i];
    if (std::abs(T - 1.2) < 2e-4) ++near_edge;
    if (T > 1.2) ++expected_failures;
    EXPECT_DOUBLE_EQ(r.robustness[i * 2], 1.2 - measured);
    EXPECT_EQ(r.robustness[i * 2 + 1], 1.0);
  }
  ASSERT_EQ(near_edge, 0u) << "a sample sits on the claim's edge: move the claim";
  const auto stats = claim_stats(spec, r);
  EXPECT_EQ(stats[0].failures, expected_failures);
  EXPECT_GT(expected_failures, 10u);  // the box straddles the edge: the test can fail
  EXPECT_LT(expected_failures, r.n - 10);
  EXPECT_EQ(stats[1].failures, 0u);
  // The file holds the same table and statistics.
  const Loaded f = read_file((scratch() / "approach.h5").string());
  EXPECT_EQ(f.state, "complete");
  EXPECT_TRUE(f.results.same_table(r));
}

// An adaptive map of the approach law over (s(0), rho2), whose claim "reaches 1e-3 by 0.9 s"
// has a closed-form boundary: every point run is classified as the closed form says, every
// coarse cell the boundary crosses is refined down to the finest spacing along it, and the
// cells away from it are not.
TEST(Campaign, AdaptiveMapRefinesExactlyWhereTheClosedFormBoundaryRuns) {
  const Spec spec = load_spec(write_campaign("map", R"(
set = ["solver.output_rate=10000.0", "solver.rtol=1e-9", "solver.atol=1e-12"]
[sampling]
method = "adaptive_grid"
points = 5
levels = 2
[measures]
s_band = 1e-3
)" + kMap));
  ASSERT_EQ(spec.lattice(), 17u);
  const Results r = run_all(spec, (scratch() / "map.h5").string(), 2);
  const Design d(spec);
  auto exact_holds = [&](std::size_t i) {
    const auto x = d.values(i);
    const data::Scenario sc = spec.scenario(x);
    return models::law_travel_time(sc.approach, std::abs(sc.approach.s0), spec.s_band) <= 0.9;
  };
  std::size_t run_points = 0;
  for (std::size_t i = 0; i < r.n; ++i) {
    if (!r.done[i]) continue;
    ++run_points;
    const double T = models::law_travel_time(spec.scenario(d.values(i)).approach, std::abs(d.values(i)[0]), spec.s_band);
    if (std::abs(T - 0.9) > 2e-4) {
      EXPECT_EQ(r.robustness[i] >= 0, exact_holds(i)) << "point " << i;
    }
  }
  EXPECT_LT(run_points, r.n / 2);  // adaptive: far fewer than the 289 of the full lattice
  // Every finest cell whose corners the closed form classifies differently was run at its
  // corners (the boundary was followed down to the finest spacing).
  const std::size_t m = 17;
  std::size_t crossed = 0;
  for (std::size_t ix = 0; ix + 1 < m; ++ix)
    for (std::size_t iy = 0; iy + 1 < m; ++iy) {
      const std::size_t c[4] = {ix * m + iy, (ix + 1) * m + iy, ix * m + iy + 1, (ix + 1) * m + iy + 1};
      const bool k = exact_holds(c[0]);
      if (exact_holds(c[1]) == k && exact_holds(c[2]) == k && exact_holds(c[3]) == k) continue;
      ++crossed;
      for (std::size_t p : c) EXPECT_TRUE(r.done[p]) << "cell (" << ix << ", " << iy << ") on the boundary, corner " << p;
    }
  EXPECT_GT(crossed, 5u);
  EXPECT_EQ(read_file((scratch() / "map.h5").string()).state, "complete");
  // --max-samples is one budget for the whole map: 10 samples, then the rest on resume, to the
  // same table.
  Results part = run_all(spec, (scratch() / "map_part.h5").string(), 2, {}, 10);
  EXPECT_EQ(part.completed(), 10u);
  EXPECT_EQ(read_file((scratch() / "map_part.h5").string()).state, "partial");
  RunOptions o;
  EXPECT_EQ(run(spec, part, (scratch() / "map_part.h5").string(), o), "complete");
  EXPECT_TRUE(part.same_table(r));
}

// Every check a claim may name runs on a sample (a misspelt id list once made valid ones be
// refused and invalid ones fail every sample).
TEST(Campaign, EverySingleRunCheckIsAClaimThatRuns) {
  std::string claims;
  for (const auto& id : single_run_checks()) claims += "[[claim]]\nname = \"" + id + "\"\nkind = \"check\"\nid = \"" + id + "\"\n";
  const Spec spec = load_spec(write_campaign("checks", "[sampling]\nsamples = 2\n[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n" + claims));
  ASSERT_EQ(spec.claims.size(), single_run_checks().size());
  ASSERT_GE(spec.claims.size(), 8u);
  for (const auto& c : verify::check_catalog())
    EXPECT_EQ(std::count(single_run_checks().begin(), single_run_checks().end(), c.id), c.single_run ? 1 : 0) << c.id;
  const Results r = run_all(spec, (scratch() / "checks.h5").string(), 1);
  for (std::size_t i = 0; i < r.n; ++i) EXPECT_EQ(r.status[i], 0) << r.message[i];
}

// Theorem 1 per sample, against its own arithmetic: V1(0) = (s(0)'s(0) + zeta(0)'zeta(0))/2 from a
// separate run's rows, eq 36's bound V1(0)^(1-lambda)/(kappa (1-lambda)) written out with
// Table 1's alpha1 = 0.8 (lambda = 0.9) and kappa = 2^0.9 min(K2, k1) for each sample's k1, V1's
// reaching time between the rows that bracket the band, eta at least the rows' own supremum, and
// the claim's margin; kappa = 0 gives no bound (the claim does not apply); a run shorter than the
// bound that has not reached the band decides nothing, one longer fails by its overrun.
TEST(Campaign, TheoremOneMeasuresAreEq36FromEachSamplesOwnStart) {
  const std::string base = std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case2_aso.toml";
  auto campaign = [&](const std::string& name, const std::string& set, const std::string& body) {
    const fs::path p = scratch() / (name + ".toml");
    std::ofstream(p) << "[campaign]\nbase = \"" << base << "\"\nset = [" << set << "]\n" << body
                     << "[[claim]]\nname = \"within_eq36\"\nkind = \"reaches_by_eq36\"\n";
    return load_spec(p.string());
  };
  const Spec spec = campaign("th1", "\"solver.t_final=3.0\", \"solver.output_rate=200.0\"",
                             "[sampling]\nsamples = 3\n[[input]]\nkey = \"plant.q0\"\ncomponent = 1\nlow = 0.19\nhigh = 0.21\n"
                             "[[input]]\nkey = \"controller.aso.k1\"\nlow = 0.02\nhigh = 0.08\n");
  const Results r = run_all(spec, (scratch() / "th1.h5").string(), 2);
  const std::size_t reach = measure_column("reach_v1"), bound = measure_column("bound_eq36"), eta = measure_column("eta");
  const double band = spec.v1_band;
  ASSERT_EQ(band, 1e-4);  // verify's reaching.band
  for (std::size_t i = 0; i < r.n; ++i) {
    SCOPED_TRACE(i);
    ASSERT_EQ(r.status[i], 0) << r.message[i];
    const double k1 = r.x[i * r.d + 1];
    const data::RunResult run = data::simulate(spec.scenario({r.x[i * r.d], k1}));
    const verify::View v = verify::make_view(run);
    const data::Channel *V = v.get("V1"), *Vd = v.get("V1_dot"), *sv = v.get("s"), *z = v.get("zeta");
    ASSERT_TRUE(V && Vd && sv && z);
    const double s0 = verify::View::at(*sv, 0, 0), s1 = verify::View::at(*sv, 0, 1);
    const double V0 = 0.5 * (s0 * s0 + s1 * s1) + 0.5 * (0.005 * 0.005 + 0.005 * 0.005);  // zeta(0) = zeta0 (1, 1)
    EXPECT_NEAR(verify::View::at(*V, 0), V0, 1e-14 * V0);
    const double kappa = std::pow(2.0, 0.9) * std::min(0.11, k1);
    EXPECT_NEAR(r.measure[bound][i], spec.base.solver.t0 + std::pow(V0, 0.1) / (kappa * 0.1), 1e-9);
    // The located reaching time lies between the last row above the band and the row after it.
    const double t_reach = r.measure[reach][i];
    ASSERT_TRUE(std::isfinite(t_reach));
    std::size_t last_above = 0;
    for (std::size_t k = 0; k < v.rows(); ++k)
      if (verify::View::at(*V, k) > band) last_above = k;
    ASSERT_GT(last_above, 0u);
    ASSERT_LT(last_above + 1, v.rows());
    EXPECT_GE(t_reach, (*v.t)[last_above] - 1e-6);
    EXPECT_LE(t_reach, (*v.t)[last_above + 1] + 1e-6);
    double sup = -INFINITY;
    for (std::size_t k = 0; k < v.rows(); ++k)
      sup = std::max(sup, verify::View::at(*Vd, k) + kappa * std::pow(verify::View::at(*V, k), 0.9));
    EXPECT_GE(r.measure[eta][i], sup - 1e-6 * std::abs(sup));
    EXPECT_EQ(r.robustness[i * r.claims], r.measure[bound][i] - t_reach);
  }
  // Where eq 36's hypothesis holds (data/campaigns/case2_eq36_exact.toml): verify's own check
  // reaching.theorem1 passes as a claim, and its margin is the one reaches_by_eq36 computes
  // from the campaign's measures.
  {
    const Spec exact = load_spec(std::string(SETTLE_SOURCE_DIR) + "/data/campaigns/case2_eq36_exact.toml");
    std::string set;
    for (const auto& o : exact.base_overrides) {
      std::string q;
      for (char ch : o) q += ch == '"' ? std::string("\\\"") : std::string(1, ch);
      set += (set.empty() ? "\"" : ", \"") + q + "\"";
    }
    const Spec both = campaign("th1_check", set,
                               "[sampling]\nsamples = 2\n[[input]]\nkey = \"plant.q0\"\ncomponent = 1\nlow = 0.15\nhigh = 0.25\n"
                               "[[claim]]\nname = \"th1\"\nkind = \"check\"\nid = \"reaching.theorem1\"\n");
    const Results rt = run_all(both, (scratch() / "th1_check.h5").string(), 2);
    for (std::size_t i = 0; i < rt.n; ++i) {
      ASSERT_EQ(rt.status[i], 0) << rt.message[i];
      EXPECT_LE(rt.measure[eta][i], 0.0);
      const double by_check = rt.robustness[i * rt.claims + 0], by_eq36 = rt.robustness[i * rt.claims + 1];
      EXPECT_GT(by_check, 0);
      EXPECT_NEAR(by_check, by_eq36, 1e-9);
    }
  }
  // k1 = 0: kappa = 0, eq 36 gives no bound, and the claim does not apply.
  const Spec none = campaign("th1_k0", "\"solver.t_final=0.5\", \"controller.aso.k1=[0.0, 0.0]\"",
                             "[sampling]\nsamples = 1\n[[input]]\nkey = \"plant.q0\"\ncomponent = 1\nlow = 0.19\nhigh = 0.21\n");
  const Results rn = run_all(none, (scratch() / "th1_k0.h5").string(), 1);
  EXPECT_TRUE(std::isnan(rn.measure[bound][0]));
  EXPECT_TRUE(std::isnan(rn.robustness[0]));
  EXPECT_EQ(claim_stats(none, rn)[0].evaluated, 0u);
  // V1 still outside its band at the end: undecided before the bound (Table 1: about 60 s),
  // a failure by the overrun after it (k1 = K2 = 50: a bound of a few hundredths of a second).
  const std::string far = "[sampling]\nsamples = 1\n[[input]]\nkey = \"plant.q0\"\ncomponent = 1\nlow = 0.5\nhigh = 0.6\n";
  const Spec early = campaign("th1_early", "\"solver.t_final=0.05\"", far);
  const Results re = run_all(early, (scratch() / "th1_early.h5").string(), 1);
  ASSERT_EQ(re.measure[reach][0], INFINITY);
  EXPECT_GT(re.measure[bound][0], 0.05);
  EXPECT_TRUE(std::isnan(re.robustness[0]));
  const Spec late = campaign("th1_late", "\"solver.t_final=0.5\", \"controller.aso.k1=[50.0, 50.0]\", \"controller.aso.K2=[50.0, 50.0]\"", far);
  const Results rl = run_all(late, (scratch() / "th1_late.h5").string(), 1);
  ASSERT_EQ(rl.status[0], 0) << rl.message[0];
  ASSERT_EQ(rl.measure[reach][0], INFINITY);
  ASSERT_LT(rl.measure[bound][0], 0.5);
  EXPECT_EQ(rl.robustness[0], rl.measure[bound][0] - 0.5);
}

// Every shipped campaign loads as it is (a renamed key or claim kind would break one silently).
TEST(Campaign, EveryShippedCampaignLoads) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(SETTLE_SOURCE_DIR) / "data" / "campaigns")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(load_spec(e.path().string()));
    ++n;
  }
  EXPECT_GE(n, 9u);
}

// Every measure of the table has its row in docs/campaign.md (the list is measures(), one place).
TEST(Campaign, EveryMeasureIsDocumented) {
  std::ifstream in(fs::path(SETTLE_SOURCE_DIR) / "docs" / "campaign.md");
  ASSERT_TRUE(in);
  const std::string docs((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& m : measures())
    EXPECT_NE(docs.find(std::string("`") + m.name + "`"), std::string::npos) << m.name << " has no row in docs/campaign.md";
}

// An input may be a field of an array of tables: the whole array becomes one override, the
// other entries and fields as the base has them.
TEST(Campaign, AnInputMayBeAFieldOfAnArrayOfTables) {
  const fs::path p = scratch() / "terms.toml";
  std::ofstream(p) << "[campaign]\nbase = \"" << SETTLE_SOURCE_DIR << "/data/scenarios/paper_case1.toml\"\n"
                   << "set = [\"disturbance.kind=\\\"sinusoids\\\"\", \"disturbance.terms=[{joint=1, amplitude=2.0, omega=1.0}, "
                      "{joint=2, amplitude=0.5, omega=3.0, phase=0.25}]\"]\n"
                   << "[[input]]\nkey = \"disturbance.terms[1].amplitude\"\nlow = 0.0\nhigh = 10.0\n";
  const Spec spec = load_spec(p.string());
  const data::Scenario sc = spec.scenario({3.5});
  bool found = false;
  EXPECT_EQ(data::resolved_numbers(sc, "disturbance.terms[1].amplitude", &found), std::vector<double>{3.5});
  EXPECT_EQ(data::resolved_numbers(sc, "disturbance.terms[1].omega", &found), std::vector<double>{3.0});
  EXPECT_EQ(data::resolved_numbers(sc, "disturbance.terms[1].phase", &found), std::vector<double>{0.25});
  EXPECT_EQ(data::resolved_numbers(sc, "disturbance.terms[0].amplitude", &found), std::vector<double>{2.0});
  EXPECT_EQ(data::resolved_numbers(sc, "disturbance.terms[1].joint", &found), std::vector<double>{2.0});
}

// A truncated normal far in its tail: finite values inside the bounds at u = 0 and u = 1.
TEST(Campaign, ATruncatedNormalFarInItsTailStaysFinite) {
  Input t;
  t.distribution = Distribution::TruncatedNormal;
  t.mean = 0;
  t.sd = 1;
  t.low = 9;
  t.high = 12;
  for (double u : {0.0, 1e-9, 0.5, 1 - 1e-9, 1.0}) {
    const double x = t.from_unit(u);
    EXPECT_TRUE(std::isfinite(x)) << u;
    EXPECT_GE(x, 9.0);
    EXPECT_LE(x, 12.0);
  }
}

// The approach law's reaching time grows with |s(0)|: the worst start in [0.5, 4] for "reaches
// by 1.2 s" is s(0) = 4, with robustness 1.2 - T(4) in closed form. The search must find it; Monte
// Carlo on the same budget cannot do better; the counterexample is a scenario that loads.
TEST(Campaign, FalsificationFindsTheClosedFormWorstCase) {
  const Spec spec = load_spec(kApproach);
  ASSERT_TRUE(spec.falsify.present);
  const Falsification f = falsify(spec, 2);
  ASSERT_FALSE(f.interrupted);
  ASSERT_NE(f.search.worst, SearchTrace::kNone);
  EXPECT_EQ(f.search.size(), spec.falsify.budget);
  EXPECT_EQ(f.monte_carlo.size(), f.search.size());
  const data::Scenario at4 = spec.scenario({4.0});
  const double worst = 1.2 - models::law_travel_time(at4.approach, 4.0, spec.s_band);
  EXPECT_NEAR(f.search.x[f.search.worst], 4.0, 1e-3);
  EXPECT_NEAR(f.search.robustness[f.search.worst], worst, 2e-4);
  EXPECT_GE(f.monte_carlo.robustness[f.monte_carlo.worst], f.search.robustness[f.search.worst] - 1e-4);
  EXPECT_LT(f.search.first_violation, f.search.size());
  // The phases end by their budgets (NLopt's wrapper would report any other exception as a failure).
  EXPECT_EQ(f.search.stop_reason.find("failure"), std::string::npos) << f.search.stop_reason;
  EXPECT_NE(f.search.stop_reason.find("MAXEVAL"), std::string::npos) << f.search.stop_reason;
  // Every simulation of the search lies in the box, and each robustness is the closed form's.
  for (std::size_t k = 0; k < f.search.size(); ++k) {
    const double s0 = f.search.x[k];
    ASSERT_GE(s0, 0.5);
    ASSERT_LE(s0, 4.0);
    const double T = models::law_travel_time(spec.scenario({s0}).approach, s0, spec.s_band);
    EXPECT_NEAR(f.search.robustness[k], 1.2 - T, 1.0001e-4) << k;
  }
  const std::string toml = (scratch() / "counter.toml").string();
  std::ofstream(toml) << counterexample_toml(spec, f);
  const data::Scenario c = data::load_scenario(toml);
  EXPECT_NEAR(c.approach.s0, 4.0, 1e-3);
  write_falsification((scratch() / "f.h5").string(), spec, f);
  EXPECT_TRUE(fs::exists(scratch() / "f.h5"));
}

TEST(Campaign, TheTableIsTheSameOnAnyThreadsShardsAndAfterAResume) {
  const std::string path = write_campaign("det", R"(
[sampling]
method = "monte_carlo"
samples = 40
seed = 11
[measures]
s_band = 1e-3
[[input]]
key = "approach.s0"
distribution = "truncated_normal"
mean = 2.0
sd = 1.0
low = 0.2
high = 4.0
[[input]]
key = "approach.rho2"
distribution = "log_uniform"
low = 0.5
high = 2.0
[[claim]]
kind = "settles_by"
by = 1.0
)");
  const Spec spec = load_spec(path);
  const Results one = run_all(spec, (scratch() / "t1.h5").string(), 1);
  const Results two = run_all(spec, (scratch() / "t2.h5").string(), 2);
  EXPECT_TRUE(one.same_table(two));
  // Two shards, each on its own, merged.
  run_all(spec, (scratch() / "s0.h5").string(), 1, {0, 2});
  run_all(spec, (scratch() / "s1.h5").string(), 2, {1, 2});
  const Results merged = merge(spec, {(scratch() / "s0.h5").string(), (scratch() / "s1.h5").string()});
  EXPECT_TRUE(one.same_table(merged));
  // A shard given twice, or a file of another campaign, is refused.
  EXPECT_THROW(merge(spec, {(scratch() / "s0.h5").string(), (scratch() / "s0.h5").string()}), data::InputError);
  const Spec other = load_spec(kApproach);
  EXPECT_THROW(results_for(other, read_file((scratch() / "t1.h5").string()), "t1.h5"), data::InputError);
  // 15 samples now, the rest after reading the file back.
  const std::string part = (scratch() / "part.h5").string();
  Results first = run_all(spec, part, 2, {}, 15);
  EXPECT_EQ(first.completed(), 15u);
  const Loaded f = read_file(part);
  EXPECT_EQ(f.state, "partial");
  Results resumed = results_for(spec, f, part);
  RunOptions o;
  o.threads = 2;
  EXPECT_EQ(run(spec, resumed, part, o), "complete");
  EXPECT_TRUE(one.same_table(resumed));
  EXPECT_TRUE(one.same_table(read_file(part).results));
}

// SIGINT leaves a complete, resumable file; --resume continues it to the table of an
// uninterrupted run.
TEST(CampaignCli, InterruptedCampaignResumesToTheSameTable) {
  const std::string path = write_campaign("sigint", R"(
[sampling]
method = "latin_hypercube"
samples = 1000
seed = 5
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
[[claim]]
kind = "error_after"
after = 1.0
max = 1e-3
)");
  const std::string full = (scratch() / "full.h5").string(), cut = (scratch() / "cut.h5").string();
  const auto a = settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + full + " -q");
  ASSERT_EQ(a.code, 0) << a.text;
  const int code = settle_test::run_interrupted({"campaign", path, "-o", cut, "-q", "--threads", "1"}, 1200);
  const Spec spec = load_spec(path);
  if (code == 130) {
    const Loaded f = read_file(cut);
    EXPECT_EQ(f.state, "interrupted");
    EXPECT_LT(f.results.completed(), f.results.n);
  } else {
    ASSERT_EQ(code, 0) << "exit code of the interrupted run";  // finished before the signal
  }
  const auto b = settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + cut + " -q --resume");
  ASSERT_EQ(b.code, 0) << b.text;
  EXPECT_TRUE(read_file(full).results.same_table(read_file(cut).results));
  // Two shards from the command line, merged there.
  const std::string s0 = (scratch() / "c0.h5").string(), s1 = (scratch() / "c1.h5").string(), m = (scratch() / "cm.h5").string();
  for (const auto& [k, out] : {std::pair{"0/2", s0}, std::pair{"1/2", s1}}) {
    const auto r = settle_test::sh(settle_test::bin() + " campaign " + path + " --shard " + k + " -o " + out + " -q");
    ASSERT_EQ(r.code, 0) << r.text;
  }
  const auto mr = settle_test::sh(settle_test::bin() + " campaign " + path + " merge " + s0 + " " + s1 + " -o " + m);
  ASSERT_EQ(mr.code, 0) << mr.text;
  EXPECT_TRUE(read_file(full).results.same_table(read_file(m).results));
  EXPECT_EQ(read_file(m).state, "complete");
  // --resume refuses another campaign's file.
  const auto c = settle_test::sh(settle_test::bin() + " campaign " + kApproach + " -o " + cut + " -q --resume");
  EXPECT_EQ(c.code, 2) << c.text;
  EXPECT_NE(c.text.find("written for another campaign"), std::string::npos) << c.text;
}

// Two MPI ranks (rank 0 coordinating and working, rank 1 working; samples handed out one at a
// time) give the table of one thread. As root, mpirun needs --allow-run-as-root, and on 2 cores
// --oversubscribe; Open MPI's own allocations are not the suite's leaks.
TEST(CampaignCli, TwoMpiRanksGiveTheTableOfOneThread) {
  const std::string path = write_campaign("mpi", R"(
[sampling]
method = "sobol"
samples = 48
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
[[input]]
key = "approach.rho1"
low = 0.5
high = 1.5
[[claim]]
kind = "settles_by"
signal = "s"
by = 1.0
)");
  const std::string one = (scratch() / "one.h5").string(), ranks = (scratch() / "ranks.h5").string();
  const auto a = settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + one + " -q --threads 1");
  ASSERT_EQ(a.code, 0) << a.text;
  const auto b = settle_test::sh("ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -n 2 " + settle_test::bin() +
                                 " campaign " + path + " -o " + ranks);
  ASSERT_EQ(b.code, 0) << b.text;
  EXPECT_NE(b.text.find("(2 ranks)"), std::string::npos) << b.text;
  const Loaded r = read_file(ranks);
  EXPECT_EQ(r.state, "complete");
  EXPECT_TRUE(read_file(one).results.same_table(r.results));
  // An adaptive map: the ranks wait between its levels and run each level's points; the same
  // points, the same table.
  const std::string map = write_campaign("mpi_map", R"(
[sampling]
method = "adaptive_grid"
points = 5
levels = 2
)" + kMap);
  const std::string map_one = (scratch() / "map_one.h5").string(), map_ranks = (scratch() / "map_ranks.h5").string();
  const auto ma = settle_test::sh(settle_test::bin() + " campaign " + map + " -o " + map_one + " -q --threads 1 --no-figures");
  ASSERT_EQ(ma.code, 0) << ma.text;
  const auto mb = settle_test::sh("ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -n 2 " + settle_test::bin() +
                                  " campaign " + map + " -o " + map_ranks + " -q --no-figures");
  ASSERT_EQ(mb.code, 0) << mb.text;
  const Loaded m1 = read_file(map_one), m2 = read_file(map_ranks);
  EXPECT_EQ(m2.state, "complete");
  EXPECT_GT(m1.results.completed(), 25u);  // refined beyond level 0's 5 x 5
  EXPECT_TRUE(m1.results.same_table(m2.results));
  // A bad file is refused on every rank, once, with exit 2 and no hang.
  const auto c = settle_test::sh("ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -n 2 " + settle_test::bin() +
                                 " campaign " + path + " --shard 3/2 -o " + (scratch() / "never.h5").string());
  EXPECT_NE(c.code, 0) << c.text;
  EXPECT_NE(c.text.find("--shard"), std::string::npos) << c.text;
  EXPECT_FALSE(fs::exists(scratch() / "never.h5"));
}

// The figures and the self-contained report of a map: the map, the ECDF and the histograms
// (PNG and SVG), and one HTML file with every claim's statistics and the figures inside it.
TEST(CampaignCli, AMapDrawsItsFiguresAndASelfContainedReport) {
  const std::string path = write_campaign("figs", R"(
set = ["solver.output_rate=1000.0"]
[sampling]
method = "adaptive_grid"
points = 4
levels = 1
[measures]
s_band = 1e-3
)" + kMap);
  const std::string out = (scratch() / "figs.h5").string();
  const auto r = settle_test::sh("MPLBACKEND=Agg " + settle_test::bin() + " campaign " + path + " -o " + out + " -q");
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* f : {"figs.map.png", "figs.map.svg", "figs.ecdf.png", "figs.hist.png", "figs.html"})
    EXPECT_TRUE(fs::exists(scratch() / f)) << f << "\n" << r.text;
  const std::string page = settle_test::slurp(scratch() / "figs.html");
  EXPECT_NE(page.find("reaches_by_0.9s"), std::string::npos);
  EXPECT_NE(page.find("Clopper-Pearson"), std::string::npos);
  EXPECT_EQ(page.find("src=\"figs."), std::string::npos) << "the report must not link its figures: it embeds them";
  std::size_t embedded = 0;
  for (std::size_t at = page.find("data:image/png;base64,"); at != std::string::npos; at = page.find("data:image/png;base64,", at + 1)) ++embedded;
  EXPECT_EQ(embedded, 3u);
  // The claims table of the report is the file's.
  const Loaded f = read_file(out);
  const auto stats = claim_stats(load_spec(path), f.results);
  EXPECT_NE(page.find(fmt::format("{}/{}", stats[0].failures, stats[0].evaluated)), std::string::npos);
}

TEST(CampaignCli, BadInputIsOneLineNamingTheKeyAndWritesNothing) {
  struct Bad {
    const char* body;
    const char* key;
  };
  const Bad cases[] = {
      {"[[input]]\nkey = \"approach.s9\"\nlow = 0\nhigh = 1\n", "input.key"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 2\nhigh = 1\n", "input.high"},
      {"[[input]]\nkey = \"approach.s0\"\ndistribution = \"normal\"\nmean = 1\nsd = 0\n", "input.sd"},
      {"[[input]]\nkey = \"approach.s0\"\ndistribution = \"log_uniform\"\nlow = -1\nhigh = 1\n", "input.low"},
      {"[[input]]\nkey = \"approach.s0\"\ndistribution = \"cauchy\"\n", "input.distribution"},
      {"[sampling]\nsamples = 100000000\nmax_memory_mb = 1\n[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n", "sampling.samples"},
      {"[sampling]\nmethod = \"grid\"\n[[input]]\nkey = \"approach.s0\"\ndistribution = \"normal\"\nmean = 1\nsd = 1\n", "input.distribution"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[[claim]]\nkind = \"check\"\nid = \"numerics.self_convergence\"\n", "claim.id"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[[claim]]\nkind = \"error_after\"\nafter = 99\nmax = 1\n", "claim.after"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\nspread = 3\n", "input.spread"},
      {"[[input]]\nkey = \"approach.law\"\nlow = 1\nhigh = 2\n", "input.key"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[falsify]\nalgorithm = \"LN_BOBYQA\"\n", "falsify.algorithm"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[falsify]\nclaim = \"nope\"\n", "falsify.claim"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[[claim]]\nkind = \"reaches_by_eq36\"\n", "claim.kind"},
      {"[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n[[claim]]\nkind = \"settles_within\"\n", "claim.kind"},
  };
  int k = 0;
  for (const auto& c : cases) {
    SCOPED_TRACE(c.body);
    const std::string path = write_campaign("bad" + std::to_string(k++), c.body);
    const std::string out = (scratch() / "bad.h5").string();
    const auto r = settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + out + " -q");
    EXPECT_EQ(r.code, 2) << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << r.text;
    EXPECT_NE(r.text.find(path), std::string::npos) << r.text;
    EXPECT_NE(r.text.find(c.key), std::string::npos) << r.text;
    EXPECT_FALSE(fs::exists(out));
  }
  // An output that cannot be written is refused before any simulation.
  const auto od = settle_test::sh(settle_test::bin() + " campaign " + kApproach + " -o /nonexistent_dir/c.h5");
  EXPECT_EQ(od.code, 2) << od.text;
  EXPECT_NE(od.text.find("cannot write the output there"), std::string::npos) << od.text;
  // --falsify needs a [falsify] table.
  const std::string plain = write_campaign("nofalsify", "[[input]]\nkey = \"approach.s0\"\nlow = 1\nhigh = 2\n");
  const auto nf = settle_test::sh(settle_test::bin() + " campaign " + plain + " --falsify -o " + (scratch() / "nf.h5").string());
  EXPECT_EQ(nf.code, 2) << nf.text;
  EXPECT_NE(nf.text.find("falsify"), std::string::npos) << nf.text;
  EXPECT_FALSE(fs::exists(scratch() / "nf.h5"));
  const auto s = settle_test::sh(settle_test::bin() + " campaign " + kApproach + " --shard 2/2 -o " + (scratch() / "x.h5").string());
  EXPECT_EQ(s.code, 2) << s.text;
  EXPECT_NE(s.text.find("--shard"), std::string::npos) << s.text;
}

namespace {
// A slow machine, injected: every reading of the wall clock is one second after the last on
// this thread, so a run's "wall time" is the number of readings it made (one per integrator
// return: output rows and events), whatever the real machine does.
thread_local double g_fake_seconds = 0;
double slow_clock() { return g_fake_seconds += 1.0; }
}  // namespace

// A number that depends on wall time is a wrong answer: a sample that the wall clock stops
// is undecided (NaN measures and robustness, counted apart), and every other sample's row is
// the unlimited run's bit for bit, on two threads.
TEST(Campaign, AWallLimitedSampleIsUndecidedAndTheRestUnchanged) {
  const std::string body = R"(
[sampling]
method = "latin_hypercube"
samples = 24
seed = 3
[measures]
s_band = 1e-3
[[input]]
key = "approach.rho1"
distribution = "log_uniform"
low = 0.2
high = 5.0
[[claim]]
name = "reaches_by_1s"
kind = "settles_by"
by = 1.0
[[claim]]
name = "runs"
kind = "status_ok"
)";
  // The runs end at the located band |s| = 1e-3, so that a smaller rho1 makes a longer run,
  // with more output rows, and more readings of the clock.
  const std::string set = "set = [\"approach.band=1e-3\", \"solver.output_rate=100.0\"";
  const Spec free = load_spec(write_campaign("wall_free", set + "]\n" + body));
  const Spec limited = load_spec(write_campaign("wall_limited", set + ", \"solver.max_wall_seconds=100.0\"]\n" + body));
  const Results a = run_all(free, (scratch() / "wall_free.h5").string(), 1);
  solver::set_wall_clock(slow_clock);
  const Results b = run_all(limited, (scratch() / "wall_limited.h5").string(), 2);
  solver::set_wall_clock(nullptr);
  std::size_t undecided = 0;
  const auto wall = static_cast<std::int8_t>(solver::Status::WallLimit);
  auto same = [](double x, double y) { return std::memcmp(&x, &y, sizeof x) == 0; };
  for (std::size_t i = 0; i < a.n; ++i) {
    ASSERT_TRUE(a.done[i] && b.done[i]) << i;
    EXPECT_NE(a.status[i], wall) << i;
    if (b.status[i] == wall) {
      ++undecided;
      for (std::size_t c = 0; c < b.claims; ++c) EXPECT_TRUE(std::isnan(b.robustness[i * b.claims + c])) << i;
      for (const auto& m : b.measure)
        for (std::size_t j = 0; j < m.size() / b.n; ++j) EXPECT_TRUE(std::isnan(m[i * (m.size() / b.n) + j])) << i;
      continue;
    }
    EXPECT_EQ(a.status[i], b.status[i]) << i;
    for (std::size_t c = 0; c < a.claims; ++c) EXPECT_TRUE(same(a.robustness[i * a.claims + c], b.robustness[i * b.claims + c])) << i;
    for (std::size_t m = 0; m < a.measure.size(); ++m)
      for (std::size_t k = 0; k < a.measure[m].size() / a.n; ++k) {
        const std::size_t at = i * (a.measure[m].size() / a.n) + k;
        EXPECT_TRUE(same(a.measure[m][at], b.measure[m][at])) << measures()[m].name << " " << i;
      }
  }
  // The slow clock stops some samples, not all: the test decides something either way.
  EXPECT_GT(undecided, 0u);
  EXPECT_LT(undecided, a.n);
  // The claims: the decided samples counted as the unlimited run counts them, the undecided
  // apart, and the bound that counts them as failures at least the decided one.
  const auto sa = claim_stats(free, a), sb = claim_stats(limited, b);
  for (std::size_t c = 0; c < sa.size(); ++c) {
    EXPECT_EQ(sa[c].undecided, 0u);
    EXPECT_EQ(sb[c].undecided, undecided);
    std::size_t evaluated = 0, failures = 0;
    for (std::size_t i = 0; i < a.n; ++i) {
      const double r = a.robustness[i * a.claims + c];
      if (b.status[i] == wall || std::isnan(r)) continue;
      ++evaluated;
      failures += r < 0;
    }
    EXPECT_EQ(sb[c].evaluated, evaluated);
    EXPECT_EQ(sb[c].failures, failures);
    double lo, hi, one, lo_u, hi_u, one_u;
    clopper_pearson(failures, evaluated, free.confidence, &lo, &hi, &one);
    clopper_pearson(failures + undecided, evaluated + undecided, free.confidence, &lo_u, &hi_u, &one_u);
    EXPECT_EQ(sb[c].upper_one_sided, one);
    EXPECT_EQ(sb[c].upper_if_failed, one_u);
    EXPECT_GT(sb[c].upper_if_failed, sb[c].upper_one_sided);
  }
  // The terminal summary says so.
  EXPECT_NE(summary_table(limited, b).find(fmt::format("{} undecided", undecided)), std::string::npos);
}

// One --resume syntax for campaign and tune: --resume FILE continues FILE (written back to it,
// or to -o), --resume alone continues the -o file, a resume with nothing to resume is an
// error, and the message that stops a run gives the exact command that continues it.
TEST(CampaignCli, ResumeTakesTheFileToContinueAndSaysHow) {
  const std::string path = write_campaign("resume_forms", R"(
[sampling]
method = "latin_hypercube"
samples = 12
seed = 5
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
)");
  const std::string full = (scratch() / "rf_full.h5").string(), part = (scratch() / "rf_part.h5").string(),
                    other = (scratch() / "rf_other.h5").string();
  ASSERT_EQ(settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + full + " -q --no-figures").code, 0);
  const auto p = settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + part + " -q --no-figures --max-samples 5");
  ASSERT_EQ(p.code, 0) << p.text;
  const std::string cmd = "settle campaign " + path + " --resume " + part;
  EXPECT_NE(p.text.find("continue with: " + cmd), std::string::npos) << p.text;
  // The printed command, as printed (settle's path in place of the word), finishes the table.
  const auto r = settle_test::sh(settle_test::bin() + cmd.substr(6) + " -q --no-figures");
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_TRUE(read_file(full).results.same_table(read_file(part).results));
  // --resume FILE -o OTHER: read FILE, write OTHER.
  ASSERT_EQ(settle_test::sh(settle_test::bin() + " campaign " + path + " -o " + other + " -q --no-figures --max-samples 4").code, 0);
  const std::string moved = (scratch() / "rf_moved.h5").string();
  const auto m = settle_test::sh(settle_test::bin() + " campaign " + path + " --resume " + other + " -o " + moved + " -q --no-figures");
  ASSERT_EQ(m.code, 0) << m.text;
  EXPECT_TRUE(read_file(full).results.same_table(read_file(moved).results));
  EXPECT_EQ(read_file(other).results.completed(), 4u);  // the file resumed from is left as it was
  // Nothing to resume: an error, and no fresh run into the default file.
  const fs::path here = scratch() / "rf_cwd";
  fs::create_directories(here);
  const auto none = settle_test::sh("cd " + here.string() + " && " + settle_test::bin() + " campaign " + path + " -q --no-figures --resume");
  EXPECT_EQ(none.code, 2) << none.text;
  EXPECT_NE(none.text.find("campaign.h5: no such file: there is nothing to resume"), std::string::npos) << none.text;
  EXPECT_FALSE(fs::exists(here / "campaign.h5"));
}

// Progress into a log: a line at every further 10 % of the samples (never more often, however
// fast they come), and the last line always.
TEST(Campaign, ProgressIntoALogIsThrottledAndEndsWithTheLastLine) {
  const Spec spec = load_spec(write_campaign("progress", R"(
[sampling]
method = "latin_hypercube"
samples = 40
seed = 2
[[input]]
key = "approach.s0"
low = 0.5
high = 4.0
)"));
  Results r(spec);
  RunOptions o;
  o.threads = 2;
  o.progress_seconds = 1e9;  // time never makes a line here: only the fraction and the end do
  o.progress_fraction = 0.1;
  std::vector<std::string> lines;
  std::mutex mu;
  o.progress = [&](const std::string& s) {
    std::lock_guard<std::mutex> lock(mu);
    lines.push_back(s);
  };
  ASSERT_EQ(run(spec, r, (scratch() / "progress.h5").string(), o), "complete");
  ASSERT_FALSE(lines.empty());
  EXPECT_LE(lines.size(), 11u);  // at most one per 10 % and the last
  EXPECT_GE(lines.size(), 3u);   // and the 10 % lines do come (the coordinator may see several at once)
  EXPECT_NE(lines.back().find("40/40 samples"), std::string::npos) << lines.back();
  // Without a fraction and with a long period, the last line alone.
  Results r2(spec);
  o.progress_fraction = 0;
  lines.clear();
  ASSERT_EQ(run(spec, r2, (scratch() / "progress2.h5").string(), o), "complete");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines.back().find("40/40 samples"), std::string::npos) << lines.back();
}
