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

#include "data/h5base.hpp"
#include "data/run.hpp"

namespace settle::data {

// kVersion and kGitRevision are generated at build time (cmake/git_revision.cmake).

namespace {

using namespace h5;

constexpr const char* kFormat = "settle-run";
constexpr const char* kFormatVersion = "2";

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += sep;
    out += v[i];
  }
  return out;
}

// ---- writer -------------------------------------------------------------------------------

class Writer : public WriterBase {
 public:
  explicit Writer(const std::string& final_path) : WriterBase(final_path, "write_hdf5: ") {}

  void write(const RunResult& run, const std::string& tmp) {
    validate(run);
    Handle file = create_file(tmp);
    hid_t f = file.get();
    const Trajectory& tr = run.trajectory;
    const hsize_t n = tr.size();
    write_vector(f, "time", tr.t, "/time", true, kTimeUnit, kTimeDescription);
    write_vector(f, "row_kind", tr.kind, "/row_kind", true, "", kKindDescription);
    write_channels(f, "states", tr.states, n);
    write_channels(f, "signals", tr.signals, n);
    write_rest(f, run);
    finish_file(file);
  }

 protected:
  static constexpr const char* kTimeUnit = "s";
  static constexpr const char* kTimeDescription = "output times, non-decreasing";
  static constexpr const char* kKindDescription = "0 output, 1 event left limit, 2 event right limit, 3 start, 4 end";

  // Everything but the trajectory's rows.
  void write_rest(hid_t f, const RunResult& run) {
    write_root_attributes(f, run);
    write_events(f, run.events);
    write_metrics(f, run.metrics);
    write_solver(f, run.summary.stats);
    write_quadratures(f, run);
  }

  // A channel's name must make a dataset name, and its shape a row.
  void check_channel(const char* gname, const Channel& c) const {
    if (c.name.empty() || c.name == "." || c.name.find('/') != std::string::npos)
      fail(fmt::format("{} channel has an invalid name '{}'", gname, c.name));
    if (c.rows < 1 || c.cols < 1)
      fail(fmt::format("{} channel '{}' has shape {}x{}", gname, c.name, c.rows, c.cols));
  }

  static std::vector<hsize_t> row_dims(const Channel& c) {
    std::vector<hsize_t> d{static_cast<hsize_t>(c.rows)};
    if (c.cols > 1) d.push_back(static_cast<hsize_t>(c.cols));
    return d;
  }
  void describe(hid_t d, const std::string& unit, const std::string& description, const std::string& where) {
    attr_string(d, "unit", unit, where);
    attr_string(d, "description", description, where);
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
        check_channel(gname, c);
        const std::size_t expect = n * static_cast<std::size_t>(c.width());
        if (c.data.size() != expect)
          fail(fmt::format("{} channel '{}' has {} values, expected {} ({} rows x {}x{})",
                           gname, c.name, c.data.size(), expect, n, c.rows, c.cols));
      }
    }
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
        {"method", solver::to_string(o.integrator())},
        {"status", solver::to_string(s.status)},
        {"status_message", s.message},
        // "true" when the run reached t_final (or its terminal root); a failed or interrupted
        // run keeps its trajectory up to t_end and says so here.
        {"complete", s.ok() ? "true" : "false"},
        // "suspect" when the run reached its end but the solver found a reason not to trust
        // it (an unsolvable sliding set, a cycle of modes, a burst of unlocated changes, ...);
        // `suspicions` names each, one line ("" when "trusted").
        {"trust", s.trusted() ? "trusted" : "suspect"},
        {"suspicions", s.suspicion_report()},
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

  void write_channels(hid_t f, const char* group, const std::vector<Channel>& channels,
                      hsize_t n) {
    const std::string gwhere = std::string("/") + group;
    Handle g = create_group(f, group, gwhere);
    for (const Channel& c : channels) {
      const std::string where = gwhere + "/" + c.name;
      std::vector<hsize_t> dims{n};
      for (hsize_t r : row_dims(c)) dims.push_back(r);
      Handle d = write_dataset(g.get(), c.name.c_str(), dims, c.data.data(), H5T_IEEE_F64LE,
                               H5T_NATIVE_DOUBLE, true, where);
      describe(d.get(), c.unit, c.description, where);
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
        {"arrivals", st.arrivals},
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

};

// ---- streaming writer ----------------------------------------------------------------------

// The same file as Writer::write, its rows appended a buffer at a time.
class StreamWriter final : public Writer {
 public:
  StreamWriter(const std::string& path, const std::string& tmp) : Writer(path) { file_ = create_file(tmp); }

  void begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) {
    n_states_ = states.size();
    const hid_t f = file_.get();
    time_ = column(f, "time", "/time", {}, H5T_IEEE_F64LE, kTimeUnit, kTimeDescription);
    kind_ = column(f, "row_kind", "/row_kind", {}, H5T_STD_I8LE, "", kKindDescription);
    for (const auto* group : {&states, &signals}) {
      const char* name = group == &states ? "states" : "signals";
      const std::string gwhere = std::string("/") + name;
      Handle g = create_group(f, name, gwhere);
      for (const Channel& c : *group) {
        check_channel(name, c);
        channels_.push_back(column(g.get(), c.name.c_str(), gwhere + "/" + c.name, row_dims(c), H5T_IEEE_F64LE,
                                   c.unit, c.description));
        channels_.back().width = static_cast<std::size_t>(c.width());
      }
      close(g, "H5Gclose " + gwhere);
    }
  }

  void row(double t, std::int8_t kind, const double* states, const double* signals) {
    time_.values.push_back(t);
    kinds_.push_back(kind);
    std::size_t k = 0;
    for (const double* v : {states, signals}) {
      const std::size_t end = v == states ? n_states_ : channels_.size();
      for (; k < end; ++k) {
        Column& c = channels_[k];
        c.values.insert(c.values.end(), v, v + c.width);
        v += c.width;
      }
    }
    if (kinds_.size() >= kMaxChunkRows) flush();
  }

  void finish(const RunResult& run) {
    flush();
    write_rest(file_.get(), run);
    for (Column* c : all()) close(c->dset, "H5Dclose " + c->where);
    finish_file(file_);
  }

 private:
  struct Column {
    Handle dset;
    std::string where;
    std::vector<hsize_t> dims;
    std::size_t width = 1;
    std::vector<double> values;
  };
  Column column(hid_t loc, const char* name, const std::string& where, std::vector<hsize_t> dims, hid_t type,
                const std::string& unit, const std::string& description) {
    Column c;
    c.dset = create_rows(loc, name, dims, type, where);
    describe(c.dset.get(), unit, description, where);
    c.where = where;
    c.dims = std::move(dims);
    return c;
  }
  std::vector<Column*> all() {
    std::vector<Column*> out{&time_, &kind_};
    for (Column& c : channels_) out.push_back(&c);
    return out;
  }
  void flush() {
    const hsize_t n = kinds_.size();
    if (n == 0) return;
    append_rows(time_.dset.get(), rows_, n, time_.dims, time_.values.data(), time_.where);
    append_rows(kind_.dset.get(), rows_, n, kind_.dims, kinds_.data(), kind_.where);
    for (Column& c : channels_) {
      append_rows(c.dset.get(), rows_, n, c.dims, c.values.data(), c.where);
      c.values.clear();
    }
    time_.values.clear();
    kinds_.clear();
    rows_ += n;
  }

  Handle file_;
  Column time_, kind_;
  std::vector<std::int8_t> kinds_;
  std::vector<Column> channels_;  // states, then signals
  std::size_t n_states_ = 0;      // of channels_
  hsize_t rows_ = 0;
};

