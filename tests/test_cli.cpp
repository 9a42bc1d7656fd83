// The real executable: exit codes, summary, HDF5 output readable by h5py, nothing written on
// bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace {
struct Out { int code; std::string text; };
Out sh(const std::string& cmd) {
  const std::string full = cmd + " 2>&1";
  FILE* p = popen(full.c_str(), "r");
  std::string text;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) text += buf;
  const int st = p ? pclose(p) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, text};
}
std::string bin() { return SETTLE_BINARY; }
std::string scen(const char* n) { return std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/" + n + ".toml"; }
fs::path tmpdir() {
  auto d = fs::temp_directory_path() / ("settle_cli_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}
}  // namespace

TEST(Cli, SimulateWritesHdf5ThatH5pyReads) {
  const auto d = tmpdir();
  const auto h5 = (d / "case2.h5").string();
  const auto r = sh(bin() + " simulate " + scen("paper_case2_aso") + " --t-final 2 -o " + h5);
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("IAE"), std::string::npos);
  EXPECT_NE(r.text.find("ISV tau_m"), std::string::npos);
  EXPECT_NE(r.text.find("events"), std::string::npos);
  ASSERT_TRUE(fs::exists(h5));
  const auto py = sh(std::string(SETTLE_PYTHON3) + " " + std::string(SETTLE_SOURCE_DIR) + "/tests/h5py_read.py " + h5);
  EXPECT_EQ(py.code, 0) << py.text;
  EXPECT_NE(py.text.find("h5py ok"), std::string::npos) << py.text;
  // No temporary file left behind.
  int n = 0;
  for (auto& e : fs::directory_iterator(d)) { (void)e; ++n; }
  EXPECT_EQ(n, 1);
  fs::remove_all(d);
}

TEST(Cli, BadInputExitsTwoAndWritesNothing) {
  const auto d = tmpdir();
  const auto h5 = (d / "bad.h5").string();
  auto r = sh(bin() + " simulate " + scen("paper_case1") + " --set controller.a33=[1,2] -o " + h5);
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("did you mean controller.a3"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(h5));
  r = sh(bin() + " simulate " + (d / "missing.toml").string());
  EXPECT_EQ(r.code, 2) << r.text;
  r = sh(bin() + " simulate " + scen("paper_case1") + " --rtol -1");
  EXPECT_EQ(r.code, 2) << r.text;
  r = sh(bin() + " simulate " + scen("paper_case1") + " --mode warp");
  EXPECT_EQ(r.code, 2) << r.text;
  // An existing output file survives a failed run untouched.
  { std::ofstream(h5) << "precious"; }
  r = sh(bin() + " simulate " + scen("paper_case1") + " --set solver.t_final=-3 -o " + h5);
  EXPECT_EQ(r.code, 2);
  std::ifstream in(h5);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "precious");
  fs::remove_all(d);
}

TEST(Cli, HelpAndUnknownFlags) {
  EXPECT_EQ(sh(bin() + " --help").code, 0);
  EXPECT_EQ(sh(bin() + " simulate --help").code, 0);
  EXPECT_EQ(sh(bin() + " simulate --frobnicate x").code, 2);
  EXPECT_EQ(sh(bin()).code, 2);
}
