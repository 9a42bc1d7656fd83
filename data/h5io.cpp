// settle/data: HDF5 writer and reader for one run (layout: docs/hdf5_layout.md).
//
// Plain HDF5 C API (1.10), no high-level library. Every call is checked; a failure becomes a
// one-line exception naming the file, the HDF5 call and the innermost HDF5 error message.
// HDF5's own error-stack printing is switched off so that nothing else reaches stderr.
//
// The writer builds the file under a temporary name in the target directory and renames it
// onto the target only when it is complete and closed, so readers (and an existing file of
// the same name) never see a half-written file.
#include <hdf5.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <stdexcept>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "data/run.hpp"

namespace settle::data {

// kVersion and kGitRevision are generated at build time (cmake/git_revision.cmake).

namespace {

constexpr const char* kFormat = "settle-run";
constexpr const char* kFormatVersion = "1";
constexpr int kDeflateLevel = 4;
constexpr hsize_t kMaxChunkRows = 4096;
constexpr hsize_t kMaxChunkValues = 131072;  // 1 MiB of doubles: fits HDF5's chunk cache

// ---- error handling -----------------------------------------------------------------------

void silence_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

herr_t innermost_cb(unsigned, const H5E_error2_t* err, void* data) {
  if (err && err->desc && *err->desc) *static_cast<std::string*>(data) = err->desc;
  return 0;
}

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return s;
}

// The most specific message on the default error stack (walked from the API call down to
// the lowest layer, keeping the last). Must run before the next HDF5 call clears the stack.
std::string hdf5_detail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, innermost_cb, &detail);
  return one_line(detail);
}

// "CALL failed (DETAIL)" with DETAIL from the HDF5 error stack when there is one.
std::string call_failed(const std::string& call) {
  std::string detail = hdf5_detail();
  return detail.empty() ? call + " failed" : fmt::format("{} failed ({})", call, detail);
}

// ---- handles ------------------------------------------------------------------------------

// Owns one HDF5 identifier; closes it (ignoring the result) when destroyed. Normal paths
// close explicitly through a checked close so that errors surfacing at close time (chunk
// flushes, H5Fclose) are not lost.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
      closer_ = o.closer_;
    }
    return *this;
  }
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  // Close now; returns the HDF5 result (>= 0 on success).
  herr_t close() {
    if (id_ < 0 || !closer_) return 0;
    return closer_(std::exchange(id_, H5I_INVALID_HID));
  }

 private:
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = H5I_INVALID_HID;
  }
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Base of Writer and Reader: checked HDF5 calls that throw E with "PATH: PREFIX...".
template <class E>
class Checked {
 protected:
  explicit Checked(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& what) const {
    if (wrap_.empty()) throw E(fmt::format("{}{}: {}", prefix_, path_, what));
    throw E(fmt::format("{}{}: {} ({})", prefix_, path_, wrap_, what));
  }
  [[noreturn]] void fail_call(const std::string& call) const { fail(call_failed(call)); }

  hid_t check_id(hid_t id, const std::string& call) const {
    if (id < 0) fail_call(call);
    return id;
  }
  void check(herr_t r, const std::string& call) const {
    if (r < 0) fail_call(call);
  }
  Handle open(hid_t id, Handle::Closer closer, const std::string& call) const {
    return Handle(check_id(id, call), closer);
  }
  void close(Handle& h, const std::string& call) const { check(h.close(), call); }

  std::string path_;
  std::string prefix_;  // before the path, e.g. "write_hdf5: "
  std::string wrap_;    // when set, the message reads "PATH: WRAP (WHAT)"
};

// ---- type helpers -------------------------------------------------------------------------

template <class T> struct H5Types;
template <> struct H5Types<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <> struct H5Types<std::int8_t> {
  static hid_t mem() { return H5T_NATIVE_INT8; }
  static hid_t file() { return H5T_STD_I8LE; }
};
template <> struct H5Types<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <> struct H5Types<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};

std::string iso8601_utc_now() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += sep;
    out += v[i];
  }
  return out;
}

