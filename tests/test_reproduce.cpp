// settle reproduce through the real executable: --quick produces a complete index.html whose
// every link resolves, with the tables, figures and a verified run per experiment; an
// interruption or a bad --out leaves what was there before.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include <nlohmann/json.hpp>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using namespace settle_test;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("settle_reproduce_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::size_t lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST(Reproduce, QuickWritesACompleteIndexWhoseLinksResolve) {
  const fs::path d = scratch("quick"), out = d / "r";
  const auto r = sh(bin() + " reproduce --quick --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.text;
  // A progress line per experiment, and the verdict lines.
  EXPECT_NE(r.text.find("reproduce [27/27] case2 · cffop_fnitsmc_nn · rk4"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("Figure 3 "), std::string::npos);
  EXPECT_NE(r.text.find("Figure 16"), std::string::npos);
  // Nothing left beside the output.
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().filename(), "r") << e.path();

  const std::string html = slurp(out / "index.html");
  ASSERT_FALSE(html.empty());
  // Every href and src is a file in the output (or an anchor on the page).
  const std::regex link(R"((?:href|src)="([^"]*)\")");
  std::set<std::string> files, anchors;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator(); ++it) {
    const std::string target = (*it)[1];
    ASSERT_FALSE(target.empty());
    EXPECT_EQ(target.find("://"), std::string::npos) << "no external resource: " << target;
    if (target[0] == '#') anchors.insert(target.substr(1));
    else files.insert(target);
  }
  for (const auto& f : files) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  for (const auto& a : anchors) EXPECT_NE(html.find("id=\"" + a + "\""), std::string::npos) << a;
  // Each paper figure has its section, verdict and settle's figure (PNG and SVG).
  for (const char* f : {"fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11", "fig12", "fig13", "fig14",
                        "fig15", "fig16", "modes_case1", "modes_case2"}) {
    EXPECT_TRUE(files.count(std::string("figures/") + f + ".png")) << f;
    EXPECT_TRUE(files.count(std::string("figures/") + f + ".svg")) << f;
    EXPECT_EQ(slurp(out / "figures" / (std::string(f) + ".png")).substr(1, 3), "PNG") << f;
    EXPECT_NE(slurp(out / "figures" / (std::string(f) + ".svg")).find("<svg"), std::string::npos) << f;
  }
  std::size_t verdicts = 0;
  for (const char* v : {">supported<", ">not supported<", ">partly supported<", ">not checked<"}) {
    for (std::size_t p = html.find(v); p != std::string::npos; p = html.find(v, p + 1)) ++verdicts;
  }
  EXPECT_EQ(verdicts, 2u * 8u) << "8 paper claims, each in the summary table and in its section";
  EXPECT_NE(html.find("Assumptions this reproduction rests on"), std::string::npos);
  EXPECT_NE(html.find("controller.afnitsmc.gamma"), std::string::npos) << "the gains of every controller";
  EXPECT_NE(html.find("assumed"), std::string::npos);
  // One verified run per experiment: 12 approach-law runs and 5 arm controllers x 3 modes.
  const auto man = nlohmann::json::parse(slurp(out / "manifest.json"));
  ASSERT_EQ(man["experiments"].size(), 27u);
  for (const auto& e : man["experiments"]) {
    EXPECT_TRUE(e["ran"].get<bool>()) << e["id"];
    EXPECT_TRUE(files.count(e["report"].get<std::string>())) << e["id"];
    EXPECT_TRUE(fs::is_regular_file(out / e["run"].get<std::string>())) << e["id"];
    EXPECT_TRUE(fs::is_regular_file(out / e["id"].get<std::string>() / "report.json")) << e["id"];
  }
  // Every report is valid against the project's own schema (the schema's controller and
  // method lists once drifted from the registry's, and 6 of the 27 failed).
  std::string reports;
  for (const auto& e : man["experiments"]) reports += " " + (out / e["id"].get<std::string>() / "report.json").string();
  const auto valid = sh("for f in" + reports + "; do " + std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR +
                        "/tests/validate_report.py " + SETTLE_SOURCE_DIR + "/verify/report.schema.json $f | grep -v '^valid$' "
                        "| sed \"s|^|$f: |\"; done");
  EXPECT_EQ(valid.text, "") << valid.text;
  // The tables hold their recorded digits (tests/golden/reproduce_quick, tools/update_golden.sh).
  for (const char* t : {"case1_indices", "case2_indices", "approach_laws"})
    EXPECT_EQ(slurp(out / "tables" / (std::string(t) + ".csv")),
              slurp(fs::path(SETTLE_SOURCE_DIR) / "tests/golden/reproduce_quick" / (std::string(t) + ".csv")))
        << t << " moved: if that is intended, run tools/update_golden.sh and say why";
  // The tables: Markdown and CSV, one row per experiment of their group.
  EXPECT_EQ(lines(slurp(out / "tables" / "case1_indices.csv")), 1u + 9u);
  EXPECT_EQ(lines(slurp(out / "tables" / "case2_indices.csv")), 1u + 6u);
  const std::string ap = slurp(out / "tables" / "approach_laws.csv");
  EXPECT_EQ(lines(ap), 1u + 12u);
  // Figure 3's reaching times agree with the exact quadratures (the CSV's rel_error column).
  std::istringstream in(ap);
  std::string row;
  std::getline(in, row);
  int checked = 0;
  while (std::getline(in, row)) {
    std::vector<std::string> c;
    std::stringstream ss(row);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    ASSERT_GE(c.size(), 5u) << row;
    if (c[0] == "fig3" && c[1] != "super_twisting") {
      EXPECT_LT(std::stod(c[4]), 1e-5) << row;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 5);
  fs::remove_all(d);
}

TEST(Reproduce, InterruptedOrBadOutLeavesTheEarlierOutput) {
  const fs::path d = scratch("sigint"), out = d / "r";
  fs::create_directories(out);
  std::ofstream(out / "index.html") << "earlier\n";
  std::ofstream(out / "manifest.json") << "{}\n";  // an earlier reproduction
  EXPECT_EQ(run_interrupted({"reproduce", "--quick", "--out", out.string()}, 1500), 130);
  EXPECT_EQ(slurp(out / "index.html"), "earlier\n");
  for (const auto& e : fs::directory_iterator(d)) EXPECT_EQ(e.path().filename(), "r") << "left behind: " << e.path();
  // --out naming a file: exit 2, the file untouched.
  std::ofstream(d / "file") << "keep\n";
  const auto r = sh(bin() + " reproduce --quick --out " + (d / "file").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(lines(r.text), 1u) << r.text;
  EXPECT_EQ(slurp(d / "file"), "keep\n");
  // A directory that is not a reproduction is never replaced; "." neither.
  fs::create_directories(d / "mine");
  std::ofstream(d / "mine" / "notes.txt") << "mine\n";
  const auto m = sh(bin() + " reproduce --quick --out " + (d / "mine").string() + "/");
  EXPECT_EQ(m.code, 2) << m.text;
  EXPECT_NE(m.text.find("not a settle reproduction"), std::string::npos) << m.text;
  EXPECT_EQ(slurp(d / "mine" / "notes.txt"), "mine\n");
  const auto dot = sh("cd " + d.string() + " && " + bin() + " reproduce --quick --out .");
  EXPECT_EQ(dot.code, 2) << dot.text;
  fs::remove_all(d);
}
