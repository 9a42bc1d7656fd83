// settle/campaign: campaign.h5, its writer, reader and the merge of shards (run.hpp; layout in
// docs/campaign.md).
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "campaign/internal.hpp"
#include "campaign/run.hpp"
#include "data/h5base.hpp"
#include "data/process.hpp"
#include "data/run.hpp"

namespace settle::campaign {
namespace {

using namespace data::h5;

constexpr const char* kFormat = "settle-campaign";
constexpr const char* kFormatVersion = "2";  // 2: the Theorem 1 measures reach_v1, bound_eq36, eta

class Writer : public CampaignWriter {
 public:
  explicit Writer(const std::string& path) : CampaignWriter(path, "campaign: ") {}

  void write(const std::string& tmp, const Spec& spec, const Results& r, const Shard& shard, const std::string& state) {
    Handle file = create_file(tmp);
    const hid_t f = file.get();
    provenance(f, spec, kFormat, kFormatVersion);
    const std::pair<const char*, std::string> strings[] = {
        {"sampler", to_string(spec.sampler)},
        // "running" (a checkpoint, or a process that was killed), "complete", "partial"
        // (--max-samples), "interrupted"; every state but "complete" is resumable.
        {"state", state},
        {"shard", shard.text()},
    };
    for (const auto& [name, value] : strings) attr_string(f, name, value, "/");
    attr_scalar<std::int64_t>(f, "seed", static_cast<std::int64_t>(spec.seed), "/");
    attr_scalar<std::int64_t>(f, "samples", static_cast<std::int64_t>(r.n), "/");
    attr_scalar<std::int64_t>(f, "recorded", static_cast<std::int64_t>(r.completed()), "/");
    attr_scalar<double>(f, "confidence", spec.confidence, "/");
    const std::size_t n = r.n, d = r.d, J = r.joints, C = r.claims;
    {
      Handle g = create_group(f, "inputs", "/inputs");
      std::vector<std::string> names, dist;
      for (const auto& i : spec.inputs) names.push_back(i.name()), dist.push_back(i.describe());
      write_strings(g.get(), "name", names, "/inputs/name", false);
      write_strings(g.get(), "distribution", dist, "/inputs/distribution", false);
      matrix(g.get(), "u", {n, d}, r.u, "/inputs/u", "each sample's point of the unit cube (the sampler's)");
      matrix(g.get(), "x", {n, d}, r.x, "/inputs/x", "each sample's input values, in the order of /inputs/name");
      close(g, "H5Gclose /inputs");
    }
    {
      Handle g = create_group(f, "samples", "/samples");
      write_vector(g.get(), "status", r.status, "/samples/status", n > 1);
      std::string legend;
      std::vector<std::int8_t> codes = {kNotRun};
      for (int s = 0; s <= static_cast<int>(solver::Status::Diverged); ++s) codes.push_back(static_cast<std::int8_t>(s));
      codes.push_back(kBuildError);
      for (std::int8_t s : codes) legend += fmt::format("{}{} {}", legend.empty() ? "" : ", ", s, status_name(s));
      attr_string(g.get(), "status_legend", legend, "/samples");
      write_strings(g.get(), "message", r.message, "/samples/message", n > 1);
      std::vector<std::int8_t> done(r.done.begin(), r.done.end());
      write_vector(g.get(), "done", done, "/samples/done", n > 1);
      matrix(g.get(), "wall", {n}, r.wall, "/samples/wall", "wall time of the sample [s] (the one column that varies run to run)");
      close(g, "H5Gclose /samples");
    }
    {
      Handle g = create_group(f, "measures", "/measures");
      for (std::size_t m = 0; m < measures().size(); ++m) {
        const MeasureInfo& info = measures()[m];
        const std::string where = std::string("/measures/") + info.name;
        std::vector<std::size_t> shape{n};
        if (info.per_joint) shape.push_back(J);
        matrix(g.get(), info.name, shape, r.measure[m], where, info.doc, info.unit);
      }
      close(g, "H5Gclose /measures");
    }
    {
      Handle g = create_group(f, "claims", "/claims");
      std::vector<std::string> names, kinds, text;
      for (const auto& c : spec.claims) names.push_back(c.name), kinds.push_back(c.kind_name()), text.push_back(c.describe());
      write_strings(g.get(), "name", names, "/claims/name", false);
      write_strings(g.get(), "kind", kinds, "/claims/kind", false);
      write_strings(g.get(), "description", text, "/claims/description", false);
      matrix(g.get(), "robustness", {n, C}, r.robustness, "/claims/robustness",
             "signed margin of each claim per sample (>= 0 holds, < 0 fails, NaN not applicable or undecided)");
      const auto stats = claim_stats(spec, r);
      std::vector<std::int64_t> ev, fail, undecided, worst_i;
      std::vector<double> frac, lo, hi, one, one_failed, worst;
      for (const auto& s : stats) {
        ev.push_back(static_cast<std::int64_t>(s.evaluated));
        fail.push_back(static_cast<std::int64_t>(s.failures));
        undecided.push_back(static_cast<std::int64_t>(s.undecided));
        frac.push_back(s.fraction), lo.push_back(s.lower), hi.push_back(s.upper), one.push_back(s.upper_one_sided);
        one_failed.push_back(s.upper_if_failed);
        worst.push_back(s.worst), worst_i.push_back(s.worst_sample);
      }
      write_vector(g.get(), "evaluated", ev, "/claims/evaluated", false);
      write_vector(g.get(), "failures", fail, "/claims/failures", false);
      write_vector(g.get(), "undecided", undecided, "/claims/undecided", false);
      matrix(g.get(), "fraction", {C}, frac, "/claims/fraction", "failures / evaluated");
      matrix(g.get(), "lower", {C}, lo, "/claims/lower", "two-sided Clopper-Pearson lower bound at /confidence");
      matrix(g.get(), "upper", {C}, hi, "/claims/upper", "two-sided Clopper-Pearson upper bound at /confidence");
      matrix(g.get(), "upper_one_sided", {C}, one, "/claims/upper_one_sided", "one-sided upper bound on the failure probability at /confidence");
      matrix(g.get(), "upper_if_failed", {C}, one_failed, "/claims/upper_if_failed",
             "the one-sided upper bound with every undecided sample counted as a failure");
      matrix(g.get(), "worst", {C}, worst, "/claims/worst", "smallest robustness over the samples");
      write_vector(g.get(), "worst_sample", worst_i, "/claims/worst_sample", false);
      close(g, "H5Gclose /claims");
    }
    finish_file(file);
  }
};

class Reader : public ReaderBase {
 public:
  explicit Reader(const std::string& path) : ReaderBase(path, "settle campaign file") {}
  Loaded read() {
    return guarded([&] { return read_unguarded(); });
  }