// ---- reader -------------------------------------------------------------------------------

class Reader : public ReaderBase {
 public:
  explicit Reader(const std::string& path) : ReaderBase(path, "settle run file") {}

  LoadedRun read() {
    return guarded([&] { return read_unguarded(); });
  }

 private:
  // A channel's rows and columns (joints, network nodes): far above any arm's, and in an int.
  static constexpr hsize_t kMaxChannelWidth = 1 << 16;

  LoadedRun read_unguarded() {
    LoadedRun out;
    Handle file = open_file(kFormat, kFormatVersion, &out.attributes);
    const hid_t f = file.get();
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
      for (std::size_t d = 1; d < dims.size(); ++d)
        if (dims[d] < 1 || dims[d] > kMaxChannelWidth)
          fail(fmt::format("{} has a dimension of {}, expected 1 to {}", where, dims[d], kMaxChannelWidth));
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
  write_published(path, [&](const std::string& tmp) { Writer(path).write(run, tmp); });
}

struct RunFileStream::Impl {
  std::string path, tmp;
  std::unique_ptr<StreamWriter> writer;
  bool published = false;
};

RunFileStream::RunFileStream(const std::string& path) : impl_(std::make_unique<Impl>()) {
  silence_hdf5();
  impl_->path = path;
  impl_->tmp = temporary_name(path);
  try {
    impl_->writer = std::make_unique<StreamWriter>(path, impl_->tmp);
  } catch (...) {
    std::remove(impl_->tmp.c_str());
    throw;
  }
}

RunFileStream::~RunFileStream() {
  if (impl_->published) return;
  impl_->writer.reset();  // closes every handle
  std::remove(impl_->tmp.c_str());
}

void RunFileStream::begin(const std::vector<Channel>& states, const std::vector<Channel>& signals) {
  impl_->writer->begin(states, signals);
}

void RunFileStream::row(double t, std::int8_t kind, const double* states, const double* signals) {
  impl_->writer->row(t, kind, states, signals);
}

void RunFileStream::finish(const RunResult& run) {
  impl_->writer->finish(run);
  impl_->writer.reset();
  publish_file(impl_->tmp, impl_->path);  // removes the temporary when it throws
  impl_->published = true;
}

LoadedRun read_hdf5(const std::string& path) { return Reader(path).read(); }

}  // namespace settle::data
