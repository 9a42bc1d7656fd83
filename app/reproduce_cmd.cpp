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

#include "app/process.hpp"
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

std::string scenario_path(const std::string& file) { return shipped_dir() + "/data/scenarios/" + file; }

void write_file(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  data::write_file_atomic(p.string(), text);
}

}  // namespace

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
  const std::string given = a.out.empty() ? std::string("reproduce") : a.out;
  std::error_code ec;
  // Normalised (a trailing slash, "x/./y"), and never ".", ".." or "/": the directory is
  // replaced as a whole.
  fs::path out = fs::absolute(given, ec).lexically_normal();
  if (!ec && out.filename().empty() && out.has_parent_path() && out != out.root_path()) out = out.parent_path();
  if (ec || out.filename().empty() || out.filename() == "." || out.filename() == ".." || out == out.root_path()) {
    fmt::print(stderr, "settle: --out {}: expected a directory name (not ., .. or /)\n", given);
    return 2;
  }
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) {
    fmt::print(stderr, "settle: --out {}: exists and is not a directory\n", given);
    return 2;
  }
  // An existing directory is replaced only when it is empty or an earlier reproduction.
  if (fs::is_directory(out, ec) && !fs::is_empty(out, ec) && !fs::exists(out / "manifest.json", ec)) {
    fmt::print(stderr, "settle: --out {}: exists and is not a settle reproduction (no manifest.json); choose another directory\n", given);
    return 2;
  }
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec || access(parent.c_str(), W_OK) != 0) {
    fmt::print(stderr, "settle: --out {}: cannot write its parent directory {}\n", out.string(), parent.string());
    return 2;
  }
  const fs::path tmp = parent / fmt::format(".{}.partial-{}", out.filename().string(), getpid());
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) {
    fmt::print(stderr, "settle: cannot create {}: {}\n", tmp.string(), ec.message());
    return 1;
  }
  auto abandon = [&](int rc) {
    std::error_code e2;
    fs::remove_all(tmp, e2);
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
    // Reruns are bounded so that a crawling rerun cannot hold the whole reproduction.
    va.tolerances = {"numerics.rerun_wall=60"};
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
      fmt::print(stderr, "\nsettle: interrupted by signal {}; nothing written to {}\n", sig, out.string());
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

  // Tables.
  std::vector<Table> tables = {reproduce::approach_table(all),
                               reproduce::index_table(all, "case1", "Case 1 (Figure 9): IAE, ITAE and ISV per controller and mode"),
                               reproduce::index_table(all, "case2", "Case 2 (Figure 16): IAE, ITAE and ISV with and without the ASO, per mode")};
  if (fair) tables.push_back(*fair);
  json manifest = {{"quick", a.quick}, {"experiments", json::array()}};
  for (const auto& o : all) {
    json j = {{"id", o.e.id}, {"group", o.e.group}, {"label", o.e.label}, {"mode", o.e.mode}, {"ran", o.ran()},
              {"status", o.status}, {"complete", reproduce::complete(o)},
              {"run", o.e.id + "/run.h5"}, {"report", o.e.id + "/report.html"}};
    if (o.ran()) {
      j["iae"] = o.iae;
      j["itae"] = o.itae;
      j["isv_tau_m"] = o.isv_m;
      j["isv_tau_c"] = o.isv_c;
      j["checks"] = o.checks;
      auto put = [&](const char* k, double v) { j[k] = std::isfinite(v) ? json(v) : json(nullptr); };
      put("t_reach", o.t_reach);
      put("settle_e1", o.settle_e1);
    }
    manifest["experiments"].push_back(j);
  }
  std::vector<std::pair<std::string, std::string>> figs;  // name -> file (png)
  std::string fig_note;
  try {
    for (const auto& t : tables) {
      write_file(tmp / "tables" / (t.name + ".csv"), reproduce::to_csv(t));
      write_file(tmp / "tables" / (t.name + ".md"), reproduce::to_markdown(t));
    }
    write_file(tmp / "manifest.json", manifest.dump(1) + "\n");
    if (a.figures) {
      std::string cap;
      const int rc = run_capture({python3(), tool_script("SETTLE_REPRODUCE_SCRIPT", "reproduce_figs.py"),
                                  (tmp / "manifest.json").string(), (tmp / "figures").string()}, &cap);
      if (rc != 0) {
        fig_note = fmt::format("The paper figures were not rendered: reproduce_figs.py exited with {} ({}).", rc, last_line(cap));
        fmt::print(stderr, "settle: warning: {}\n", fig_note);
      }
      for (const auto& png : written_figures(cap)) {
        const fs::path p(png);
        figs.emplace_back(p.stem().string(), "figures/" + p.filename().string());
      }
    } else {
      fig_note = "Figures were not requested (--no-figures).";
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return abandon(1);
  }
  if (solver::stop_requested()) return abandon(128 + solver::stop_requested());

  // index.html
  const auto vs = reproduce::verdicts(all, a.quick);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  reproduce::IndexPage page{all, vs, tables, figs, fig_note, a.quick, total, shipped_dir() + "/data/scenarios"};
  const std::string index = reproduce::index_html(page);
  try {
    write_file(tmp / "index.html", index);
  } catch (const std::exception& e) {
    fmt::print(stderr, "settle: {}\n", e.what());
    return abandon(1);
  }
  if (solver::stop_requested()) {
    fmt::print(stderr, "settle: interrupted by signal {}; nothing written to {}\n", solver::stop_requested(), out.string());
    return abandon(128 + solver::stop_requested());
  }
  // Publish: the old directory goes only once the new one is complete.
  const fs::path old = parent / fmt::format(".{}.old-{}", out.filename().string(), getpid());
  const bool had = fs::exists(out, ec);
  if (had) fs::rename(out, old, ec);
  if (ec) {
    fmt::print(stderr, "settle: cannot replace {}: {}\n", out.string(), ec.message());
    return abandon(1);
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    std::error_code e2;
    if (had) fs::rename(old, out, e2);
    fmt::print(stderr, "settle: cannot move the reproduction into {}: {}\n", out.string(), ec.message());
    return abandon(1);
  }
  if (had) fs::remove_all(old, ec);
  int failed = 0;
  for (const auto& o : all) failed += !o.ran();
  for (const auto& d : vs) fmt::print("{:<14} {:<17} {}\n", d.paper, d.verdict, d.claim);
  fmt::print("wrote {}/index.html ({} experiments, {} did not run, {} figures, {:.0f} s)\n", out.string(), all.size(), failed, figs.size(), total);
  return write_failed ? 1 : failed ? 3 : 0;
}

}  // namespace settle::app
