// The input classes a hidden corpus found, each refused where it lives, with its siblings: every
// output path refuses to replace what is not settle's own output of that kind, every file
// settle opens must be a regular file (a FIFO would hang), every HDF5 dataset is read only as
// the type settle writes, and a URDF whose joints close a loop is refused naming the joint.
// Each through the real executable, each with exit 2 and one line, nothing on disk changed.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <hdf5.h>

#include "cli_helpers.hpp"

namespace fs = std::filesystem;
using settle_test::bin;
using settle_test::scen;
using settle_test::sh;
using settle_test::slurp;

namespace {

fs::path scratch() { return settle_test::scratch_dir("hardening"); }

std::string write(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string campaign_file() {
  return write("c.toml", "[campaign]\nbase = \"" + scen("approach_fig3") +
                             "\"\nset = [\"solver.t_final=0.1\"]\n[sampling]\nsamples = 2\n[[input]]\nkey = \"approach.s0\"\nlow = 1.0\nhigh = 2.0\n");
}

std::string tuning_file() {
  return write("t.toml", "[tuning]\nbase = \"" + scen("approach_fig3") +
                             "\"\nset = [\"solver.t_final=0.1\"]\n[[param]]\nkey = \"approach.rho1\"\nlower = 0.5\nupper = 2.0\n"
                             "[algorithm]\nname = \"LN_BOBYQA\"\nmax_evaluations = 3\n");
}

// One line "settle: ...", exit 2, containing `fragment`.
void expect_refused(const settle_test::Out& r, const std::string& fragment, const std::string& what) {
  EXPECT_EQ(r.code, 2) << what << ": " << r.text;
  EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << what << ": " << r.text;
  EXPECT_EQ(r.text.rfind("settle: ", 0), 0u) << what << ": " << r.text;
  EXPECT_NE(r.text.find(fragment), std::string::npos) << what << ": expected \"" << fragment << "\" in " << r.text;
}

}  // namespace

// -o of every command, merge -o and --report-dir: a file that is not settle's own output of
// that kind is never replaced; settle's own earlier output is.
TEST(Hardening, EveryOutputRefusesToReplaceWhatIsNotItsOwn) {
  const std::string foreign = write("notes.txt", "a user's own file\n");
  const std::string run = (scratch() / "run.h5").string();
  ASSERT_EQ(sh(bin() + " simulate " + scen("approach_fig3") + " --t-final 0.1 -o " + run).code, 0);
  const std::string run_bytes = slurp(run);
  const std::string c = campaign_file(), t = tuning_file();
  struct Try {
    std::string what, cmd, target;
  };
  const std::vector<Try> tries = {
      {"simulate -o", " simulate " + scen("approach_fig3") + " --t-final 0.1 -o " + foreign, foreign},
      {"tune -o", " tune " + t + " -q --no-figures -o " + foreign, foreign},
      {"tune -o onto a run file", " tune " + t + " -q --no-figures -o " + run, run},
      {"campaign -o", " campaign " + c + " --no-figures -o " + foreign, foreign},
      {"campaign -o onto a run file", " campaign " + c + " --no-figures -o " + run, run},
      // The case: merge's -o onto the campaign's own base scenario.
      {"campaign merge -o", " campaign " + c + " merge " + c + " -o " + scen("approach_fig3"), scen("approach_fig3")},
      {"campaign --falsify -o", " campaign " + c + " --falsify --no-figures -o " + run, run},
  };
  for (const auto& x : tries) {
    const std::string before = slurp(x.target);
    const auto r = sh(bin() + x.cmd);
    expect_refused(r, "settle replaces only its own earlier output", x.what);
    EXPECT_EQ(slurp(x.target), before) << x.what;
  }
  // A report directory holding a report that is not settle's.
  const fs::path dir = scratch() / "reports";
  fs::create_directories(dir);
  std::ofstream(dir / "report.md") << "# my own notes\n";
  expect_refused(sh(bin() + " verify " + scen("approach_fig3") + " --set solver.t_final=0.1 --no-figures --report-dir " + dir.string()),
                 "not part of a settle report", "verify --report-dir");
  EXPECT_EQ(slurp(dir / "report.md"), "# my own notes\n");
  EXPECT_FALSE(fs::exists(dir / "report.json"));
  // settle's own earlier output of the same kind is replaced.
  EXPECT_EQ(sh(bin() + " simulate " + scen("approach_fig3") + " --t-final 0.2 -o " + run).code, 0);
  EXPECT_NE(slurp(run), run_bytes);
  // The files beside an output: tune's STEM.best.toml and STEM.summary.md, falsify's
  // STEM.counterexample.toml. Settle's own are replaced by a second run; a user's are not.
  const std::string rec = (scratch() / "tr.h5").string();
  ASSERT_EQ(sh(bin() + " tune " + t + " -q --no-figures -o " + rec).code, 0);
  ASSERT_EQ(sh(bin() + " tune " + t + " -q --no-figures -o " + rec).code, 0);
  for (const char* suffix : {".best.toml", ".summary.md"}) {
    const std::string mine = (scratch() / (std::string("tu") + suffix)).string();
    std::ofstream(mine) << "my own notes\n";
    const std::string other = (scratch() / "tu.h5").string();
    expect_refused(sh(bin() + " tune " + t + " -q --no-figures -o " + other), "settle replaces only its own earlier output",
                   std::string("tune beside ") + suffix);
    EXPECT_EQ(slurp(mine), "my own notes\n");
    EXPECT_FALSE(fs::exists(other));
    fs::remove(mine);
  }
  const std::string falsify = write("f.toml", slurp(c) + "[[claim]]\nkind = \"status_ok\"\n[falsify]\nbudget = 4\n");
  std::ofstream(scratch() / "fz.counterexample.toml") << "my own scenario\n";
  expect_refused(sh(bin() + " campaign " + falsify + " --falsify --no-figures -o " + (scratch() / "fz.h5").string()),
                 "settle replaces only its own earlier output", "falsify beside");
  EXPECT_EQ(slurp(scratch() / "fz.counterexample.toml"), "my own scenario\n");
}

// A FIFO would block open() or dlopen() forever: every reader refuses what is not a regular
// file before opening it (a timeout turns a hang into a failure here).
TEST(Hardening, EveryReaderRefusesAFifo) {
  const fs::path fifo = scratch() / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string f = fifo.string();
  const std::string plugin_scenario =
      write("plugin.toml", "[controller]\nkind = \"plugin\"\nplugin = \"" + f + "\"\n");
  const std::vector<std::pair<std::string, std::string>> tries = {
      {"simulate", " simulate " + f},
      {"verify", " verify " + f + " --no-figures --report-dir " + (scratch() / "r").string()},
      {"tune", " tune " + f + " -q --no-figures -o " + (scratch() / "t.h5").string()},
      {"tune --resume", " tune " + tuning_file() + " -q --no-figures --resume " + f},
      {"campaign", " campaign " + f + " --no-figures -o " + (scratch() / "c.h5").string()},
      {"campaign --resume", " campaign " + campaign_file() + " --no-figures --resume -o " + f},
      {"plugin", " simulate " + plugin_scenario + " --plugin " + f},
  };
  for (const auto& [what, cmd] : tries) {
    const auto r = sh("timeout 20 " + bin() + cmd);
    EXPECT_NE(r.code, 124) << what << " hung on a FIFO";
    EXPECT_EQ(r.code, 2) << what << ": " << r.text;
    EXPECT_TRUE(r.text.find("not a regular file") != std::string::npos) << what << ": " << r.text;
  }
}

// A run file whose /time is an integer dataset is refused naming /time, not read truncated.
TEST(Hardening, ARunFileDatasetOfAnotherTypeIsRefusedByName) {
  const std::string run = (scratch() / "int_time.h5").string();
  ASSERT_EQ(sh(bin() + " simulate " + scen("approach_fig3") + " --t-final 0.1 -o " + run).code, 0);
  {
    const hid_t f = H5Fopen(run.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, "time", H5P_DEFAULT);
    const hid_t stored = H5Dget_space(d);
    const hsize_t n = static_cast<hsize_t>(H5Sget_simple_extent_npoints(stored));
    H5Sclose(stored);
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    std::vector<double> t(static_cast<std::size_t>(n));
    ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data()), 0);
    H5Dclose(d);
    ASSERT_GE(H5Ldelete(f, "time", H5P_DEFAULT), 0);
    std::vector<long long> ti(t.size());
    std::transform(t.begin(), t.end(), ti.begin(), [](double x) { return static_cast<long long>(x * 1000); });
    const hid_t d2 = H5Dcreate2(f, "time", H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(H5Dwrite(d2, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, ti.data()), 0);
    H5Dclose(d2);
    H5Sclose(space);
    H5Fclose(f);
  }
  expect_refused(sh(bin() + " verify " + run + " --no-figures --report-dir " + (scratch() / "r_int").string()),
                 "/time is a 8-byte integer dataset, expected 64-bit floating point", "verify of an integer /time");
}

