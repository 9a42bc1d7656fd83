// Tests of data/h5io.cpp: round trip of a synthetic run, atomic writes, reader errors, and
// the layout as seen from h5py (tests/h5py_read.py).
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "data/run.hpp"

#ifndef SETTLE_SOURCE_DIR
#error "compile tests/test_h5io.cpp with -DSETTLE_SOURCE_DIR=\"<repository root>\""
#endif

namespace fs = std::filesystem;
using settle::data::Channel;
using settle::data::EventRow;
using settle::data::InputError;
using settle::data::LoadedRun;
using settle::data::RunResult;

namespace {

Channel make_channel(const std::string& name, int rows, int cols, std::size_t n,
                     const std::string& unit, const std::string& description, double base) {
  Channel c;
  c.name = name;
  c.rows = rows;
  c.cols = cols;
  c.unit = unit;
  c.description = description;
  for (std::size_t k = 0; k < n; ++k)
    for (int i = 0; i < rows * cols; ++i) c.data.push_back(base + 100.0 * k + i + 1.0 / 3.0);
  return c;
}

// Two joints, five rows (start, output, event left/right, end), two events.
RunResult synthetic_run() {
  RunResult run;
  run.scenario.name = "paper_fig3";
  run.scenario.description = "synthetic";
  run.scenario.source_path = "data/scenarios/paper_fig3.toml";
  run.scenario.resolved_toml =
      "name = \"paper_fig3\"\n[controller]\na3 = [20.0, 20.0] # µ, τ_c\n[solver]\nrtol = 1e-9\n";
  run.scenario.solver.mode = settle::solver::Mode::Sampled;
  run.scenario.solver.method = settle::solver::Method::Adams;
  run.scenario.solver.rtol = 1e-9;
  run.scenario.solver.atol = 3e-12;
  run.scenario.solver.t_final = 2.5;
  run.scenario.solver.step = 5e-4;

  run.summary.status = settle::solver::Status::Terminated;
  run.summary.message = "terminal root 'band' at t = 2.25";
  run.summary.t_end = 2.25;
  run.summary.quad_end = {0.125, 0.25, 1.0 / 7.0, 2.0e-17};
  run.quadrature_names = {"IAE_1", "IAE_2", "ITAE_1", "ITAE_2"};
  auto& st = run.summary.stats;
  st.steps = 12345;
  st.rhs_evals = 67890;
  st.rhs_evals_jac = 11;
  st.jac_evals = 12;
  st.lin_setups = 13;
  st.newton_iters = 14;
  st.newton_conv_fails = 15;
  st.err_test_fails = 16;
  st.root_evals = 17;
  st.reinits = 18;
  st.ignored_redetections = 19;
  st.sliding_entries = 23;
  st.sliding_solves = 24;
  st.side_cycles = 25;
  st.arrivals = 26;
  st.samples = 5000000000L;  // needs 64 bits
  st.events_by_kind = {{"sat_upper", 1}, {"xi", 1}};
  st.wall_seconds = 0.75;
  run.wall_seconds = 0.875;

  auto& tr = run.trajectory;
  tr.t = {0.0, 0.5, 1.25, 1.25, 2.25};
  tr.kind = {3, 0, 1, 2, 4};
  const std::size_t n = tr.t.size();
  tr.states.push_back(make_channel("q", 2, 1, n, "rad", "joint angles (eq 1)", 0.0));
  tr.states.push_back(make_channel("W_hat", 3, 2, n, "", "weight estimate, 3x2 (eq 30)", 0.5));
  tr.states.push_back(make_channel("xi", 1, 1, n, "", "scalar state", -2.0));
  tr.signals.push_back(make_channel("tau_c", 2, 1, n, "N m", "τ_c = sat(τ_m) (eq 11)", 7.0));
  Channel special = make_channel("e1", 2, 1, n, "rad", "e1 = q - q_r", 0.0);
  special.data = {0.0,
                  -0.0,
                  std::numeric_limits<double>::infinity(),
                  -std::numeric_limits<double>::infinity(),
                  std::numeric_limits<double>::quiet_NaN(),
                  std::numeric_limits<double>::denorm_min(),
                  std::numeric_limits<double>::max(),
                  std::numeric_limits<double>::lowest(),
                  0.1,
                  -1e-300};
  tr.signals.push_back(special);

  run.events = {EventRow{1.25, "sat_upper", 1, +1, true}, EventRow{1.25, "xi", -1, -1, false}};

  run.metrics.iae = {0.125, 0.375};
  run.metrics.itae = {1.0 / 3.0, 2.0 / 3.0};
  run.metrics.isv_m = {100.5, 200.25};
  run.metrics.isv_c = {99.0, 198.0};
  run.metrics.peak_tau_c = {50.0, 25.0};
  run.metrics.saturated_fraction = {0.0, 0.04};
  return run;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_channels_equal(const std::vector<Channel>& written,
                           const std::map<std::string, Channel>& read) {
  ASSERT_EQ(read.size(), written.size());
  for (const Channel& w : written) {
    SCOPED_TRACE(w.name);
    auto it = read.find(w.name);
    ASSERT_NE(it, read.end());
    const Channel& r = it->second;
    EXPECT_EQ(r.name, w.name);
    EXPECT_EQ(r.rows, w.rows);
    EXPECT_EQ(r.cols, w.cols);
    EXPECT_EQ(r.unit, w.unit);
    EXPECT_EQ(r.description, w.description);
    EXPECT_TRUE(same_bits(r.data, w.data));
  }
}

void expect_equal(const RunResult& w, const LoadedRun& r) {
  EXPECT_EQ(r.t, w.trajectory.t);
  EXPECT_EQ(r.kind, w.trajectory.kind);
  expect_channels_equal(w.trajectory.states, r.states);
  expect_channels_equal(w.trajectory.signals, r.signals);
  ASSERT_EQ(r.events.size(), w.events.size());
  for (std::size_t i = 0; i < w.events.size(); ++i) {
    EXPECT_EQ(r.events[i].t, w.events[i].t);
    EXPECT_EQ(r.events[i].kind, w.events[i].kind);
    EXPECT_EQ(r.events[i].component, w.events[i].component);
    EXPECT_EQ(r.events[i].direction, w.events[i].direction);
    EXPECT_EQ(r.events[i].located, w.events[i].located);
  }
  EXPECT_EQ(r.metrics.iae, w.metrics.iae);
  EXPECT_EQ(r.metrics.itae, w.metrics.itae);
  EXPECT_EQ(r.metrics.isv_m, w.metrics.isv_m);
  EXPECT_EQ(r.metrics.isv_c, w.metrics.isv_c);
  EXPECT_EQ(r.metrics.peak_tau_c, w.metrics.peak_tau_c);
  EXPECT_EQ(r.metrics.saturated_fraction, w.metrics.saturated_fraction);
}

// --- direct HDF5 access for what LoadedRun does not carry ----------------------------------
double read_double_attr(hid_t loc, const char* name) {
  double v = std::nan("");
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  if (a >= 0) {
    EXPECT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &v), 0) << name;
    H5Aclose(a);
  }
  return v;
}

