// The bad-input corpus (tests/bad_input/): every malformed scenario and flag set goes
// through the real executable and must give exactly one line "settle: ..." naming what is
// wrong, the documented exit code, and no output file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Case {
  std::string name, args, fragment;
  int code = 0;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

std::vector<Case> load_cases() {
  std::vector<Case> out;
  std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/tests/bad_input/cases.tsv");
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> col;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, '\t')) col.push_back(c);
    if (col.size() != 4) continue;
    out.push_back({col[0], col[1], col[3], std::stoi(col[2])});
  }
  return out;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

class BadInput : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST(BadInputCorpus, HasAtLeastFortyCases) { EXPECT_GE(load_cases().size(), 40u); }

TEST_P(BadInput, OneLineErrorExitCodeAndNoOutput) {
  const Case& c = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("settle_bad_" + c.name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "out.h5";
  std::string args = c.args;
  args = replace_all(args, "{f}", std::string(SETTLE_SOURCE_DIR) + "/tests/bad_input/" + c.name + ".toml");
  args = replace_all(args, "{ok}", std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml");
  args = replace_all(args, "{out}", out.string());
  args = replace_all(args, "{dir}", dir.string());
  const std::string cmd = std::string(SETTLE_BINARY) + " " + args + " 2>&1 >/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string err;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) err += buf;
  const int st = pclose(p);
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  EXPECT_EQ(code, c.code) << c.name << ": " << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.name << ": " << err;
  EXPECT_EQ(err.rfind("settle: ", 0), 0u) << c.name << ": " << err;
  EXPECT_NE(err.find(c.fragment), std::string::npos) << c.name << ": expected \"" << c.fragment
                                                      << "\" in: " << err;
  EXPECT_FALSE(fs::exists(out)) << c.name;
  // Nothing else written either (no temporary left behind).
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 0) << c.name;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(load_cases()),
                         [](const auto& info) { return info.param.name; });
