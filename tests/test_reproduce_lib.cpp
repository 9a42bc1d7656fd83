// The reproduction's library (verify/reproduce.hpp) without running anything: the
// experiment list, and the verdicts decided from typed outcomes.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "models/params.hpp"
#include "verify/reproduce.hpp"

namespace {

using namespace settle;

// An approach-law outcome that ran to its end with the given reaching time.
reproduce::Outcome law(const std::string& fig, const std::string& name, double t_reach) {
  reproduce::Outcome o;
  o.e.group = fig;
  o.e.label = name;
  o.e.mode = "continuous";
  o.status = "ok";
  o.t_reach = t_reach;
  return o;
}

std::string figure3(const std::vector<reproduce::Outcome>& all) {
  for (const auto& v : reproduce::verdicts(all, false))
    if (v.paper == "Figure 3") return v.verdict;
  return "missing";
}

TEST(ReproduceLibrary, TwentySevenExperimentsFromTheRegistryLists) {
  const auto e = reproduce::experiments(false);
  EXPECT_EQ(e.size(), 2 * models::kReachingLaws.size() + 5 * 3);
  std::set<std::string> ids;
  for (const auto& x : e) EXPECT_TRUE(ids.insert(x.id).second) << x.id;
  for (const auto& x : reproduce::experiments(true))
    if (x.group == "case1" || x.group == "case2")
      EXPECT_NE(std::find(x.overrides.begin(), x.overrides.end(), "solver.t_final=2.0"), x.overrides.end()) << x.id;
}

TEST(ReproduceLibrary, Figure3IsDecidedByTheReachingTimes) {
  std::vector<reproduce::Outcome> all;
  double t = 2.0;
  for (const auto& l : models::kReachingLaws) all.push_back(law("fig3", l, l == "cffop" ? 1.0 : (t += 0.1)));
  EXPECT_EQ(figure3(all), "supported");  // CFFOP reaches s = 0 first
  all[1].t_reach = 0.5;                   // another law is faster
  EXPECT_EQ(figure3(all), "not supported");
  all[1].t_reach = 1.0;                   // a tie counts against the claim
  EXPECT_EQ(figure3(all), "not supported");
  all[0].status = "solver_failure";       // CFFOP's run did not complete: nothing to rank
  EXPECT_EQ(figure3(all), "not checked");
}

}  // namespace