std::int64_t read_int_attr(hid_t loc, const char* name, H5T_class_t* cls = nullptr,
                           std::size_t* size = nullptr) {
  std::int64_t v = -999;
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  if (a >= 0) {
    hid_t t = H5Aget_type(a);
    if (cls) *cls = H5Tget_class(t);
    if (size) *size = H5Tget_size(t);
    H5Tclose(t);
    EXPECT_GE(H5Aread(a, H5T_NATIVE_INT64, &v), 0) << name;
    H5Aclose(a);
  }
  return v;
}

// A string attribute read back, after checking that settle stored it as it documents: a
// fixed-length, null-terminated UTF-8 string exactly one byte longer than its text.
std::string read_fixed_attr(hid_t loc, const char* name) {
  std::string out;
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  EXPECT_GE(a, 0) << name;
  if (a < 0) return out;
  hid_t t = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(t), H5T_STRING) << name;
  EXPECT_EQ(H5Tis_variable_str(t), 0) << name;
  EXPECT_EQ(H5Tget_strpad(t), H5T_STR_NULLTERM) << name;
  EXPECT_EQ(H5Tget_cset(t), H5T_CSET_UTF8) << name;
  const std::size_t size = H5Tget_size(t);
  EXPECT_GE(size, 1u) << name;
  if (size == 0) {
    H5Tclose(t);
    H5Aclose(a);
    return out;
  }
  std::vector<char> buf(size + 1, '\x7f');
  buf[size] = '\0';  // strlen below stops here even when the value has no terminator
  EXPECT_GE(H5Aread(a, t, buf.data()), 0) << name;
  EXPECT_EQ(buf[size - 1], '\0') << name;
  out.assign(buf.data(), size - 1);
  EXPECT_EQ(std::strlen(buf.data()), size - 1) << name << ": no text after the terminator";
  H5Tclose(t);
  H5Aclose(a);
  return out;
}

