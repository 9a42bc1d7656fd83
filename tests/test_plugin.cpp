// Controller plugins through the real executable (docs/plugins.md): the example runs under
// simulate, verify and tune with consent; without consent, a scenario or a run file naming a
// plugin is refused; a broken plugin gives one line and exit 2 or 3, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "data/plugins.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"
#include "tests/cli_helpers.hpp"

namespace fs = std::filesystem;
using settle_test::bin;
using settle_test::sh;

namespace {

const std::string kLib = std::string(SETTLE_PLUGIN_DIR) + "/libcomputed_torque.so";
std::string bad(const char* what) { return std::string(SETTLE_PLUGIN_DIR) + "/libbad_" + what + ".so"; }

// A scratch directory holding a copy of the example scenario beside the library it names.
struct Scratch {
  fs::path dir;
  // `text`: the scenario; "" = the example's, naming `lib`.
  explicit Scratch(const std::string& name, const std::string& lib = kLib, std::string text = "") {
    dir = fs::temp_directory_path() / ("settle_plugin_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(lib, dir / fs::path(lib).filename());
    if (text.empty()) {
      std::ifstream in(std::string(SETTLE_SOURCE_DIR) + "/examples/computed_torque/computed_torque.toml");
      text.assign((std::istreambuf_iterator<char>(in)), {});
    }
    const std::string from = "libcomputed_torque.so";
    if (text.find(from) != std::string::npos) text.replace(text.find(from), from.size(), fs::path(lib).filename().string());
    std::ofstream(dir / "s.toml") << text;
  }
  std::string scenario() const { return (dir / "s.toml").string(); }
  std::string lib() const {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".so") return e.path().string();
    return "";
  }
  ~Scratch() { fs::remove_all(dir); }
};

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(Plugin, AScenarioAloneCannotLoadCode) {
  const Scratch s("refused");
  const fs::path out = s.dir / "out.h5";
  const auto r = sh("env -u SETTLE_PLUGIN_PATH " + bin() + " simulate " + s.scenario() + " -o " + out.string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(lines(r.text), 1) << r.text;
  EXPECT_NE(r.text.find("controller.plugin: refusing to load"), std::string::npos) << r.text;
  EXPECT_NE(r.text.find("--plugin"), std::string::npos) << r.text;  // says how to allow it
  EXPECT_NE(r.text.find("SETTLE_PLUGIN_PATH"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(out));
  // The library's own directory is not consent; another directory in the variable is not either.
  const auto r2 = sh("SETTLE_PLUGIN_PATH=/tmp:/usr/lib " + bin() + " simulate " + s.scenario());
  EXPECT_EQ(r2.code, 2) << r2.text;
}

TEST(Plugin, SimulatesWithConsentFromTheFlagOrTheEnvironment) {
  const Scratch s("consent");
  const fs::path out = s.dir / "run.h5";
  const auto r = sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --t-final 2 -o " + out.string());
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_NE(r.text.find("controller plugin:computed_torque"), std::string::npos) << r.text;
  const auto run = settle::data::read_hdf5(out.string());
  // The resolved scenario records the library's absolute path and the plugin's keys.
  const std::string toml = run.attributes.at("scenario_toml");
  EXPECT_NE(toml.find(fs::canonical(s.lib()).string()), std::string::npos) << toml;
  EXPECT_NE(toml.find("kp = [ 100.0, 100.0 ]"), std::string::npos) << toml;
  const auto r2 = sh("SETTLE_PLUGIN_PATH=/nonexistent:" + s.dir.string() + " " + bin() + " simulate " + s.scenario() + " --t-final 0.5");
  EXPECT_EQ(r2.code, 0) << r2.text;
}

TEST(Plugin, ComputedTorqueTracksTheNominalPlantExactly) {
  // Independent truth: with the true plant equal to the nominal one and no disturbance or
  // limit in reach, computed torque makes every joint's error obey e'' + Kd e' + Kp e = 0
  // exactly; from e(0) = e0, e'(0) = 0 with Kp = 100, Kd = 20 (critically damped, w = 10)
  // e(t) = e0 (1 + 10 t) exp(-10 t).
  settle::data::set_plugin_consent({{kLib}, {}});
  const auto sc = settle::data::parse_scenario(
      "[controller]\nkind = \"plugin\"\nplugin = \"" + kLib + "\"\n"
      "[plant]\nq0 = [0.25, 1.9]\ntau_max = [1e6, 1e6]\n[plant.true]\nm1 = 0.5\nm2 = 1.5\nJ1 = 5.0\nJ2 = 5.0\n"
      "[disturbance]\nkind = \"none\"\n[solver]\nmethod = \"dp45\"\nrtol = 1e-11\natol = 1e-13\nt_final = 1.0\noutput_rate = 100.0\n",
      "x.toml");
  const auto r = settle::data::simulate(sc);
  ASSERT_TRUE(r.summary.ok()) << r.summary.message;
  const settle::data::Channel* ch = r.trajectory.find("e");
  ASSERT_NE(ch, nullptr);
  const auto& e = ch->data;
  const double e0[2] = {0.2 - 0.25, 2.0 - 1.9};  // q_r(0) - q(0), eq 46
  double worst = 0;
  for (std::size_t k = 0; k < r.trajectory.t.size(); ++k)
    for (int i = 0; i < 2; ++i) {
      const double t = r.trajectory.t[k], want = e0[i] * (1 + 10 * t) * std::exp(-10 * t);
      worst = std::max(worst, std::abs(e[k * 2 + i] - want));
    }
  EXPECT_LT(worst, 1e-8);
  settle::data::set_plugin_consent({});
}

TEST(Plugin, UnknownKeysOfThePluginAreStillRejected) {
  const Scratch s("unknown_key");
  const auto r = sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --set controller.computed_torque.kq=[1,2]");
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(lines(r.text), 1) << r.text;
  EXPECT_NE(r.text.find("--set controller.computed_torque.kq: unknown key (did you mean controller.computed_torque.kp or controller.computed_torque.kd?)"),
            std::string::npos) << r.text;
  const auto r2 = sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --set controller.computed_torque.kp=[-1,2]");
  EXPECT_EQ(r2.code, 2) << r2.text;
  EXPECT_NE(r2.text.find("controller.computed_torque.kp: expected every element >= 0 (got -1.0 at element 1)"), std::string::npos)
      << r2.text;
}

TEST(Plugin, VerifyOfARunFileNeedsTheFlagEvenWithTheEnvironment) {
  const Scratch s("verify_run");
  const fs::path run = s.dir / "run.h5";
  ASSERT_EQ(sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --t-final 1 -o " + run.string()).code, 0);
  const auto r = sh("SETTLE_PLUGIN_PATH=" + s.dir.string() + " " + bin() + " verify " + run.string() + " -q --no-figures --report-dir " +
                    (s.dir / "rep").string());
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_NE(r.text.find("refusing to load"), std::string::npos) << r.text;
  // The way out that applies: the flag, not the environment it already has.
  EXPECT_NE(r.text.find("allow it with --plugin " + fs::canonical(s.lib()).string() + "; a run file's plugin must be named, "
                        "SETTLE_PLUGIN_PATH does not apply to run files"), std::string::npos) << r.text;
  EXPECT_FALSE(fs::exists(s.dir / "rep"));
  const auto ok = sh(bin() + " verify --plugin " + s.lib() + " " + run.string() + " -q --no-figures --report-dir " +
                     (s.dir / "rep").string());
  EXPECT_EQ(ok.code, 0) << ok.text;
  const std::string report = settle_test::slurp(s.dir / "rep" / "report.json");
  EXPECT_NE(report.find("\"controller\": \"plugin:computed_torque\""), std::string::npos);
  const auto valid = sh(std::string(SETTLE_PYTHON3) + " " + SETTLE_SOURCE_DIR + "/tests/validate_report.py " + SETTLE_SOURCE_DIR +
                        "/verify/report.schema.json " + (s.dir / "rep" / "report.json").string());
  EXPECT_EQ(valid.code, 0) << valid.text;
}

struct BadCase {
  const char* lib;
  int code;
  const char* fragment;
};

class BadPlugin : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadPlugin, OneLineAndItsExitCode) {
  const BadCase& c = GetParam();
  const Scratch s(std::string("bad_") + c.lib, bad(c.lib),
                  "[controller]\nkind = \"plugin\"\nplugin = \"libcomputed_torque.so\"\n");
  const auto r = sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --t-final 1 -o " + (s.dir / "o.h5").string());
  EXPECT_EQ(r.code, c.code) << r.text;
  if (c.code == 2) EXPECT_EQ(lines(r.text), 1) << r.text;  // a failed run prints its summary, then one line
  EXPECT_NE(r.text.find(c.fragment), std::string::npos) << r.text;
  // Exactly one error line (a failed run prints its summary on stdout as well).
  int errors = 0;
  for (std::size_t at = r.text.find("settle: "); at != std::string::npos; at = r.text.find("settle: ", at + 1))
    errors += at == 0 || r.text[at - 1] == '\n';
  EXPECT_EQ(errors, 1) << r.text;
}

INSTANTIATE_TEST_SUITE_P(
    Each, BadPlugin,
    ::testing::Values(BadCase{"abi", 2, "built for plugin ABI 999, this settle has ABI"},
                      BadCase{"not_a_plugin", 2, "not a settle plugin"},
                      BadCase{"declare_throws", 2, "invalid plugin declaration: the declaration failed on purpose"},
                      BadCase{"name", 2, "invalid plugin declaration: its name \"cffop_fnitsmc\" is a built-in controller.kind or key"},
                      BadCase{"factory_throws", 2, "controller.bad.gain is not usable here"},
                      BadCase{"command_throws", 3, "the model threw at t = "}),
    [](const auto& info) { return std::string(info.param.lib); });

TEST(Plugin, ACommandThatThrowsIsASolverFailureInEveryMode) {
  // Found in review: a sampled-data run computes the control at each sample outside the
  // integrator's callbacks, where the exception escaped the solver as "simulation failed".
  // Found in review too: an exception at the first evaluation (t0) escaped the same way, and a
  // std::invalid_argument from it was reported as bad input (exit 2).
  for (const char* lib : {"command_throws", "command_throws_at_start"}) {
    const Scratch s(std::string("bad_modes_") + lib, bad(lib), "[controller]\nkind = \"plugin\"\nplugin = \"libcomputed_torque.so\"\n");
    for (const char* mode : {"continuous", "sampled", "rk4", "euler"}) {
      const auto r = sh(bin() + " simulate --plugin " + s.lib() + " " + s.scenario() + " --set 'solver.mode=\"" + mode +
                        "\"' --t-final 1 -o " + (s.dir / "o.h5").string());
      EXPECT_EQ(r.code, 3) << lib << " " << mode << ": " << r.text;
      EXPECT_NE(r.text.find("the model threw at t = "), std::string::npos) << lib << " " << mode << ": " << r.text;
      EXPECT_NE(r.text.find("failed on purpose"), std::string::npos) << lib << " " << mode << ": " << r.text;
    }
  }
}

TEST(Plugin, AMissingLibraryIsOneLine) {
  const auto r = sh(bin() + " simulate --set 'controller.kind=\"plugin\"' --set 'controller.plugin=\"/nonexistent/libx.so\"' " +
                    settle_test::scen("paper_case1"));
  EXPECT_EQ(r.code, 2) << r.text;
  EXPECT_EQ(lines(r.text), 1) << r.text;
  EXPECT_NE(r.text.find("--set controller.plugin: cannot load plugin /nonexistent/libx.so: no such file"), std::string::npos) << r.text;
}

}  // namespace
