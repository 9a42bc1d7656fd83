// The real executable: exit codes, summary, HDF5 output readable by h5py, nothing written on
// bad input.
#include <gtest/gtest.h>

#include "cli_helpers.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <algorithm>
#include <regex>

#include <fmt/format.h>

namespace fs = std::filesystem;

namespace {
using settle_test::bin;
using settle_test::scen;
using settle_test::sh;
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
  for (const std::string& out : {copy, d.string(), (d / "nodir" / "x.h5").string()}) {
    const auto r = sh(bin() + " simulate " + copy + " -o " + out);
    EXPECT_EQ(r.code, 2) << out << ": " << r.text;
    EXPECT_NE(r.text.find("cannot write the run there"), std::string::npos) << r.text;
  }
  EXPECT_EQ(fs::file_size(copy), before);
  EXPECT_FALSE(fs::exists(d / "nodir"));
  fs::remove_all(d);
}

TEST(Cli, MethodNamesTheIntegratorOfTheMode) {
  // --method sets solver.method, and in sampled-data mode solver.hold_method: the integrator
  // the run uses, which the summary and the run file name.
  const auto d = tmpdir();
  const auto h5 = (d / "s.h5").string();
  auto r = sh(bin() + " simulate " + scen("paper_case1") + " --t-final 0.05 --mode sampled --method verner56 -o " + h5);
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("mode sampled   method verner56"), std::string::npos) << r.text;
  const auto py = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; print(h5py.File('" + h5 + "').attrs['method'].decode())\"");
  EXPECT_EQ(py.text, "verner56\n");
  r = sh(bin() + " simulate " + scen("paper_case1") + " --t-final 0.05 --method dp45");
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("mode continuous   method dp45"), std::string::npos) << r.text;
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

namespace {
// Run settle in the background, send `sig` after `delay` seconds, return its exit code.
int run_and_signal(const std::string& args, const char* sig, double delay) {
  const std::string cmd = "sh -c '" + bin() + " " + args + " >/dev/null 2>&1 & p=$!; sleep " +
                          std::to_string(delay) + "; kill -" + sig + " $p; wait $p; echo rc=$?'";
  const auto r = sh(cmd);
  const auto at = r.text.rfind("rc=");
  return at == std::string::npos ? -1 : std::stoi(r.text.substr(at + 3));
}
std::string h5_attr(const std::string& file, const std::string& attr) {
  // settle's strings are fixed-length, which h5py returns as bytes.
  const auto r = sh(std::string(SETTLE_PYTHON3) + " -c \"import h5py; v = h5py.File('" + file + "').attrs['" +
                    attr + "']; print(v.decode() if isinstance(v, bytes) else v)\"");
  return r.code == 0 ? r.text.substr(0, r.text.find('\n')) : "error: " + r.text;
}
}  // namespace

TEST(Cli, SigintAndSigtermStopCleanlyAndKeepTheRunSoFar) {
  const auto d = tmpdir();
  for (auto [sig, code] : {std::pair{"INT", 130}, std::pair{"TERM", 143}}) {
    const auto h5 = (d / (std::string(sig) + ".h5")).string();
    // Case 2 at atol 1e-10 takes about 2 s here; the signal comes after 0.5 s.
    const int rc = run_and_signal("simulate " + scen("paper_case2_aso") + " --output-rate 100 -o " + h5, sig, 0.5);
    EXPECT_EQ(rc, code) << sig;
    ASSERT_TRUE(fs::exists(h5)) << sig;
    EXPECT_EQ(h5_attr(h5, "status"), "interrupted");
    EXPECT_EQ(h5_attr(h5, "complete"), "false");
    const double t_end = std::stod(h5_attr(h5, "t_end"));
    EXPECT_GT(t_end, 0.0);
    EXPECT_LT(t_end, 10.0);
    const auto py = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tests/h5py_read.py " + h5);
    EXPECT_EQ(py.code, 0) << py.text;
  }
  fs::remove_all(d);
}

TEST(Cli, KillNineNeverLeavesAHalfWrittenFile) {
  const auto d = tmpdir();
  const auto h5 = (d / "keep.h5").string();
  { std::ofstream(h5) << "precious"; }
  for (double delay : {0.05, 0.4, 1.2}) {
    run_and_signal("simulate " + scen("paper_case1") + " --t-final 3 -o " + h5, "KILL", delay);
    // Either the earlier file, untouched, or a complete new run: never anything in between.
    std::ifstream in(h5);
    std::string s;
    in >> s;
    if (s != "precious") {
      EXPECT_EQ(h5_attr(h5, "complete"), "true") << "after kill at " << delay;
    }
  }
  fs::remove_all(d);
}