std::set<std::string> dir_entries(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

class H5IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("settle_h5io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  // The interpreter: SETTLE_PYTHON3 if defined, else the first of `python3` (PATH) and
  // /usr/bin/python3 that imports h5py (a pyenv or venv python3 first on PATH usually lacks
  // Debian's python3-h5py).
  static std::string python3() {
#ifdef SETTLE_PYTHON3
    return SETTLE_PYTHON3;
#else
    static const std::string chosen = [] {
      for (const char* py : {"python3", "/usr/bin/python3"}) {
        const std::string probe = std::string(py) + " -c 'import h5py' >/dev/null 2>&1";
        if (std::system(probe.c_str()) == 0) return std::string(py);
      }
      return std::string("python3");
    }();
    return chosen;
#endif
  }
  static int run_h5py(const std::string& path) {
    const std::string cmd = python3() + " '" + SETTLE_SOURCE_DIR + "/tests/h5py_read.py' '" +
                            path + "'";
    const int rc = std::system(cmd.c_str());
    return rc == -1 ? -1 : WEXITSTATUS(rc);
  }
  fs::path dir_;
};

TEST_F(H5IoTest, RoundTripIsExact) {
  const RunResult run = synthetic_run();
  const std::string path = file("run.h5");
  ASSERT_NO_THROW(settle::data::write_hdf5(run, path));
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"run.h5"});  // the temp file is gone

  const LoadedRun r = settle::data::read_hdf5(path);
  expect_equal(run, r);
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);  // writer and reader closed all

  const std::map<std::string, std::string> expect_attrs = {
      {"format", "settle-run"},
      {"format_version", "2"},
      {"settle_version", settle::data::kVersion},
      {"git_revision", settle::data::kGitRevision},
      {"scenario_name", run.scenario.name},
      {"scenario_toml", run.scenario.resolved_toml},
      {"scenario_path", run.scenario.source_path},
      {"mode", settle::solver::to_string(run.scenario.solver.mode)},
      {"method", settle::solver::to_string(run.scenario.solver.integrator())},
      {"status", settle::solver::to_string(run.summary.status)},
      {"status_message", run.summary.message},
      {"complete", run.summary.ok() ? "true" : "false"},
      {"trust", run.summary.trusted() ? "trusted" : "suspect"},
      {"suspicions", run.summary.suspicion_report()},
  };
  for (const auto& [k, v] : expect_attrs) {
    ASSERT_TRUE(r.attributes.count(k)) << k;
    EXPECT_EQ(r.attributes.at(k), v) << k;
  }
  ASSERT_TRUE(r.attributes.count("created_utc"));
  EXPECT_TRUE(std::regex_match(r.attributes.at("created_utc"),
                               std::regex(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z)")))
      << r.attributes.at("created_utc");
  EXPECT_EQ(r.attributes.size(), expect_attrs.size() + 1);  // only string attributes

  // What LoadedRun does not carry, read directly.
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const auto& [k, v] : r.attributes) EXPECT_EQ(read_fixed_attr(f, k.c_str()), v) << k;
  EXPECT_EQ(read_double_attr(f, "rtol"), run.scenario.solver.rtol);
  EXPECT_EQ(read_double_attr(f, "atol"), run.scenario.solver.atol);
  EXPECT_EQ(read_double_attr(f, "t_final"), run.scenario.solver.t_final);
  EXPECT_EQ(read_double_attr(f, "step"), run.scenario.solver.step);
  EXPECT_EQ(read_double_attr(f, "t_end"), run.summary.t_end);
  EXPECT_EQ(read_double_attr(f, "wall_seconds"), run.wall_seconds);

  hid_t s = H5Gopen2(f, "solver", H5P_DEFAULT);
  ASSERT_GE(s, 0);
  const auto& st = run.summary.stats;
  const std::pair<const char*, long> counts[] = {
      {"steps", st.steps},
      {"rhs_evals", st.rhs_evals},
      {"rhs_evals_jac", st.rhs_evals_jac},
      {"jac_evals", st.jac_evals},
      {"lin_setups", st.lin_setups},
      {"newton_iters", st.newton_iters},
      {"newton_conv_fails", st.newton_conv_fails},
      {"err_test_fails", st.err_test_fails},
      {"root_evals", st.root_evals},
      {"reinits", st.reinits},
      {"ignored_redetections", st.ignored_redetections},
      {"samples", st.samples},
      {"sliding_entries", st.sliding_entries},
      {"sliding_solves", st.sliding_solves},
      {"side_cycles", st.side_cycles},
      {"arrivals", st.arrivals},
  };
  for (const auto& [name, value] : counts) {
    H5T_class_t cls = H5T_NO_CLASS;
    std::size_t size = 0;
    EXPECT_EQ(read_int_attr(s, name, &cls, &size), value) << name;
    EXPECT_EQ(cls, H5T_INTEGER) << name;
    EXPECT_EQ(size, 8u) << name;
  }
  EXPECT_EQ(read_double_attr(s, "wall_seconds"), st.wall_seconds);
  hid_t k = H5Gopen2(s, "events_by_kind", H5P_DEFAULT);
  ASSERT_GE(k, 0);
  H5O_info_t info;
  ASSERT_GE(H5Oget_info2(k, &info, H5O_INFO_NUM_ATTRS), 0);
  EXPECT_EQ(info.num_attrs, st.events_by_kind.size());
  for (const auto& [kind, count] : st.events_by_kind)
    EXPECT_EQ(read_int_attr(k, kind.c_str()), count) << kind;
  H5Gclose(k);
  H5Gclose(s);

  hid_t q = H5Dopen2(f, "quadratures/final", H5P_DEFAULT);
  ASSERT_GE(q, 0);
  std::vector<double> quad(run.summary.quad_end.size(), -1.0);
  hid_t qs = H5Dget_space(q);
  EXPECT_EQ(H5Sget_simple_extent_npoints(qs), static_cast<hssize_t>(quad.size()));
  H5Sclose(qs);
  EXPECT_GE(H5Dread(q, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, quad.data()), 0);
  EXPECT_EQ(quad, run.summary.quad_end);
  EXPECT_EQ(read_fixed_attr(q, "names"), "IAE_1,IAE_2,ITAE_1,ITAE_2");
  H5Dclose(q);

  // Shapes: vectors (N, rows), matrices (N, rows, cols); N-row datasets chunked + deflated.
  for (const char* name : {"states/q", "states/W_hat", "time", "signals/tau_c"}) {
    SCOPED_TRACE(name);
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    hid_t sp = H5Dget_space(d);
    hsize_t dims[3] = {0, 0, 0};
    const int rank = H5Sget_simple_extent_dims(sp, dims, nullptr);
    H5Sclose(sp);
    EXPECT_EQ(dims[0], 5u);
    if (std::string(name) == "states/W_hat") {
      EXPECT_EQ(rank, 3);
      EXPECT_EQ(dims[1], 3u);
      EXPECT_EQ(dims[2], 2u);
    } else if (std::string(name) == "time") {
      EXPECT_EQ(rank, 1);
    } else {
      EXPECT_EQ(rank, 2);
      EXPECT_EQ(dims[1], 2u);
    }
    hid_t dcpl = H5Dget_create_plist(d);
    EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
    std::set<H5Z_filter_t> filters;
    for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
      unsigned flags = 0;
      std::size_t nelem = 0;
      unsigned conf = 0;
      filters.insert(H5Pget_filter2(dcpl, i, &flags, &nelem, nullptr, 0, nullptr, &conf));
    }
    EXPECT_TRUE(filters.count(H5Z_FILTER_DEFLATE));
    EXPECT_TRUE(filters.count(H5Z_FILTER_SHUFFLE));
    H5Pclose(dcpl);
    H5Dclose(d);
  }
  EXPECT_GE(H5Fclose(f), 0);
}