 private:
  std::vector<double> mat(hid_t f, const char* name, std::size_t rows, std::size_t cols) {
    std::vector<hsize_t> dims;
    const std::string where = std::string("/") + name;
    Handle d = open_dataset(f, name, where, &dims);
    auto v = read_all<double>(d.get(), dims, where);
    close(d, "H5Dclose " + where);
    if (v.size() != rows * cols) fail(fmt::format("{} has {} values, expected {} x {}", where, v.size(), rows, cols));
    return v;
  }

  Loaded read_unguarded() {
    std::map<std::string, std::string> attrs;
    Handle file = open_file(kFormat, kFormatVersion, &attrs);
    const hid_t f = file.get();
    Loaded L;
    L.campaign_text = attrs["campaign_toml"];
    L.campaign_path = attrs["campaign_path"];
    L.base_toml = attrs["base_scenario_toml"];
    L.state = attrs["state"];
    L.shard = attrs["shard"];
    Results& r = L.results;
    r.status = read_vector<std::int8_t>(f, "samples/status", "/samples/status");
    r.n = r.status.size();
    const auto names = read_strings(f, "inputs/name", "/inputs/name");
    r.d = names.size();
    const auto claims = read_strings(f, "claims/name", "/claims/name");
    r.claims = claims.size();
    r.u = mat(f, "inputs/u", r.n, r.d);
    r.x = mat(f, "inputs/x", r.n, r.d);
    r.message = read_strings(f, "samples/message", "/samples/message");
    if (r.message.size() != r.n) fail("/samples/message does not have one entry per sample");
    const auto done = read_vector<std::int8_t>(f, "samples/done", "/samples/done");
    if (done.size() != r.n) fail("/samples/done does not have one entry per sample");
    r.done.assign(done.begin(), done.end());
    r.wall = mat(f, "samples/wall", r.n, 1);
    {
      std::vector<hsize_t> dims;
      Handle d = open_dataset(f, "measures/iae", "/measures/iae", &dims);
      close(d, "H5Dclose /measures/iae");
      r.joints = dims.size() == 2 ? static_cast<std::size_t>(dims[1]) : 0;
    }
    for (const auto& m : measures())
      r.measure.push_back(mat(f, (std::string("measures/") + m.name).c_str(), r.n, m.per_joint ? r.joints : 1));
    r.robustness = mat(f, "claims/robustness", r.n, r.claims);
    return L;
  }
};

}  // namespace

void write_file(const std::string& path, const Spec& spec, const Results& r, const Shard& shard, const std::string& state) {
  write_published(path, [&](const std::string& tmp) { Writer(path).write(tmp, spec, r, shard, state); });
}

Loaded read_file(const std::string& path) { return Reader(path).read(); }

Results results_for(const Spec& spec, const Loaded& f, const std::string& path) {
  if (f.campaign_text != spec.text)
    throw data::InputError(fmt::format("{}: written for another campaign (its campaign_toml differs from {})", path, spec.path));
  if (f.base_toml != spec.base.resolved_toml)
    throw data::InputError(fmt::format("{}: written for another base scenario (its base_scenario_toml differs from {} as it loads now)",
                                       path, spec.base_path));
  const Results fresh(spec);
  const Results& r = f.results;
  if (r.n != fresh.n || r.d != fresh.d || r.joints != fresh.joints || r.claims != fresh.claims)
    throw data::InputError(fmt::format("{}: its table's shape does not match the campaign", path));
  return r;
}

Results merge(const Spec& spec, const std::vector<std::string>& paths) {
  Results out(spec);
  std::set<std::string> shards;
  for (const auto& p : paths) {
    const Loaded f = read_file(p);
    const Results r = results_for(spec, f, p);
    if (!shards.insert(f.shard).second)
      throw data::InputError(fmt::format("{}: shard {} is given twice", p, f.shard));
    for (std::size_t i = 0; i < r.n; ++i) {
      if (!r.done[i]) continue;
      if (out.done[i]) throw data::InputError(fmt::format("{}: sample {} is also in an earlier file", p, i));
      const std::size_t d = r.d, c = r.claims;
      std::copy_n(r.u.begin() + static_cast<std::ptrdiff_t>(i * d), d, out.u.begin() + static_cast<std::ptrdiff_t>(i * d));
      std::copy_n(r.x.begin() + static_cast<std::ptrdiff_t>(i * d), d, out.x.begin() + static_cast<std::ptrdiff_t>(i * d));
      out.status[i] = r.status[i];
      out.message[i] = r.message[i];
      for (std::size_t m = 0; m < out.measure.size(); ++m) {
        const std::size_t w = measures()[m].per_joint ? r.joints : 1;
        std::copy_n(r.measure[m].begin() + static_cast<std::ptrdiff_t>(i * w), w, out.measure[m].begin() + static_cast<std::ptrdiff_t>(i * w));
      }
      std::copy_n(r.robustness.begin() + static_cast<std::ptrdiff_t>(i * c), c, out.robustness.begin() + static_cast<std::ptrdiff_t>(i * c));
      out.wall[i] = r.wall[i];
      out.done[i] = 1;
    }
  }
  return out;
}

std::vector<std::string> plot_file(const std::string& path, const std::string& stem, std::string* error) {
  std::string log;
  const int rc = data::run_capture({data::python3(), data::tool_script("SETTLE_CAMPAIGN_PLOT_SCRIPT", "plot_campaign.py"), path, stem}, &log);
  error->clear();
  if (rc != 0) {
    *error = data::last_line(log);
    if (error->empty()) *error = fmt::format("plot_campaign.py exited with {}", rc);
  }
  return data::written_figures(log);
}

}  // namespace settle::campaign