// A URDF is a tree: joints that close a loop are refused naming the joint, in either order of
// the file (one order used to hang, the other to simulate an open chain).
TEST(Hardening, AUrdfWhoseJointsCloseALoopIsRefused) {
  std::string urdf = slurp(fs::path(SETTLE_SOURCE_DIR) / "data/urdf/paper_two_link.urdf");
  const std::string closing =
      "  <joint name=\"joint3\" type=\"continuous\">\n    <parent link=\"link2\"/>\n    <child link=\"link1\"/>\n"
      "    <origin xyz=\"0.8 0 0\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 -1 0\"/>\n    <limit effort=\"30\" velocity=\"100\"/>\n  </joint>\n";
  const auto first = urdf.find("  <joint name=\"joint1\"");
  const auto end = urdf.find("</robot>");
  ASSERT_NE(first, std::string::npos);
  for (const bool before : {true, false}) {
    std::string text = urdf;
    text.insert(before ? first : end, closing);
    const std::string file = write(before ? "loop_first.urdf" : "loop_last.urdf", text);
    const std::string sc = write(before ? "loop_first.toml" : "loop_last.toml",
                                 "[plant]\nmodel = \"urdf\"\nurdf = \"" + file + "\"\nbase_link = \"base\"\ntip_link = \"link2\"\n");
    const auto r = sh("timeout 20 " + bin() + " simulate " + sc + " --t-final 0.1");
    EXPECT_NE(r.code, 124) << "a loop hung the chain's construction";
    expect_refused(r, "joint \"joint3\" closes a loop", before ? "loop declared first" : "loop declared last");
  }
  // A link that does not exist: the message lists the links the file has.
  const std::string sc = write("no_link.toml", "[plant]\nmodel = \"urdf\"\nurdf = \"" + std::string(SETTLE_SOURCE_DIR) +
                                                  "/data/urdf/paper_two_link.urdf\"\nbase_link = \"base\"\ntip_link = \"link3\"\n");
  expect_refused(sh(bin() + " simulate " + sc), "no link \"link3\" (plant.tip_link); its links are \"base\", \"link1\", \"link2\"",
                 "a missing link");
}