TEST_F(H5IoTest, EmptyRunRoundTrips) {
  RunResult run = synthetic_run();
  run.trajectory.t.clear();
  run.trajectory.kind.clear();
  for (auto* group : {&run.trajectory.states, &run.trajectory.signals})
    for (Channel& c : *group) c.data.clear();
  run.events.clear();
  run.summary.stats.events_by_kind.clear();
  run.quadrature_names.clear();
  run.summary.quad_end.clear();
  const std::string path = file("empty.h5");
  ASSERT_NO_THROW(settle::data::write_hdf5(run, path));
  const LoadedRun r = settle::data::read_hdf5(path);
  expect_equal(run, r);
  EXPECT_EQ(r.states.at("W_hat").rows, 3);
  EXPECT_EQ(r.states.at("W_hat").cols, 2);
  EXPECT_EQ(run_h5py(path), 0);
}

TEST_F(H5IoTest, LongRunSpansSeveralChunks) {
  RunResult run = synthetic_run();
  const std::size_t n = 10007;  // 3 chunks of 4096 rows, the last one partial
  auto& tr = run.trajectory;
  tr.t.resize(n);
  tr.kind.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) tr.t[k] = 1e-3 * static_cast<double>(k);
  for (auto* group : {&tr.states, &tr.signals})
    for (Channel& c : *group)
      c = make_channel(c.name, c.rows, c.cols, n, c.unit, c.description, 0.25);
  const std::string path = file("long.h5");
  settle::data::write_hdf5(run, path);
  expect_equal(run, settle::data::read_hdf5(path));
  EXPECT_EQ(run_h5py(path), 0);
}

