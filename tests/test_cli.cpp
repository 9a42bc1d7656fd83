// The real executable: exit codes, summary, HDF5 output readable by h5py, nothing written on
// bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <algorithm>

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

TEST(Cli, ErrorsAreOneLine) {
  for (const std::string args : {" simulate --rtol abc x.toml", " simulate", " simulate --mode warp x.toml",
                                 " frobnicate"}) {
    const auto r = sh(bin() + args);
    EXPECT_EQ(r.code, 2) << args << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << args << ": " << r.text;
    EXPECT_EQ(r.text.rfind("settle: ", 0), 0u) << args << ": " << r.text;
  }
}

TEST(Cli, OutputPathIsCheckedBeforeTheRun) {
  const auto d = tmpdir();
  // the scenario itself, a directory, a missing directory: exit 2 at once, nothing touched
  const auto copy = (d / "s.toml").string();
  fs::copy_file(scen("paper_case1"), copy);
  const auto before = fs::file_size(copy);
  for (const std::string out : {copy, d.string(), (d / "nodir" / "x.h5").string()}) {
    const auto r = sh(bin() + " simulate " + copy + " -o " + out);
    EXPECT_EQ(r.code, 2) << out << ": " << r.text;
    EXPECT_NE(r.text.find("cannot write the run there"), std::string::npos) << r.text;
  }
  EXPECT_EQ(fs::file_size(copy), before);
  EXPECT_FALSE(fs::exists(d / "nodir"));
  fs::remove_all(d);
}

TEST(Cli, PrintedMetricsAreTheFilesMetrics) {
  const auto d = tmpdir();
  const auto h5 = (d / "m.h5").string();
  const auto r = sh(bin() + " simulate " + scen("paper_case1") + " --t-final 1 -o " + h5);
  ASSERT_EQ(r.code, 0) << r.text;
  // The IAE row as printed, against /metrics/IAE read back by h5py.
  const auto py = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; m = h5py.File('" + h5 +
                     "')['metrics/IAE'][:]; print('%.9g %.9g' % tuple(m))\"");
  ASSERT_EQ(py.code, 0) << py.text;
  std::istringstream want(py.text);
  std::string a, b;
  want >> a >> b;
  const auto line_start = r.text.find("IAE ");
  ASSERT_NE(line_start, std::string::npos);
  const std::string line = r.text.substr(line_start, r.text.find('\n', line_start) - line_start);
  EXPECT_NE(line.find(a), std::string::npos) << line << " vs " << a;
  EXPECT_NE(line.find(b), std::string::npos) << line << " vs " << b;
  fs::remove_all(d);
}
