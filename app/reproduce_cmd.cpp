// settle reproduce: the paper's experiments (Sections 4 and 5), each verified, the paper's
// figures redrawn from the runs, the index tables, and one index.html that says for every
// paper figure what the paper claims and whether the verified runs support it.
//
// Everything goes into a fresh directory beside --out that replaces --out only when it is
// complete: an interrupted or failed reproduction leaves the previous one untouched.
#include "app/reproduce_cmd.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <future>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "campaign/run.hpp"
#include "data/process.hpp"
#include "app/verify_cmd.hpp"
#include "models/approach_law.hpp"
#include "solver/hybrid.hpp"
#include "data/run.hpp"
#include "verify/reproduce.hpp"
#include "verify/verify.hpp"

namespace settle::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using reproduce::Outcome;
using reproduce::Table;

std::string scenario_path(const std::string& file) { return data::shipped_dir() + "/data/scenarios/" + file; }

}  // namespace

// "Where the paper's claims hold": the shipped start maps of Case 1 and Case 2, drawn coarse
// (5 x 5 starts, one halving near the boundary) into dir/maps, with what each found.
std::vector<reproduce::MapSection> draw_maps(const fs::path& dir, bool figures, bool quiet) {
  std::vector<reproduce::MapSection> out;
  std::vector<std::pair<std::size_t, std::future<std::pair<std::vector<std::string>, std::string>>>> drawing;
  for (const char* name : {"case1_starts_map", "case2_starts_map"}) {
    reproduce::MapSection m;
    const std::string file = data::shipped_dir() + "/data/campaigns/" + name + ".toml";
    m.command = fmt::format("settle campaign data/campaigns/{}.toml -o {}.h5", name, name);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      campaign::Spec spec = campaign::load_spec(file);
      spec.coarsen(5, 1);
      m.title = spec.description;
      campaign::Results r(spec);
      fs::create_directories(dir / "maps");
      const std::string h5 = (dir / "maps" / (std::string(name) + ".h5")).string();
      if (campaign::run(spec, r, h5, {}) != "complete") break;  // a signal: the caller abandons
      // The points where the map's claim holds, and the box around them.
      const std::size_t k = spec.map_claim;
      std::size_t holds = 0, runs = 0;
      double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
      for (std::size_t i = 0; i < r.n; ++i) {
        if (!r.done[i]) continue;
        ++runs;
        if (!(r.robustness[i * r.claims + k] >= 0)) continue;
        ++holds;
        for (int j = 0; j < 2; ++j) lo[j] = std::min(lo[j], r.x[i * 2 + j]), hi[j] = std::max(hi[j], r.x[i * 2 + j]);
      }
      m.summary = holds == 0 ? fmt::format("{} holds on none of the {} starts run.", spec.claims[k].name, runs)
                             : fmt::format("{} ({}) holds on {} of the {} starts run, all within {} in [{:.3g}, {:.3g}] and {} in "
                                           "[{:.3g}, {:.3g}] (coarse: the fine map resolves the edge).",
                                           spec.claims[k].name, spec.claims[k].describe(), holds, runs, spec.inputs[0].name(), lo[0], hi[0],
                                           spec.inputs[1].name(), lo[1], hi[1]);
      // Its figures are drawn while the next map simulates.
      if (figures)
        drawing.emplace_back(out.size(), std::async(std::launch::async, [h5, stem = (dir / "maps" / name).string()] {
                               std::pair<std::vector<std::string>, std::string> r;
                               r.first = campaign::plot_file(h5, stem, &r.second);
                               return r;
                             }));
    } catch (const std::exception& e) {
      m.note = std::string("not drawn: ") + e.what();
    }
    if (!quiet)
      fmt::print(stderr, "map {}: {:.1f} s\n", name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    out.push_back(std::move(m));
  }
  for (auto& [k, job] : drawing) {
    try {
      const auto [pngs, why] = job.get();
      for (const auto& f : pngs)
        if (f.find(".map.png") != std::string::npos) out[k].figure = fs::relative(f, dir).string();
      if (!why.empty()) out[k].note = "figure failed: " + why;
    } catch (const std::exception& e) {
      out[k].note = std::string("figure failed: ") + e.what();
    }
  }
  return out;
}

