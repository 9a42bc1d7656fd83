// The printed numbers are held to their digits (tests/golden/, written by
// tools/update_golden.sh): every shipped scenario's metric rows as `settle simulate` prints
// them, and the tables of `settle reproduce --quick` (tests/test_reproduce.cpp). A change that
// moves one fails here; regenerating the golden files is a decision the commit must explain.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/cli_helpers.hpp"

namespace {

using settle_test::bin;
using settle_test::sh;

struct Golden {
  std::string scenario, sets, rows;
};

std::vector<Golden> load() {
  std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/tests/golden/shipped_metrics.tsv");
  std::vector<Golden> out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, '\t');) c.push_back(x);
    c.resize(3);
    out.push_back({c[0], c[1], c[2]});
  }
  return out;
}

TEST(Golden, EveryShippedScenarioPrintsItsRecordedDigits) {
  const auto all = load();
  ASSERT_GE(all.size(), 10u);
  for (const auto& g : all) {
    std::string args;
    std::stringstream ss(g.sets);
    for (std::string s; ss >> s;) args += " --set '" + s + "'";
    const auto r = sh(bin() + " simulate " + SETTLE_SOURCE_DIR + "/data/scenarios/" + g.scenario + ".toml" + args + " < /dev/null");
    ASSERT_EQ(r.code, 0) << g.scenario << g.sets << "\n" << r.text;
    std::string rows;
    std::istringstream lines(r.text);
    for (std::string l; std::getline(lines, l);)
      for (const char* p : {"IAE", "ITAE", "ISV", "peak", "time saturated", "integral"})
        if (l.rfind(p, 0) == 0) {
          rows += (rows.empty() ? "" : "\x1f") + l;
          break;
        }
    EXPECT_EQ(rows, g.rows) << g.scenario << " " << g.sets;
  }
}

}  // namespace