// Feed a run's rows to a stream as simulate() would.
void stream_rows(const RunResult& run, settle::data::RowSink& sink) {
  const auto& tr = run.trajectory;
  auto strip = [](std::vector<Channel> v) {
    for (auto& c : v) c.data.clear();
    return v;
  };
  sink.begin(strip(tr.states), strip(tr.signals));
  std::vector<double> x, g;
  for (std::size_t k = 0; k < tr.size(); ++k) {
    x.clear();
    g.clear();
    for (const auto& c : tr.states) x.insert(x.end(), c.data.begin() + static_cast<long>(k * c.width()), c.data.begin() + static_cast<long>((k + 1) * c.width()));
    for (const auto& c : tr.signals) g.insert(g.end(), c.data.begin() + static_cast<long>(k * c.width()), c.data.begin() + static_cast<long>((k + 1) * c.width()));
    sink.row(tr.t[k], tr.kind[k], x.data(), g.data());
  }
}

TEST_F(H5IoTest, StreamedFileEqualsTheWrittenOne) {
  // Rows streamed a chunk at a time (10007 rows: three chunks, the last partial) give the
  // file write_hdf5 gives, read back exactly, by settle's reader and by h5py.
  RunResult run = synthetic_run();
  const std::size_t n = 10007;
  auto& tr = run.trajectory;
  tr.t.resize(n);
  tr.kind.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) tr.t[k] = 1e-3 * static_cast<double>(k);
  tr.kind.back() = 4;
  for (auto* group : {&tr.states, &tr.signals})
    for (Channel& c : *group)
      c = make_channel(c.name, c.rows, c.cols, n, c.unit, c.description, 0.25);
  const std::string path = file("streamed.h5");
  {
    settle::data::RunFileStream stream(path);
    stream_rows(run, stream);
    EXPECT_EQ(dir_entries(dir_).count("streamed.h5"), 0u) << "nothing is published before finish()";
    stream.finish(run);
  }
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"streamed.h5"});
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  expect_equal(run, settle::data::read_hdf5(path));
  EXPECT_EQ(run_h5py(path), 0);
}

TEST_F(H5IoTest, SimulateStreamsTheSameRunItKeepsInMemory) {
  // Case 1 to 0.3 s: streamed into the run file (the trajectory then holds the channels
  // only), it is the run simulate() keeps in memory, row for row, with the same peak |tau_c|.
  const auto sc = settle::data::load_scenario(std::string(SETTLE_SOURCE_DIR) + "/data/scenarios/paper_case1.toml",
                                              {"solver.t_final=0.3"});
  const RunResult kept = settle::data::simulate(sc);
  const std::string path = file("case1.h5");
  settle::data::RunFileStream stream(path);
  const RunResult streamed = settle::data::simulate(sc, {}, &stream);
  stream.finish(streamed);
  EXPECT_EQ(streamed.trajectory.size(), 0u);
  ASSERT_EQ(streamed.trajectory.signals.size(), kept.trajectory.signals.size());
  EXPECT_TRUE(streamed.trajectory.signals.front().data.empty());
  EXPECT_GT(kept.trajectory.size(), 300u);
  EXPECT_EQ(streamed.metrics.peak_tau_c, kept.metrics.peak_tau_c);
  expect_equal(kept, settle::data::read_hdf5(path));
}

TEST_F(H5IoTest, UnfinishedStreamLeavesTheExistingFile) {
  // A stream given up half way (an exception during the run) removes its temporary and
  // leaves an earlier file of the same name as it was.
  const std::string path = file("run.h5");
  const RunResult good = synthetic_run();
  settle::data::write_hdf5(good, path);
  {
    settle::data::RunFileStream stream(path);
    stream_rows(good, stream);
  }
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"run.h5"});
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  expect_equal(good, settle::data::read_hdf5(path));
  EXPECT_THROW(settle::data::RunFileStream(file("missing/run.h5")), std::runtime_error);
}