TEST(Cli, FiguresRenderFromARealRun) {
  const auto d = tmpdir();
  const auto h5 = (d / "c2.h5").string();
  ASSERT_EQ(sh(bin() + " simulate " + scen("paper_case2_aso") + " --t-final 1 -o " + h5).code, 0);
  const auto figs = d / "figs";
  const auto r = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tools/plot_run.py " + h5 +
                    " " + figs.string());
  ASSERT_EQ(r.code, 0) << r.text;
  for (const char* stem : {"tracking", "torque", "aso", "network", "lyapunov"}) {
    const auto png = figs / (std::string(stem) + ".png"), svg = figs / (std::string(stem) + ".svg");
    ASSERT_TRUE(fs::exists(png) && fs::exists(svg)) << stem;
    EXPECT_GT(fs::file_size(png), 10000u) << stem;
    std::ifstream p(png, std::ios::binary);
    char magic[8] = {};
    p.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << stem;
    std::ifstream s(svg);
    const std::string text((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("<svg"), std::string::npos) << stem;
    EXPECT_NE(text.find("time t [s]"), std::string::npos) << stem;  // labelled time axis
  }
  // Not a settle file: a one-line error, exit 2.
  { std::ofstream(d / "x.h5") << "text"; }
  const auto bad = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tools/plot_run.py " +
                      (d / "x.h5").string() + " " + figs.string());
  EXPECT_EQ(bad.code, 2) << bad.text;
  fs::remove_all(d);
}

// The README's exit-code table is the code's: it lists exactly the codes settle returns, each
// produced here by a command of its kind, and `settle --help` names each of them too.
TEST(Cli, ExitCodesAreTheReadmeTable) {
  std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/README.md");
  std::string line;
  bool in_table = false;
  std::vector<int> codes;
  while (std::getline(in, line)) {
    if (line.find("Exit codes, of every command") != std::string::npos) in_table = true;
    if (!in_table) continue;
    std::smatch m;
    if (std::regex_search(line, m, std::regex(R"(^\s*\| (\d+)( / (\d+))? \|)"))) {
      codes.push_back(std::stoi(m[1]));
      if (m[3].matched) codes.push_back(std::stoi(m[3]));
    } else if (!codes.empty() && line.find('|') == std::string::npos) {
      break;  // the end of the table
    }
  }
  const std::vector<int> expected = {0, 1, 2, 3, 4, 130, 143};
  ASSERT_EQ(codes, expected) << "the README's exit-code table";
  const auto help = sh(bin() + " --help");
  for (int c : {0, 1, 2, 3, 4})
    EXPECT_TRUE(std::regex_search(help.text, std::regex(fmt::format(R"((^|\s){} )", c)))) << c << ": " << help.text;
  EXPECT_NE(help.text.find("130 / 143"), std::string::npos) << help.text;
  const auto d = tmpdir() / "exit_codes";
  fs::create_directories(d);
  const std::string fig3 = scen("approach_fig3");
  EXPECT_EQ(sh(bin() + " simulate " + fig3 + " --t-final 0.1").code, 0);
  EXPECT_EQ(sh(bin() + " simulate " + fig3 + " --t-final 0.1 -o /proc/settle_cannot_create.h5").code, 1);
  EXPECT_EQ(sh(bin() + " simulate " + fig3 + " -o " + (d / "no_such_dir" / "run.h5").string()).code, 2);
  EXPECT_EQ(sh(bin() + " simulate " + fig3 + " --set solver.max_steps=3").code, 3);
  EXPECT_EQ(sh(bin() + " verify " + fig3 + " --strict -q --no-figures --report-dir " + (d / "strict").string()).code, 4);
  EXPECT_EQ(run_and_signal("simulate " + scen("paper_case2_aso") + " --output-rate 100", "INT", 0.5), 130);
  EXPECT_EQ(run_and_signal("simulate " + scen("paper_case2_aso") + " --output-rate 100", "TERM", 0.5), 143);
  fs::remove_all(d);
}

// The help of every command shows each flag as the user types it: no default value of CLI11's
// leaking through ("--no-figures{false}").
TEST(Cli, HelpShowsFlagsWithoutTheirInternalDefaults) {
  for (const char* cmd : {"", "simulate", "verify", "reproduce", "tune", "campaign"}) {
    const auto h = sh(bin() + " " + cmd + " --help");
    EXPECT_EQ(h.code, 0) << cmd;
    EXPECT_EQ(h.text.find("{false}"), std::string::npos) << cmd << ": " << h.text;
    EXPECT_EQ(h.text.find("{true}"), std::string::npos) << cmd << ": " << h.text;
  }
  // The flags still act: --no-figures writes no figure.
  const auto d = tmpdir() / "nofig";
  const auto r = sh(bin() + " verify " + scen("approach_fig3") + " -q --no-figures --report-dir " + d.string());
  EXPECT_EQ(r.code, 0) << r.text;
  EXPECT_FALSE(fs::exists(d / "tracking.png"));
  EXPECT_NE(settle_test::slurp(d / "report.json").find("\"figures\": []"), std::string::npos);
  fs::remove_all(d);
}
