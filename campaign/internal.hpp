// settle/campaign internal: what the local threads and the MPI ranks share. A sample is
// evaluated into a Row away from the table; a Row travels between processes as bytes; the
// coordinator hands out the samples, stores the rows, writes the checkpoints and the progress,
// and serves remote processes through a Remote when there are any.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "campaign/run.hpp"
#include "campaign/sampling.hpp"
#include "data/h5base.hpp"
#include "data/run.hpp"

namespace settle::campaign {

// One sample's record, computed away from the table and copied in under the lock.
struct Row {
  std::vector<double> u, x;
  std::int8_t status = kNotRun;
  std::string message;
  std::vector<std::vector<double>> measure;
  std::vector<double> robustness;
  double wall = 0;
  bool interrupted = false;  // stopped by a signal: not recorded, rerun on --resume
};

// Sample i of the campaign: its simulation, measures and claims. A function of (spec, i) alone.
Row evaluate(const Spec& spec, const Design& design, std::size_t i);
// The same at any point u of the unit cube (the falsification's search).
Row evaluate_at(const Spec& spec, const std::vector<double>& u);

// A row as bytes for another process, and back (the sample index travels with it).
std::vector<char> pack(std::size_t i, const Row& row);
Row unpack(const std::vector<char>& bytes, std::size_t* i);

// Processes beyond this one that evaluate samples (MPI ranks).
class Remote {
 public:
  virtual ~Remote() = default;
  // Without blocking: keep each process supplied with samples from take() (a process with
  // none left waits, and takes part again in the next call: an adaptive grid's next level),
  // and hand each result it sent to put(). True while any still holds a sample.
  virtual bool serve(const std::function<std::optional<std::size_t>()>& take,
                     const std::function<void(std::size_t, const Row&)>& put) = 0;
};

// run() with `remote` processes working beside this one's threads (null: none). The remote
// processes wait between calls; their owner releases them at the end.
std::string run_with(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt, Remote* remote);

// The writers of campaign.h5 and falsify.h5: the root attributes they share (the format, the
// versions, the campaign and its base scenario as text, the time written).
class CampaignWriter : public data::h5::WriterBase {
 public:
  using WriterBase::WriterBase;

 protected:
  void provenance(hid_t f, const Spec& spec, const char* format, const char* version) {
    const std::pair<const char*, std::string> strings[] = {
        {"format", format},
        {"format_version", version},
        {"settle_version", data::kVersion},
        {"git_revision", data::kGitRevision},
        {"campaign_name", spec.name},
        {"campaign_path", spec.path},
        {"campaign_toml", spec.text},
        {"base_scenario_path", spec.base_path},
        {"base_scenario_toml", spec.base.resolved_toml},
        {"created_utc", data::h5::iso8601_utc_now()},
    };
    for (const auto& [name, value] : strings) attr_string(f, name, value, "/");
  }
};

}  // namespace settle::campaign