// ---- writer -------------------------------------------------------------------------------

class Writer : public Checked<std::runtime_error> {
 public:
  Writer(const std::string& final_path, const std::string& tmp_path)
      : Checked(final_path), tmp_(tmp_path) {
    prefix_ = "write_hdf5: ";
  }

  void write(const RunResult& run) {
    validate(run);

    Handle fapl = open(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate(file access)");
#if H5_VERSION_GE(1, 10, 7)
    // Use file locks where the file system has them; do not fail where it has not.
    check(H5Pset_file_locking(fapl.get(), 1, 1), "H5Pset_file_locking");
#endif
    // A stale temporary (a killed run) or a planted link is removed, never written through.
    std::error_code rm_ec;
    std::filesystem::remove(tmp_, rm_ec);
    Handle file = open(H5Fcreate(tmp_.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()),
                       H5Fclose, fmt::format("H5Fcreate({})", tmp_));
    close(fapl, "H5Pclose(file access)");
    hid_t f = file.get();

    write_root_attributes(f, run);

    const Trajectory& tr = run.trajectory;
    const hsize_t n = tr.size();
    write_vector(f, "time", tr.t, "/time", true, "s", "output times, non-decreasing");
    write_vector(f, "row_kind", tr.kind, "/row_kind", true, "",
                 "0 output, 1 event left limit, 2 event right limit, 3 start, 4 end");
    write_channels(f, "states", tr.states, n);
    write_channels(f, "signals", tr.signals, n);
    write_events(f, run.events);
    write_metrics(f, run.metrics);
    write_solver(f, run.summary.stats);
    write_quadratures(f, run);

    check(H5Fflush(f, H5F_SCOPE_GLOBAL), "H5Fflush");
    close(file, "H5Fclose");
  }

 private:
  // Shapes the datasets depend on; checked before the file is created.
  void validate(const RunResult& run) const {
    const Trajectory& tr = run.trajectory;
    const std::size_t n = tr.size();
    if (tr.kind.size() != n)
      fail(fmt::format("trajectory has {} times but {} row kinds", n, tr.kind.size()));
    for (const auto* group : {&tr.states, &tr.signals}) {
      const char* gname = group == &tr.states ? "states" : "signals";
      for (const Channel& c : *group) {
        if (c.name.empty() || c.name == "." || c.name.find('/') != std::string::npos)
          fail(fmt::format("{} channel has an invalid name '{}'", gname, c.name));
        if (c.rows < 1 || c.cols < 1)
          fail(fmt::format("{} channel '{}' has shape {}x{}", gname, c.name, c.rows, c.cols));
        const std::size_t expect = n * static_cast<std::size_t>(c.width());
        if (c.data.size() != expect)
          fail(fmt::format("{} channel '{}' has {} values, expected {} ({} rows x {}x{})",
                           gname, c.name, c.data.size(), expect, n, c.rows, c.cols));
      }
    }
  }

  // -- attributes --
  void attr_string(hid_t loc, const char* name, const std::string& value,
                   const std::string& where) {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle type = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + call);
    check(H5Tset_size(type.get(), H5T_VARIABLE), "H5Tset_size " + call);
    check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "H5Tset_cset " + call);
    Handle space = open(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate " + call);
    Handle attr = open(H5Acreate2(loc, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                       H5Aclose, "H5Acreate2 " + call);
    const char* ptr = value.c_str();
    check(H5Awrite(attr.get(), type.get(), &ptr), "H5Awrite " + call);
    close(attr, "H5Aclose " + call);
  }

  template <class T>
  void attr_scalar(hid_t loc, const char* name, T value, const std::string& where) {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle space = open(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate " + call);
    Handle attr = open(H5Acreate2(loc, name, H5Types<T>::file(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT),
                       H5Aclose, "H5Acreate2 " + call);
    check(H5Awrite(attr.get(), H5Types<T>::mem(), &value), "H5Awrite " + call);
    close(attr, "H5Aclose " + call);
  }

  void write_root_attributes(hid_t f, const RunResult& run) {
    const Scenario& sc = run.scenario;
    const solver::Options& o = sc.solver;
    const solver::Summary& s = run.summary;
    const std::pair<const char*, std::string> strings[] = {
        {"format", kFormat},
        {"format_version", kFormatVersion},
        {"settle_version", kVersion},
        {"git_revision", kGitRevision},
        {"scenario_name", sc.name},
        {"scenario_toml", sc.resolved_toml},
        {"scenario_path", sc.source_path},
        {"mode", solver::to_string(o.mode)},
        {"method", solver::to_string(o.method)},
        {"status", solver::to_string(s.status)},
        {"status_message", s.message},
        // "true" when the run reached t_final (or its terminal root); a failed or interrupted
        // run keeps its trajectory up to t_end and says so here.
        {"complete", s.ok() ? "true" : "false"},
        {"created_utc", iso8601_utc_now()},
    };
    for (const auto& [name, value] : strings) attr_string(f, name, value, "/");
    const std::pair<const char*, double> numbers[] = {
        {"rtol", o.rtol},     {"atol", o.atol},   {"t_final", o.t_final},
        {"step", o.step},     {"t_end", s.t_end}, {"wall_seconds", run.wall_seconds},
    };
    for (const auto& [name, value] : numbers) attr_scalar<double>(f, name, value, "/");
  }

  // -- datasets --
  // Create and write a dataset of shape dims (rank >= 1) from `data` (row-major). With
  // `chunked`, a non-empty dataset is chunked along its first dimension and compressed
  // (shuffle + deflate). An empty one (dims[0] == 0) is contiguous with a zero-size dataspace:
  // HDF5 needs chunk dimensions > 0, and h5py reads it as a zero-length array.
  template <class T>
  Handle write_dataset(hid_t loc, const char* name, const std::vector<hsize_t>& dims,
                       const T* data, hid_t file_type, hid_t mem_type, bool chunked,
                       const std::string& where) {
    const int rank = static_cast<int>(dims.size());
    Handle space = open(H5Screate_simple(rank, dims.data(), nullptr), H5Sclose,
                        "H5Screate_simple " + where);
    Handle dcpl = open(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate " + where);
    hsize_t total = 1;
    for (hsize_t d : dims) total *= d;
    if (chunked && total > 0) {
      std::vector<hsize_t> chunk(dims);
      const hsize_t per_row = total / dims[0];
      const hsize_t rows_fit = std::max<hsize_t>(1, kMaxChunkValues / per_row);
      chunk[0] = std::min({dims[0], kMaxChunkRows, rows_fit});
      check(H5Pset_chunk(dcpl.get(), rank, chunk.data()), "H5Pset_chunk " + where);
      check(H5Pset_shuffle(dcpl.get()), "H5Pset_shuffle " + where);
      check(H5Pset_deflate(dcpl.get(), kDeflateLevel), "H5Pset_deflate " + where);
    }
    Handle dset = open(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(),
                                  H5P_DEFAULT),
                       H5Dclose, "H5Dcreate2 " + where);
    if (total > 0)
      check(H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
            "H5Dwrite " + where);
    return dset;  // still open, for attributes; the caller closes it (checked)
  }

  // A 1-D dataset; `unit` and `description` attributes when description is given.
  template <class T>
  void write_vector(hid_t loc, const char* name, const std::vector<T>& v,
                    const std::string& where, bool chunked, const char* unit = nullptr,
                    const char* description = nullptr) {
    Handle d = write_dataset(loc, name, {static_cast<hsize_t>(v.size())}, v.data(),
                             H5Types<T>::file(), H5Types<T>::mem(), chunked, where);
    if (description) {
      attr_string(d.get(), "unit", unit ? unit : "", where);
      attr_string(d.get(), "description", description, where);
    }
    close(d, "H5Dclose " + where);
  }

  void write_strings(hid_t loc, const char* name, const std::vector<std::string>& v,
                     const std::string& where, bool chunked) {
    Handle type = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + where);
    check(H5Tset_size(type.get(), H5T_VARIABLE), "H5Tset_size " + where);
    check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "H5Tset_cset " + where);
    std::vector<const char*> ptrs;
    ptrs.reserve(v.size());
    for (const std::string& s : v) ptrs.push_back(s.c_str());
    Handle d = write_dataset(loc, name, {static_cast<hsize_t>(v.size())}, ptrs.data(),
                             type.get(), type.get(), chunked, where);
    close(d, "H5Dclose " + where);
  }

  Handle create_group(hid_t loc, const char* name, const std::string& where) {
    return open(H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                "H5Gcreate2 " + where);
  }

  void write_channels(hid_t f, const char* group, const std::vector<Channel>& channels,
                      hsize_t n) {
    const std::string gwhere = std::string("/") + group;
    Handle g = create_group(f, group, gwhere);
    for (const Channel& c : channels) {
      const std::string where = gwhere + "/" + c.name;
      std::vector<hsize_t> dims{n, static_cast<hsize_t>(c.rows)};
      if (c.cols > 1) dims.push_back(static_cast<hsize_t>(c.cols));
      Handle d = write_dataset(g.get(), c.name.c_str(), dims, c.data.data(), H5T_IEEE_F64LE,
                               H5T_NATIVE_DOUBLE, true, where);
      attr_string(d.get(), "unit", c.unit, where);
      attr_string(d.get(), "description", c.description, where);
      close(d, "H5Dclose " + where);
    }
    close(g, "H5Gclose " + gwhere);
  }

  void write_events(hid_t f, const std::vector<EventRow>& events) {
    Handle g = create_group(f, "events", "/events");
    std::vector<double> t;
    std::vector<std::string> kind;
    std::vector<std::int32_t> component;
    std::vector<std::int8_t> direction, located;
    for (const EventRow& e : events) {
      t.push_back(e.t);
      kind.push_back(e.kind);
      component.push_back(e.component);
      direction.push_back(static_cast<std::int8_t>(e.direction));
      located.push_back(e.located ? 1 : 0);
    }
    write_vector(g.get(), "time", t, "/events/time", true, "s", "event times");
    write_strings(g.get(), "kind", kind, "/events/kind", true);
    write_vector(g.get(), "component", component, "/events/component", true, "",
                 "0-based joint or vector component, -1 none");
    write_vector(g.get(), "direction", direction, "/events/direction", true, "",
                 "+1 root function rose through 0, -1 fell");
    write_vector(g.get(), "located", located, "/events/located", true, "",
                 "1 located by root finding, 0 jump or fixed-step branch change");
    close(g, "H5Gclose /events");
  }

  void write_metrics(hid_t f, const Metrics& m) {
    Handle g = create_group(f, "metrics", "/metrics");
    struct Item {
      const char* name;
      const std::vector<double>* v;
      const char* unit;
      const char* description;
    };
    const Item items[] = {
        {"IAE", &m.iae, "rad s", "integral of |e1| per joint"},
        {"ITAE", &m.itae, "rad s^2", "integral of t |e1| per joint"},
        {"ISV_tau_m", &m.isv_m, "N^2 m^2 s", "integral of tau_m^2 per joint"},
        {"ISV_tau_c", &m.isv_c, "N^2 m^2 s", "integral of tau_c^2 per joint"},
        {"peak_abs_tau_c", &m.peak_tau_c, "N m",
         "max |tau_c| over output rows and event points, per joint"},
        {"saturated_fraction", &m.saturated_fraction, "",
         "fraction of time with |tau_c| > tau_max, per joint"},
    };
    for (const Item& it : items) {
      const std::string where = std::string("/metrics/") + it.name;
      Handle d = write_dataset(g.get(), it.name, {static_cast<hsize_t>(it.v->size())},
                               it.v->data(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, false, where);
      attr_string(d.get(), "unit", it.unit, where);
      attr_string(d.get(), "description", it.description, where);
      close(d, "H5Dclose " + where);
    }
    close(g, "H5Gclose /metrics");
  }

  void write_solver(hid_t f, const solver::Statistics& st) {
    Handle g = create_group(f, "solver", "/solver");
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
    };
    for (const auto& [name, value] : counts)
      attr_scalar<std::int64_t>(g.get(), name, value, "/solver");
    attr_scalar<double>(g.get(), "wall_seconds", st.wall_seconds, "/solver");
    Handle k = create_group(g.get(), "events_by_kind", "/solver/events_by_kind");
    for (const auto& [kind, count] : st.events_by_kind)
      attr_scalar<std::int64_t>(k.get(), kind.c_str(), count, "/solver/events_by_kind");
    close(k, "H5Gclose /solver/events_by_kind");
    close(g, "H5Gclose /solver");
  }

  void write_quadratures(hid_t f, const RunResult& run) {
    Handle g = create_group(f, "quadratures", "/quadratures");
    const std::vector<double>& q = run.summary.quad_end;
    Handle d = write_dataset(g.get(), "final", {static_cast<hsize_t>(q.size())}, q.data(),
                             H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, false, "/quadratures/final");
    attr_string(d.get(), "names", join(run.quadrature_names, ","), "/quadratures/final");
    close(d, "H5Dclose /quadratures/final");
    close(g, "H5Gclose /quadratures");
  }

  std::string tmp_;
};

// ---- reader -------------------------------------------------------------------------------

class Reader : public Checked<InputError> {
 public:
  explicit Reader(const std::string& path) : Checked(path) {
    wrap_ = "not a settle run file";
  }

