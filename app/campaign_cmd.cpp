// settle/app: `settle campaign CAMPAIGN.toml [-o campaign.h5] [--threads N] [--shard k/N]
// [--resume [FILE]]` and `settle campaign merge -o OUT.h5 CAMPAIGN.toml SHARD.h5...`.
#include "app/campaign_cmd.hpp"

#include <fmt/core.h>

#include <charconv>
#include <cstdio>

#include <unistd.h>
#include <filesystem>
#include <optional>

#include "campaign/falsify.hpp"
#include "campaign/mpi.hpp"
#include "data/process.hpp"
#include "data/run.hpp"
#include "verify/verify.hpp"
#include "campaign/run.hpp"
#include "data/scenario.hpp"
#include "solver/hybrid.hpp"

namespace settle::app {
namespace {

campaign::Shard parse_shard(const std::string& s) {
  campaign::Shard sh;
  if (s.empty()) return sh;
  const auto slash = s.find('/');
  auto num = [&](const std::string& t, std::size_t* v) {
    const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size() && !t.empty();
  };
  if (slash == std::string::npos || !num(s.substr(0, slash), &sh.k) || !num(s.substr(slash + 1), &sh.of) || sh.of == 0 ||
      sh.k >= sh.of)
    throw data::InputError(fmt::format("--shard: expected k/N with 0 <= k < N (got \"{}\")", s));
  return sh;
}

}  // namespace

// Everything before the samples run: the campaign, the shard and the results so far.
struct Prepared {
  campaign::Spec spec;
  campaign::Shard shard;
  std::optional<campaign::Results> results;
};

// The command that continues an interrupted or partial campaign file.
std::string resume_command(const CampaignArgs& a, const std::string& out) {
  return fmt::format("settle campaign {} --resume {}{}", a.campaign, out, a.shard.empty() ? "" : " --shard " + a.shard);
}

// The file --resume reads: its own argument, else the output file.
std::string resume_file(const CampaignArgs& a, const std::string& out) { return a.resume_from.empty() ? out : a.resume_from; }

Prepared prepare(const CampaignArgs& a, const std::string& out, bool coordinator) {
  Prepared p{campaign::load_spec(a.campaign), parse_shard(a.shard), std::nullopt};
  // Before any simulation: an output that cannot be written is said now, not after the work.
  if (const std::string why = data::output_path_problem(out, a.campaign, "campaign", a.falsify ? "settle-falsification" : "settle-campaign"); !why.empty())
    throw data::InputError(fmt::format("-o {}: cannot write the output there ({})", out, why));
  if (a.falsify) {
    const std::filesystem::path o(out);
    if (const std::string why = data::beside_output_problem((o.parent_path() / o.stem()).string() + ".counterexample.toml",
                                                             campaign::kCounterexampleMarker);
        !why.empty())
      throw data::InputError(fmt::format("-o {}: cannot write beside it ({})", out, why));
    if (!p.spec.falsify.present)
      throw data::InputError(fmt::format("{}: falsify: missing (--falsify needs a [falsify] table naming the claim)", a.campaign));
    if (a.resume || p.shard.of > 1 || a.max_samples > 0 || campaign::mpi_launched())
      throw data::InputError("--falsify: a search is one sequential run (no --resume, --shard, --max-samples or mpirun; --threads sets the Monte Carlo's)");
    return p;
  }
  if (p.spec.sampler == campaign::Sampler::AdaptiveGrid && p.shard.of > 1)
    throw data::InputError(fmt::format("{}: sampling.method: an adaptive grid refines from all of its earlier levels; run it on "
                                       "threads or under mpirun, without --shard", a.campaign));
  // A resume that finds nothing to resume is an error, not a fresh run.
  const std::string from = resume_file(a, out);
  std::error_code ec;
  if (a.resume && !std::filesystem::exists(from, ec))
    throw data::InputError(fmt::format("--resume {}: no such file: there is nothing to resume (run the campaign without "
                                       "--resume to start it)", from));
  if (!coordinator) return p;
  p.results.emplace(p.spec);
  if (a.resume) {
    const campaign::Loaded f = campaign::read_file(from);
    if (f.shard != p.shard.text())
      throw data::InputError(fmt::format("{}: written for shard {}, not {} (give the same --shard)", from, f.shard, p.shard.text()));
    p.results = campaign::results_for(p.spec, f, from);
  }
  return p;
}

// --falsify: the search and Monte Carlo on the same budget, falsify.h5, the worst case as a
// scenario and its verify report.
int run_falsify(const CampaignArgs& a, const campaign::Spec& spec, const std::string& out) {
  const std::filesystem::path o(out);
  const std::string stem = (o.parent_path() / o.stem()).string();
  auto say = [&](const std::string& s) {
    if (!a.quiet) fmt::print(stderr, "{}\n", s);
  };
  const campaign::Falsification f = campaign::falsify(spec, a.threads, say);
  campaign::write_falsification(out, spec, f);
  fmt::print("{}", campaign::falsification_table(spec, f));
  fmt::print("\nwrote {}\n", out);
  if (f.interrupted) {
    const int sig = solver::stop_requested();
    fmt::print(stderr, "settle: interrupted by signal {}; {} holds the simulations so far\n", sig, out);
    return 128 + (sig > 0 ? sig : 2);
  }
  const std::string toml = stem + ".counterexample.toml";
  data::write_file_atomic(toml, campaign::counterexample_toml(spec, f));
  fmt::print("wrote {} (the worst case, a runnable scenario)\n", toml);
  if (!a.verify_counterexample) return 0;
  const verify::Input input = verify::load_input(toml, {});
  const verify::Report rep = verify::verify(input, verify::Tolerances{}, say);
  if (rep.interrupted) return 128 + std::max(2, solver::stop_requested());
  const std::string dir = stem + ".counterexample";
  if (const std::string why = verify::prepare_report_dir(dir); !why.empty()) throw std::runtime_error(why);
  const std::string run_file = verify::write_run(input, rep, dir);
  const verify::Outputs w = verify::write_outputs(rep, dir, run_file, a.figures);
  fmt::print("verified   {}/report.html: {} pass, {} fail, {} warn, {} n/a{}\n", dir, rep.count(verify::Status::Pass),
             rep.count(verify::Status::Fail), rep.count(verify::Status::Warn), rep.count(verify::Status::NA),
             w.figures_failed ? " (the figures failed)" : "");
  return 0;
}

int run_campaign(const CampaignArgs& a) {
  // Under mpirun every rank runs this; rank 0 reads and writes the files and prints.
  std::optional<campaign::MpiSession> mpi;
  try {
    if (campaign::mpi_launched()) mpi.emplace();
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 1;
  }
  const bool coordinator = !mpi || mpi->rank() == 0;
  const std::string out = !a.out.empty() ? a.out : !a.resume_from.empty() ? a.resume_from : a.falsify ? "falsify.h5" : "campaign.h5";
  int code = 0;
  std::optional<Prepared> prep;
  try {
    if (!a.merge || coordinator) prep = prepare(a, out, coordinator && !a.merge);
  } catch (const data::InputError& e) {
    if (coordinator) fmt::print(stderr, "settle: {}\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    if (coordinator) fmt::print(stderr, "settle: {}\n", e.what());
    code = 1;
  }
  if (mpi && !a.merge) code = mpi->agree(code);
  if (code != 0) return code;
  if (a.merge && !coordinator) return 0;
  try {
    const campaign::Spec& spec = prep->spec;
    if (a.merge) {
      const campaign::Results r = campaign::merge(spec, a.inputs);
      const std::size_t have = r.completed();
      campaign::write_file(out, spec, r, campaign::Shard{}, have == r.n ? "complete" : "interrupted");
      fmt::print("{}", campaign::summary_table(spec, r));
      fmt::print("\nwrote {} ({} of {} samples{})\n", out, have, r.n, have == r.n ? "" : "; run the missing shards, then merge again");
      return 0;
    }
    if (a.falsify) {
      return run_falsify(a, spec, out);
    }
    campaign::RunOptions opt;
    // Under MPI each rank is one process on one core unless told otherwise.
    opt.threads = a.threads > 0 ? a.threads : mpi ? 1 : 0;
    opt.max_samples = static_cast<std::size_t>(a.max_samples);
    opt.shard = prep->shard;
    if (!a.quiet && coordinator) opt.progress = [](const std::string& s) { fmt::print(stderr, "{}\n", s); };
    if (!::isatty(fileno(stderr))) {  // a log: a line every 30 s or 10 % of the samples, and the last
      opt.progress_seconds = 30;
      opt.progress_fraction = 0.1;
    }
    if (!coordinator) {
      campaign::Results unused;
      return campaign::run_mpi(*mpi, spec, unused, out, opt) == "interrupted" ? 128 + std::max(2, solver::stop_requested()) : 0;
    }
    campaign::Results& results = *prep->results;
    const std::string state = mpi ? campaign::run_mpi(*mpi, spec, results, out, opt) : campaign::run(spec, results, out, opt);
    fmt::print("{}", campaign::summary_table(spec, results));
    if (state == "partial") {
      fmt::print("\nwrote {} ({} of {} samples: --max-samples reached; continue with: {})\n", out, results.completed(), results.n,
                 resume_command(a, out));
      return 0;
    }
    if (state != "complete") {
      const int sig = solver::stop_requested();
      fmt::print(stderr, "settle: interrupted by {}; {} holds {} samples: continue with: {}\n",
                 sig > 0 ? fmt::format("signal {}", sig) : std::string("a signal to another rank"), out, results.completed(),
                 resume_command(a, out));
      return 128 + (sig > 0 ? sig : 2);
    }
    fmt::print("\nwrote {}{}\n", out, mpi ? fmt::format(" ({} ranks)", mpi->size()) : "");
    if (a.figures) {
      std::string why;
      const std::filesystem::path o(out);
      const auto figs = campaign::plot_file(out, (o.parent_path() / o.stem()).string(), &why);
      for (const auto& f : figs) fmt::print("figure     {}\n", f);
      std::error_code ec;
      const std::string report = (o.parent_path() / o.stem()).string() + ".html";
      if (why.empty() && std::filesystem::exists(report, ec)) fmt::print("report     {} (self-contained)\n", report);
      if (!why.empty()) fmt::print(stderr, "settle: warning: the figures failed: {}\n", why);
    }
    return 0;
  } catch (const data::InputError& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    if (mpi && mpi->size() > 1) mpi->abort(2);
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    if (mpi && mpi->size() > 1) mpi->abort(1);
    return 1;
  }
}

}  // namespace settle::app