TEST_F(H5IoTest, DamagedSettleFileIsReported) {
  const std::string path = file("run.h5");
  settle::data::write_hdf5(synthetic_run(), path);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, "time", H5P_DEFAULT), 0);
  ASSERT_GE(H5Fclose(f), 0);
  try {
    settle::data::read_hdf5(path);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": damaged settle run file (/time is missing)");
  }
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);

  // A future format version is refused, not misread.
  f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Adelete(f, "format_version"), 0);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 1);
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, "format_version", t, sp, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, t, "3"), 0);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
  ASSERT_GE(H5Fclose(f), 0);
  try {
    settle::data::read_hdf5(path);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("format_version '3' is not supported (this build reads '2')"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(H5IoTest, OverwritesExistingFile) {
  const std::string path = file("run.h5");
  RunResult run = synthetic_run();
  settle::data::write_hdf5(run, path);
  run.trajectory.t.back() = 3.0;
  run.scenario.name = "second";
  settle::data::write_hdf5(run, path);
  const LoadedRun r = settle::data::read_hdf5(path);
  EXPECT_EQ(r.t.back(), 3.0);
  EXPECT_EQ(r.attributes.at("scenario_name"), "second");
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"run.h5"});
}

TEST_F(H5IoTest, MissingDirectoryThrowsAndLeavesNothing) {
  const fs::path missing = dir_ / "no" / "such" / "dir";
  const std::string path = (missing / "run.h5").string();
  try {
    settle::data::write_hdf5(synthetic_run(), path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("H5Fcreate"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(dir_ / "no"));
  EXPECT_TRUE(dir_entries(dir_).empty());
}

TEST_F(H5IoTest, FailedWriteKeepsExistingFile) {
  const std::string path = file("run.h5");
  const RunResult good = synthetic_run();
  settle::data::write_hdf5(good, path);
  const auto size_before = fs::file_size(path);

  // Two states with the same name: H5Dcreate2 fails half way through the file.
  RunResult bad = synthetic_run();
  bad.trajectory.states.push_back(bad.trajectory.states.front());
  try {
    settle::data::write_hdf5(bad, path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("H5Dcreate2 /states/q"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"run.h5"});  // temp file removed
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);          // every handle closed
  EXPECT_EQ(fs::file_size(path), size_before);
  expect_equal(good, settle::data::read_hdf5(path));

  // Inconsistent shapes are rejected before anything is created.
  RunResult ragged = synthetic_run();
  ragged.trajectory.signals.back().data.pop_back();
  EXPECT_THROW(settle::data::write_hdf5(ragged, path), std::runtime_error);
  RunResult kinds = synthetic_run();
  kinds.trajectory.kind.pop_back();
  EXPECT_THROW(settle::data::write_hdf5(kinds, path), std::runtime_error);
  EXPECT_EQ(dir_entries(dir_), std::set<std::string>{"run.h5"});
  expect_equal(good, settle::data::read_hdf5(path));
}

TEST_F(H5IoTest, ReaderRejectsOtherFiles) {
  auto expect_input_error = [](const std::string& path, const std::string& reason) {
    try {
      settle::data::read_hdf5(path);
      ADD_FAILURE() << path << ": no exception";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": not a settle run file (" + reason + ")");
    } catch (const std::exception& e) {
      ADD_FAILURE() << path << ": wrong exception: " << e.what();
    }
  };
  const std::string text = file("notes.txt");
  std::ofstream(text) << "name = \"not hdf5\"\n";
  expect_input_error(text, "not an HDF5 file");
  expect_input_error(file("missing.h5"), "no such file");

  // An HDF5 file that is not settle's: no format attribute, then the wrong one.
  const std::string other = file("other.h5");
  hid_t f = H5Fcreate(other.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Fclose(f), 0);
  expect_input_error(other, "no 'format' attribute");

  f = H5Fopen(other.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, 5);  // fixed-length, as some writers produce
  hid_t sp = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(f, "format", t, sp, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(a, 0);
  ASSERT_GE(H5Awrite(a, t, "other"), 0);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
  ASSERT_GE(H5Fclose(f), 0);
  expect_input_error(other, "format is 'other', expected 'settle-run'");
}

TEST_F(H5IoTest, H5pyReadsTheLayout) {
  const std::string path = file("run.h5");
  settle::data::write_hdf5(synthetic_run(), path);
  EXPECT_EQ(run_h5py(path), 0);
  // ... and the checker does fail on a file that is not a settle run.
  const std::string text = file("notes.txt");
  std::ofstream(text) << "x\n";
  EXPECT_NE(run_h5py(text), 0);
}

// Text of any length and any UTF-8 survives as fixed-length strings: a scenario far over the
// 64 KiB that the HDF5 1.6 format allows an attribute, empty units, event kinds of different
// lengths, and non-ASCII text.
TEST_F(H5IoTest, LongAndUnicodeTextRoundTrips) {
  RunResult run = synthetic_run();
  std::string big;
  while (big.size() < 300000) big += "# τ_max ≤ 30 N·m, ε₁ = 1e-3 — µ\nkey = \"value\"\n";
  run.scenario.resolved_toml = big;
  run.summary.message = "stopped: ‖e1‖ > 1e3 at t = 0.5";
  run.events.push_back({0.75, "a_much_longer_event_kind_name", 1, -1, false});
  const std::string path = file("text.h5");
  ASSERT_NO_THROW(settle::data::write_hdf5(run, path));
  const LoadedRun r = settle::data::read_hdf5(path);
  expect_equal(run, r);
  EXPECT_EQ(r.attributes.at("scenario_toml"), big);
  EXPECT_EQ(r.attributes.at("status_message"), run.summary.message);
  EXPECT_EQ(run_h5py(path), 0);
}

// Data that compresses extremely well is still read: 200 000 events of one kind (a string
// dataset that deflates about 1000:1) are not mistaken for a forged size.
TEST_F(H5IoTest, HighlyCompressibleDataRoundTrips) {
  RunResult run = synthetic_run();
  run.events.assign(200000, {1.0, "xi", 0, 1, true});
  run.summary.stats.events_by_kind = {{"xi", 200000}};
  const std::string path = file("events.h5");
  ASSERT_NO_THROW(settle::data::write_hdf5(run, path));
  EXPECT_LT(fs::file_size(path), 200000u);  // far less than one byte an event
  const LoadedRun r = settle::data::read_hdf5(path);
  expect_equal(run, r);
}

// A variable-length string is refused before it is read: reading one makes libhdf5 1.10.8
// parse the global heap, which it does with an overlapping memcpy on a damaged file.
TEST_F(H5IoTest, VariableLengthStringsAreRefused) {
  auto put_vlen = [](const std::string& path, const char* name, const char* value) {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Adelete(f, name), 0);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    hid_t sp = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(f, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(a, 0);
    ASSERT_GE(H5Awrite(a, t, &value), 0);
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
    ASSERT_GE(H5Fclose(f), 0);
  };
  auto expect_message = [](const std::string& path, const std::string& message) {
    try {
      settle::data::read_hdf5(path);
      ADD_FAILURE() << "no exception";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), path + ": " + message);
    }
  };
  const std::string tail =
      " is a variable-length string (settle reads only the fixed-length strings it writes since "
      "format_version 2))";
  const std::string path = file("vlen.h5");
  settle::data::write_hdf5(synthetic_run(), path);
  put_vlen(path, "scenario_name", "paper_fig3");
  expect_message(path, "damaged settle run file (/ attribute scenario_name" + tail);
  settle::data::write_hdf5(synthetic_run(), path);
  put_vlen(path, "format", "settle-run");  // as a format_version 1 file has it
  expect_message(path, "not a settle run file ('format' is a variable-length string, as settle's format_version 1 "
                       "wrote; this build does not read those: write the file again with this settle)");
  // A variable-length string dataset, likewise.
  settle::data::write_hdf5(synthetic_run(), path);
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Ldelete(f, "events/kind", H5P_DEFAULT), 0);
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    const hsize_t n[1] = {2};
    hid_t sp = H5Screate_simple(1, n, nullptr);
    hid_t d = H5Dcreate2(f, "events/kind", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const char* v[2] = {"sat_upper", "xi"};
    ASSERT_GE(H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, v), 0);
    H5Dclose(d);
    H5Sclose(sp);
    H5Tclose(t);
    ASSERT_GE(H5Fclose(f), 0);
  }
  expect_message(path, "damaged settle run file (/events/kind" + tail);
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
}