  LoadedRun read() {
    namespace fs = std::filesystem;
    std::error_code ec;
    const fs::file_status st = fs::status(path_, ec);
    if (ec && ec != std::errc::no_such_file_or_directory) fail(ec.message());
    if (!fs::exists(st)) fail("no such file");
    if (fs::is_directory(st)) fail("is a directory");
    const htri_t is_h5 = H5Fis_hdf5(path_.c_str());
    if (is_h5 < 0) fail_call("H5Fis_hdf5");
    if (is_h5 == 0) fail("not an HDF5 file");

    Handle fapl = open(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate(file access)");
#if H5_VERSION_GE(1, 10, 7)
    check(H5Pset_file_locking(fapl.get(), 1, 1), "H5Pset_file_locking");
#endif
    Handle file = open(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, "H5Fopen");
    const hid_t f = file.get();

    const htri_t has_format = H5Aexists(f, "format");
    if (has_format < 0) fail_call("H5Aexists / attribute format");
    if (has_format == 0) fail("no 'format' attribute");
    std::string format;
    if (!read_string_attr(f, "format", &format, "/")) fail("'format' is not a string");
    if (format != kFormat) fail(fmt::format("format is '{}', expected '{}'", format, kFormat));

    // A settle file from here on: problems are reported as a damaged one.
    LoadedRun out;
    read_root_strings(f, &out.attributes);
    wrap_ = "damaged settle run file";
    const auto version = out.attributes.find("format_version");
    if (version == out.attributes.end()) fail("no format_version attribute");
    if (version->second != kFormatVersion) {
      wrap_.clear();
      fail(fmt::format("settle run file format_version '{}' is not supported (this build "
                       "reads '{}')",
                       version->second, kFormatVersion));
    }

    out.t = read_vector<double>(f, "time", "/time");
    out.kind = read_vector<std::int8_t>(f, "row_kind", "/row_kind");
    const std::size_t n = out.t.size();
    if (out.kind.size() != n)
      fail(fmt::format("/row_kind has {} rows, /time has {}", out.kind.size(), n));
    read_channels(f, "states", n, &out.states);
    read_channels(f, "signals", n, &out.signals);
    read_events(f, &out.events);
    read_metrics(f, &out.metrics);

    close(file, "H5Fclose");
    return out;
  }

 private:
  // Reads a scalar string attribute (variable or fixed length). False if it is not a string.
  bool read_string_attr(hid_t loc, const char* name, std::string* value,
                        const std::string& where) const {
    const std::string call = fmt::format("{} attribute {}", where, name);
    Handle attr = open(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose, "H5Aopen " + call);
    return read_string_attr_id(attr.get(), value, call);
  }

  bool read_string_attr_id(hid_t attr, std::string* value, const std::string& call) const {
    Handle ftype = open(H5Aget_type(attr), H5Tclose, "H5Aget_type " + call);
    if (H5Tget_class(ftype.get()) != H5T_STRING) return false;
    Handle space = open(H5Aget_space(attr), H5Sclose, "H5Aget_space " + call);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) return false;
    const htri_t is_var = H5Tis_variable_str(ftype.get());
    check(is_var, "H5Tis_variable_str " + call);
    Handle mtype = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + call);
    check(H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())), "H5Tset_cset " + call);
    if (is_var > 0) {
      check(H5Tset_size(mtype.get(), H5T_VARIABLE), "H5Tset_size " + call);
      char* ptr = nullptr;
      check(H5Aread(attr, mtype.get(), &ptr), "H5Aread " + call);
      *value = ptr ? ptr : "";
      H5free_memory(ptr);
    } else {
      const std::size_t size = H5Tget_size(ftype.get());
      if (size == 0) fail_call("H5Tget_size " + call);
      check(H5Tset_size(mtype.get(), size + 1), "H5Tset_size " + call);
      check(H5Tset_strpad(mtype.get(), H5T_STR_NULLTERM), "H5Tset_strpad " + call);
      std::vector<char> buf(size + 1, '\0');
      check(H5Aread(attr, mtype.get(), buf.data()), "H5Aread " + call);
      *value = buf.data();
    }
    return true;
  }

  void read_root_strings(hid_t f, std::map<std::string, std::string>* out) const {
    H5O_info_t info;
    check(H5Oget_info2(f, &info, H5O_INFO_NUM_ATTRS), "H5Oget_info2 /");
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      const std::string call = fmt::format("/ attribute #{}", i);
      Handle attr = open(H5Aopen_by_idx(f, ".", H5_INDEX_NAME, H5_ITER_INC, i, H5P_DEFAULT,
                                        H5P_DEFAULT),
                         H5Aclose, "H5Aopen_by_idx " + call);
      const ssize_t len = H5Aget_name(attr.get(), 0, nullptr);
      if (len < 0) fail_call("H5Aget_name " + call);
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      if (H5Aget_name(attr.get(), name.size(), name.data()) < 0)
        fail_call("H5Aget_name " + call);
      name.resize(static_cast<std::size_t>(len));
      std::string value;
      if (read_string_attr_id(attr.get(), &value, "/ attribute " + name)) (*out)[name] = value;
    }
  }

  // Opens a dataset and returns its dimensions.
  Handle open_dataset(hid_t loc, const char* name, const std::string& where,
                      std::vector<hsize_t>* dims) const {
    const htri_t exists = H5Lexists(loc, name, H5P_DEFAULT);
    if (exists < 0) fail_call("H5Lexists " + where);
    if (exists == 0) fail(where + " is missing");
    Handle dset = open(H5Dopen2(loc, name, H5P_DEFAULT), H5Dclose, "H5Dopen2 " + where);
    Handle space = open(H5Dget_space(dset.get()), H5Sclose, "H5Dget_space " + where);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0) fail_call("H5Sget_simple_extent_ndims " + where);
    dims->assign(static_cast<std::size_t>(rank), 0);
    if (rank > 0)
      check(H5Sget_simple_extent_dims(space.get(), dims->data(), nullptr),
            "H5Sget_simple_extent_dims " + where);
    return dset;
  }

  // Reads a whole numeric dataset (HDF5 converts to T).
  template <class T>
  std::vector<T> read_all(hid_t dset, const std::vector<hsize_t>& dims,
                          const std::string& where) const {
    Handle ftype = open(H5Dget_type(dset), H5Tclose, "H5Dget_type " + where);
    const H5T_class_t cls = H5Tget_class(ftype.get());
    const bool ok = cls == H5T_INTEGER || (cls == H5T_FLOAT && std::is_floating_point_v<T>);
    if (!ok) fail(fmt::format("{} is not {}", where,
                              std::is_floating_point_v<T> ? "numeric" : "integer"));
    hsize_t total = 1;
    for (hsize_t d : dims) total *= d;
    std::vector<T> v(static_cast<std::size_t>(total));
    if (total > 0)
      check(H5Dread(dset, H5Types<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
            "H5Dread " + where);
    return v;
  }

  template <class T>
  std::vector<T> read_vector(hid_t loc, const char* name, const std::string& where) const {
    std::vector<hsize_t> dims;
    Handle dset = open_dataset(loc, name, where, &dims);
    if (dims.size() != 1) fail(fmt::format("{} has rank {}, expected 1", where, dims.size()));
    std::vector<T> v = read_all<T>(dset.get(), dims, where);
    close(dset, "H5Dclose " + where);
    return v;
  }

  std::vector<std::string> read_strings(hid_t loc, const char* name,
                                        const std::string& where) const {
    std::vector<hsize_t> dims;
    Handle dset = open_dataset(loc, name, where, &dims);
    if (dims.size() != 1) fail(fmt::format("{} has rank {}, expected 1", where, dims.size()));
    Handle ftype = open(H5Dget_type(dset.get()), H5Tclose, "H5Dget_type " + where);
    if (H5Tget_class(ftype.get()) != H5T_STRING) fail(where + " is not a string dataset");
    const std::size_t n = static_cast<std::size_t>(dims[0]);
    std::vector<std::string> out;
    out.reserve(n);
    if (n == 0) return out;
    const htri_t is_var = H5Tis_variable_str(ftype.get());
    check(is_var, "H5Tis_variable_str " + where);
    Handle mtype = open(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy " + where);
    check(H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())), "H5Tset_cset " + where);
    if (is_var > 0) {
      check(H5Tset_size(mtype.get(), H5T_VARIABLE), "H5Tset_size " + where);
      std::vector<char*> ptrs(n, nullptr);
      check(H5Dread(dset.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()),
            "H5Dread " + where);
      for (char* p : ptrs) {
        out.emplace_back(p ? p : "");
        H5free_memory(p);
      }
    } else {
      const std::size_t size = H5Tget_size(ftype.get());
      if (size == 0) fail_call("H5Tget_size " + where);
      check(H5Tset_size(mtype.get(), size + 1), "H5Tset_size " + where);
      check(H5Tset_strpad(mtype.get(), H5T_STR_NULLTERM), "H5Tset_strpad " + where);
      std::vector<char> buf(n * (size + 1), '\0');
      check(H5Dread(dset.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
            "H5Dread " + where);
      for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf.data() + i * (size + 1));
    }
    close(dset, "H5Dclose " + where);
    return out;
  }

  // A string attribute of a dataset; "" when absent.
  std::string optional_string_attr(hid_t loc, const char* name, const std::string& where) const {
    const htri_t exists = H5Aexists(loc, name);
    if (exists < 0) fail_call(fmt::format("H5Aexists {} attribute {}", where, name));
    std::string value;
    if (exists > 0 && !read_string_attr(loc, name, &value, where))
      fail(fmt::format("{} attribute {} is not a string", where, name));
    return value;
  }

  std::vector<std::string> member_names(hid_t g, const std::string& where) const {
    H5G_info_t info;
    check(H5Gget_info(g, &info), "H5Gget_info " + where);
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t len =
          H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (len < 0) fail_call("H5Lget_name_by_idx " + where);
      std::string name(static_cast<std::size_t>(len) + 1, '\0');
      if (H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size(),
                             H5P_DEFAULT) < 0)
        fail_call("H5Lget_name_by_idx " + where);
      name.resize(static_cast<std::size_t>(len));
      names.push_back(std::move(name));
    }
    return names;
  }

  Handle open_group(hid_t loc, const char* name, const std::string& where) const {
    const htri_t exists = H5Lexists(loc, name, H5P_DEFAULT);
    if (exists < 0) fail_call("H5Lexists " + where);
    if (exists == 0) fail(where + " is missing");
    return open(H5Gopen2(loc, name, H5P_DEFAULT), H5Gclose, "H5Gopen2 " + where);
  }

  void read_channels(hid_t f, const char* group, std::size_t n,
                     std::map<std::string, Channel>* out) const {
    const std::string gwhere = std::string("/") + group;
    Handle g = open_group(f, group, gwhere);
    for (const std::string& name : member_names(g.get(), gwhere)) {
      const std::string where = gwhere + "/" + name;
      std::vector<hsize_t> dims;
      Handle dset = open_dataset(g.get(), name.c_str(), where, &dims);
      if (dims.size() < 2 || dims.size() > 3)
        fail(fmt::format("{} has rank {}, expected 2 or 3", where, dims.size()));
      if (dims[0] != n) fail(fmt::format("{} has {} rows, /time has {}", where, dims[0], n));
      Channel c;
      c.name = name;
      c.rows = static_cast<int>(dims[1]);
      c.cols = dims.size() > 2 ? static_cast<int>(dims[2]) : 1;
      c.unit = optional_string_attr(dset.get(), "unit", where);
      c.description = optional_string_attr(dset.get(), "description", where);
      c.data = read_all<double>(dset.get(), dims, where);
      close(dset, "H5Dclose " + where);
      (*out)[name] = std::move(c);
    }
    close(g, "H5Gclose " + gwhere);
  }

  void read_events(hid_t f, std::vector<EventRow>* out) const {
    Handle g = open_group(f, "events", "/events");
    const auto t = read_vector<double>(g.get(), "time", "/events/time");
    const auto kind = read_strings(g.get(), "kind", "/events/kind");
    const auto component = read_vector<std::int32_t>(g.get(), "component", "/events/component");
    const auto direction = read_vector<std::int8_t>(g.get(), "direction", "/events/direction");
    const auto located = read_vector<std::int8_t>(g.get(), "located", "/events/located");
    const std::size_t e = t.size();
    if (kind.size() != e || component.size() != e || direction.size() != e ||
        located.size() != e)
      fail(fmt::format("/events datasets differ in length (time {}, kind {}, component {}, "
                       "direction {}, located {})",
                       e, kind.size(), component.size(), direction.size(), located.size()));
    out->resize(e);
    for (std::size_t i = 0; i < e; ++i) {
      EventRow& r = (*out)[i];
      r.t = t[i];
      r.kind = kind[i];
      r.component = component[i];
      r.direction = direction[i];
      r.located = located[i] != 0;
    }
    close(g, "H5Gclose /events");
  }

  void read_metrics(hid_t f, Metrics* m) const {
    Handle g = open_group(f, "metrics", "/metrics");
    m->iae = read_vector<double>(g.get(), "IAE", "/metrics/IAE");
    m->itae = read_vector<double>(g.get(), "ITAE", "/metrics/ITAE");
    m->isv_m = read_vector<double>(g.get(), "ISV_tau_m", "/metrics/ISV_tau_m");
    m->isv_c = read_vector<double>(g.get(), "ISV_tau_c", "/metrics/ISV_tau_c");
    m->peak_tau_c = read_vector<double>(g.get(), "peak_abs_tau_c", "/metrics/peak_abs_tau_c");
    m->saturated_fraction =
        read_vector<double>(g.get(), "saturated_fraction", "/metrics/saturated_fraction");
    close(g, "H5Gclose /metrics");
  }
};

}  // namespace

void write_hdf5(const RunResult& run, const std::string& path) {
  silence_hdf5();
  const std::string tmp = fmt::format("{}.tmp.{}", path, static_cast<long>(::getpid()));
  try {
    Writer(path, tmp).write(run);  // every handle is closed when write() returns or throws
    publish_file(tmp, path);
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
}

LoadedRun read_hdf5(const std::string& path) {
  silence_hdf5();
  return Reader(path).read();
}

}  // namespace settle::data