int run_reproduce(const ReproduceArgs& a) {
  const auto wall0 = std::chrono::steady_clock::now();
  std::optional<Table> fair;
  if (!a.fair.empty()) {
    try {
      fair = reproduce::fair_table(a.fair);
    } catch (const std::exception& e) {
      fmt::print(stderr, "settle: --fair {}: {}\n", a.fair, e.what());
      return 2;
    }
  }
  reproduce::Directory dir;
  try {
    dir = reproduce::open_directory(a.out.empty() ? std::string("reproduce") : a.out);
  } catch (const data::InputError& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return 1;
  }
  const fs::path tmp(dir.partial);
  const std::string out = dir.out;
  auto abandon = [&](int rc) {
    reproduce::abandon(dir);
    return rc;
  };

  const auto exps = reproduce::experiments(a.quick);
  std::vector<Outcome> all;
  bool write_failed = false;
  // Each experiment's figures and report files are made while the next ones simulate, two
  // Python processes at most (each mostly imports and draws; the approach-law runs simulate in
  // milliseconds, so their figures are the critical path).
  std::deque<std::pair<std::size_t, std::future<int>>> pending;
  auto join_oldest = [&]() {
    const int rc = pending.front().second.get();
    if (rc != 0) {
      write_failed = write_failed || rc == 1;
      all[pending.front().first].error = fmt::format("settle verify's reports failed ({})", rc);
    }
    pending.pop_front();
  };
  const bool tty = isatty(STDERR_FILENO);
  for (std::size_t k = 0; k < exps.size(); ++k) {
    const auto& e = exps[k];
    const auto t0 = std::chrono::steady_clock::now();
    if (!a.quiet) {
      fmt::print(stderr, "reproduce [{:2}/{}] {} · {} · {} …{}", k + 1, exps.size(), e.group, e.label, e.mode, tty ? "" : "\n");
      std::fflush(stderr);
    }
    VerifyArgs va;
    va.input = scenario_path(e.scenario);
    va.report_dir = (tmp / e.id).string();
    va.overrides = e.overrides;
    va.figures = a.figures && !a.quick;
    va.quiet = true;
    va.table = false;
    // Reruns are bounded by verify's step budget (numerics.rerun_steps), the same on every
    // machine, so that a crawling rerun cannot hold the whole reproduction.
    va.finish_later = [&, k](std::function<int()> task) {
      while (pending.size() >= 2) join_oldest();
      pending.emplace_back(k, std::async(std::launch::async, std::move(task)));
    };
    Outcome o;
    o.e = e;
    verify::Report report;
    o.rc = run_verify(va, &report);
    if (o.rc == 1) write_failed = true;
    if (solver::stop_requested()) {
      const int sig = solver::stop_requested();
      while (!pending.empty()) pending.front().second.wait(), pending.pop_front();
      fmt::print(stderr, "\nsettle: interrupted by signal {}; nothing written to {}\n", sig, out);
      return abandon(128 + sig);
    }
    if (o.rc != 0) o.error = fmt::format("settle verify exited with {}", o.rc);
    else reproduce::extract(report, o);
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!a.quiet) {
      if (o.ran())
        fmt::print(stderr, "{}done in {:.1f} s: {} pass, {} fail, {} warn, {} n/a (run {})\n", tty ? " " : "  ", dt,
                   o.pass, o.fail, o.warn, o.na, o.status);
      else
        fmt::print(stderr, "{}FAILED: {}\n", tty ? " " : "  ", o.error);
    }
    all.push_back(std::move(o));
  }
  while (!pending.empty()) join_oldest();

  // The tables, and the paper's figures drawn from them (one Python process, about 8 s) while
  // the maps simulate on the cores: the figures need only the experiments.
  std::vector<Table> tables = {reproduce::approach_table(all),
                               reproduce::index_table(all, "case1", "Case 1 (Figure 9): IAE, ITAE and ISV per controller and mode"),
                               reproduce::index_table(all, "case2", "Case 2 (Figure 16): IAE, ITAE and ISV with and without the ASO, per mode")};
  if (fair) tables.push_back(*fair);
  std::string fig_note;
  bool figs_failed = false;
  auto paper_figures = std::async(std::launch::async, [&] {
    return reproduce::write_tables_and_figures(dir.partial, tables, reproduce::manifest(all, a.quick), a.figures, &fig_note,
                                               &figs_failed);
  });

  // Where the claims hold (not with --quick: CI's short run).
  std::vector<reproduce::MapSection> maps;
  if (!a.quick) maps = draw_maps(tmp, a.figures, a.quiet);
  std::vector<std::pair<std::string, std::string>> figs;  // name -> file (png)
  try {
    figs = paper_figures.get();
  } catch (const std::exception& e) {
    if (!solver::stop_requested()) {
      fmt::print(stderr, "settle: {}\n", e.what());
      return abandon(1);
    }
  }
  if (figs_failed && !solver::stop_requested()) fmt::print(stderr, "settle: warning: {}\n", fig_note);
  if (solver::stop_requested()) {
    fmt::print(stderr, "\nsettle: interrupted by signal {}; nothing written to {}\n", solver::stop_requested(), out);
    return abandon(128 + solver::stop_requested());
  }

  // index.html
  const auto vs = reproduce::verdicts(all, a.quick);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  reproduce::IndexPage page{all, vs, tables, figs, fig_note, a.quick, total, data::shipped_dir() + "/data/scenarios", maps};
  const std::string index = reproduce::index_html(page);
  try {
    data::write_file_atomic((tmp / "index.html").string(), index);
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return abandon(1);
  }
  if (solver::stop_requested()) {
    fmt::print(stderr, "settle: interrupted by signal {}; nothing written to {}\n", solver::stop_requested(), out);
    return abandon(128 + solver::stop_requested());
  }
  // Publish: the old directory goes only once the new one is complete.
  try {
    reproduce::publish(dir);
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return abandon(1);
  }
  int failed = 0;
  for (const auto& o : all) failed += !o.ran();
  for (const auto& d : vs) fmt::print("{:<14} {:<17} {}\n", d.paper, d.verdict, d.claim);
  fmt::print("wrote {}/index.html ({} experiments, {} did not run, {} figures, {:.0f} s)\n", out, all.size(), failed, figs.size(), total);
  return write_failed ? 1 : failed ? 3 : 0;
}

}  // namespace settle::app