// What a damaged file can forge about a dataset is refused before a buffer of that size is
// allocated or anything outside the file is read: a shape beyond any read, a shape beyond
// the bytes stored, missing chunks, data kept in another file, a link to another file.
TEST_F(H5IoTest, ForgedStorageIsRefused) {
  const std::string path = file("forged.h5");
  // Replace /time by a dataset made by `make` (called with the open file), then read.
  auto forged = [&](const std::function<void(hid_t)>& make) {
    settle::data::write_hdf5(synthetic_run(), path);
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(f, 0);
    EXPECT_GE(H5Ldelete(f, "time", H5P_DEFAULT), 0);
    make(f);
    EXPECT_GE(H5Fclose(f), 0);
    try {
      settle::data::read_hdf5(path);
      return std::string("no exception");
    } catch (const InputError& e) {
      EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
      return std::string(e.what()).substr(path.size());
    }
  };
  auto dataset = [](hid_t f, hsize_t rows, hid_t dcpl) {
    const hsize_t dims[1] = {rows}, max[1] = {H5S_UNLIMITED};
    const bool chunked = dcpl != H5P_DEFAULT && H5Pget_layout(dcpl) == H5D_CHUNKED;
    hid_t sp = H5Screate_simple(1, dims, chunked ? max : nullptr);
    hid_t d = H5Dcreate2(f, "time", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    EXPECT_GE(d, 0);  // never written
    H5Dclose(d);
    H5Sclose(sp);
  };
  const std::string head = ": damaged settle run file (/time ";
  EXPECT_EQ(forged([&](hid_t f) { dataset(f, hsize_t{1} << 33, H5P_DEFAULT); }),
            head + "declares 68719476736 bytes)");
  EXPECT_EQ(forged([&](hid_t f) { dataset(f, hsize_t{1} << 28, H5P_DEFAULT); }),
            head + "declares 2147483648 bytes but stores 0)");
  EXPECT_EQ(forged([&](hid_t f) {
              hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
              const hsize_t chunk[1] = {4096};
              H5Pset_chunk(dcpl, 1, chunk);
              dataset(f, hsize_t{1} << 28, dcpl);
              H5Pclose(dcpl);
            }),
            head + "stores 0 of its 65536 chunks)");
  EXPECT_EQ(forged([&](hid_t f) {
              hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
              const hsize_t chunk[1] = {1 << 20};  // more rows than settle puts in a chunk
              H5Pset_chunk(dcpl, 1, chunk);
              dataset(f, 5, dcpl);
              H5Pclose(dcpl);
            }),
            head + "has a chunk shape settle does not write)");
  EXPECT_EQ(forged([&](hid_t f) {
              hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
              H5Pset_external(dcpl, "/etc/passwd", 0, 40);
              dataset(f, 5, dcpl);
              H5Pclose(dcpl);
            }),
            head + "keeps its data outside the file)");
  EXPECT_EQ(forged([&](hid_t f) { H5Lcreate_external("other.h5", "/time", f, "time", H5P_DEFAULT, H5P_DEFAULT); }),
            head + "is a link to elsewhere, not an object)");
  EXPECT_EQ(forged([&](hid_t f) { H5Lcreate_soft("/row_kind", f, "time", H5P_DEFAULT, H5P_DEFAULT); }),
            head + "is a link to elsewhere, not an object)");
}

// Every input the HDF5-reader fuzzer has found stays rejected with InputError (under the
// sanitizer build this also proves that reading it touches no memory it should not).
TEST_F(H5IoTest, FuzzFindingsAreRejected) {
  const fs::path dir = fs::path(SETTLE_SOURCE_DIR) / "tests" / "hdf5_regressions";
  std::size_t seen = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".h5") continue;
    ++seen;
    SCOPED_TRACE(e.path().filename().string());
    try {
      settle::data::read_hdf5(e.path().string());
      ADD_FAILURE() << "read without error";
    } catch (const InputError& err) {
      // Each finding's reason, in NAME.reason beside it: the check that must catch it.
      std::ifstream in(fs::path(e.path()).replace_extension(".reason"));
      std::string reason;
      std::getline(in, reason);
      EXPECT_FALSE(reason.empty()) << "no .reason file";
      EXPECT_EQ(std::string(err.what()), e.path().string() + ": " + reason);
    } catch (const std::exception& err) {
      ADD_FAILURE() << "not an InputError: " << err.what();
    }
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0);
  }
  EXPECT_GE(seen, 1u);
}

}  // namespace
