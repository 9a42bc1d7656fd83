// settle/verify: the checks (issue 3). Each check is one function of the runs it needs.
#include "verify/verify.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <future>
#include <limits>
#include <sstream>

#include <fmt/format.h>
#include <unsupported/Eigen/FFT>

#include "data/plugins.hpp"
#include "models/approach_law.hpp"
#include "models/controllers/fnitsm.hpp"
#include "models/functions.hpp"
#include "verify/checks.hpp"
#include "verify/view.hpp"

namespace settle::verify {

using json = nlohmann::json;

const char* to_string(Status s) {
  switch (s) {
    case Status::Pass: return "pass";
    case Status::Fail: return "fail";
    case Status::Warn: return "warn";
    case Status::NA: return "n/a";
  }
  return "?";
}

int Report::count(Status s) const {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(), [&](const CheckResult& c) { return c.status == s; }));
}

// ---------------------------------------------------------------------------------------
// Tolerances
const std::vector<TolInfo>& tolerance_schema() {
  static const std::vector<TolInfo> rows = {
      {"params.identity_rel", 1e-9, "relative tolerance of the identities (σ1 = σ2/(2 − σ2))"},
      {"switching.jump", 1e-12, "largest analytic jump of Θ or Ξ at |·| = ε counted as continuous"},
      {"switching.tau_jump", 1e-6, "largest jump of τ_c (s' for the approach law) at a located Ξ event counted as continuous [N m]"},
      {"reaching.band", 1e-4, "V1 band whose entry is the measured reaching time of Theorem 1"},
      {"reaching.theta", 0.5, "θ in (0, 1) of the practical bound for η > 0 (MODEL.md §11)"},
      {"lyapunov.eta", 1e-12, "largest sup(V̇1 + κ V1^λ) accepted (Theorem 1 claims 0; the default absorbs the round-off of V̇1)"},
      {"tracking.e1", 0.01, "settling band of |e1,i| [rad]"},
      {"tracking.s", 0.05, "settling band of |s_i| [rad/s]"},
      {"tracking.hold", 1.0, "a level must be held at least this long before the end of the run (at most 10 % of the run) [s]"},
      {"approach.rel", 1e-6, "relative tolerance of the simulated reaching time against the exact quadrature"},
      {"approach.band", 1e-9, "|s| band located by a root before the exact nominal tail is added"},
      {"aso.sat_after_freeze", 0.0, "saturated time accepted after the ASO froze [s]"},
      {"nn.phi_min", 1e-6, "the network counts as dead once max Φ stays below this"},
      {"nn.window", 1.0, "window of the relative RMS error of F̂ against F_d [s]"},
      {"nn.rel_rms", 1.0, "largest relative RMS error of F̂ in the last window (1: no better than F̂ = 0)"},
      {"chattering.f_hz", 200.0, "frequency above which τ_m power counts as chattering [Hz]"},
      {"chattering.hf_max", 0.01, "largest fraction of τ_m power (mean removed) above chattering.f_hz"},
      {"saturation.max_fraction", 0.01, "largest fraction of time a joint may saturate"},
      {"numerics.rerun_steps", 50.0, "step budget of each rerun, as a multiple of the primary run's steps (at least 1e5 steps, and 10 per sample or fixed step of the rerun): a rerun that crawls stops at the same step on every machine"},
      {"numerics.rerun_wall", 0.0, "wall-clock safety net of each rerun [s]; a rerun it stops makes its checks n/a (undecided), never a verdict; 0 = none"},
      {"numerics.factor", 100.0, "tolerance tightening of the self-convergence rerun (fixed-step modes: step / 10)"},
      {"numerics.digits", 6.0, "significant digits the report prints; not converged to them is a warning"},
      {"numerics.fail_rel", 1e-3, "relative metric difference to the rerun that fails the check"},
      {"gap.step", 1e-3, "step of the rk4 and sampled-data comparison runs [s]"},
      {"gap.rel", 0.01, "largest relative metric difference of the 1 ms runs accepted"},
      {"gap.floor", 0.01, "share of a metric's largest joint value that a joint's difference is judged against when its own value is smaller (a tiny ITAE beside the others' is judged on their scale)"},
      {"gap.part", 1e-4, "|Δe1| at which two trajectories count as parted [rad]"},
  };
  return rows;
}

Tolerances::Tolerances() {
  for (const auto& r : tolerance_schema()) values_[r.key] = r.value;
}


void Tolerances::set(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos)
    throw data::InputError(fmt::format("--tol {}: expected key=value, e.g. tracking.e1=0.005", kv));
  const std::string key = kv.substr(0, eq), text = kv.substr(eq + 1);
  if (!values_.count(key)) {
    std::vector<std::string> keys;
    for (const auto& r : tolerance_schema()) keys.emplace_back(r.key);
    const std::string s = data::suggest_key(key, keys);
    throw data::InputError(fmt::format("--tol {}: unknown key ({}; keys in docs/verify.md)", key, s.empty() ? "no similar key" : s));
  }
  double v = 0.0;
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw data::InputError(fmt::format("--tol {}: expected a finite number (got \"{}\")", key, text));
  const bool may_be_zero = key == "lyapunov.eta" || key == "aso.sat_after_freeze" || key == "switching.jump" ||
                           key == "switching.tau_jump" || key == "numerics.rerun_wall" || key == "gap.floor";
  if (key == "numerics.rerun_steps" && !(v >= 1))
    throw data::InputError(fmt::format("--tol {}: expected a number >= 1 (got {})", key, text));
  if (key == "reaching.theta" && !(v > 0 && v < 1))
    throw data::InputError(fmt::format("--tol {}: expected a number in (0, 1) (got {})", key, text));
  if (may_be_zero ? v < 0 : !(v > 0)) {
    throw data::InputError(fmt::format("--tol {}: expected a number {} 0 (got {})", key, may_be_zero ? ">=" : ">", text));
  }
  if (key == "numerics.factor" && !(v > 1))
    throw data::InputError(fmt::format("--tol {}: expected a number > 1 (got {})", key, text));
  if (key == "numerics.digits" && !(v >= 1 && v <= 16))
    throw data::InputError(fmt::format("--tol {}: expected a number in [1, 16] (got {})", key, text));
  values_[key] = v;
}

double Tolerances::operator[](const std::string& key) const { return values_.at(key); }

// ---------------------------------------------------------------------------------------
// Input
Input load_input(const std::string& path, const std::vector<std::string>& overrides) {
  Input in;
  in.path = path;
  char sig[8] = {0};
  {
    // A FIFO or a device would block here: the loaders refuse what is not a regular file.
    std::error_code ec;
    const auto st = std::filesystem::status(path, ec);
    // Not yet known to be a scenario: a missing file is named as what verify reads.
    if (!std::filesystem::exists(st))
      throw data::InputError(fmt::format("{}: no such file (verify reads a scenario TOML file or a run file written by "
                                         "settle simulate -o)", path));
    if (!std::filesystem::is_directory(st) && !std::filesystem::is_regular_file(st))
      throw data::InputError(fmt::format("{}: cannot read the file (not a regular file)", path));
    std::ifstream f(path, std::ios::binary);
    if (f) f.read(sig, 8);
  }
  const bool hdf5 = std::string(sig, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
  if (!hdf5) {
    in.kind = Input::Kind::Scenario;
    in.scenario = data::load_scenario(path, overrides);
    return in;
  }
  if (!overrides.empty())
    throw data::InputError(fmt::format("{}: --set applies to scenarios, not to a saved run (verify the scenario instead)", path));
  in.kind = Input::Kind::RunFile;
  in.loaded = data::read_hdf5(path);
  const auto it = in.loaded->attributes.find("scenario_toml");
  if (it == in.loaded->attributes.end())
    throw data::InputError(fmt::format("{}: not a settle run file (no scenario_toml attribute)", path));
  {
    // A run file travels between people: the plugin it names loads only when the user named
    // that library on the command line (--plugin), never from SETTLE_PLUGIN_PATH alone.
    const data::RunFilePluginScope only_named;
    in.scenario = data::parse_scenario(it->second, path + " (attribute scenario_toml)");
  }
  in.scenario.source_path = path;
  return in;
}

namespace {

using json = nlohmann::json;

// A saved run's channels must have the shapes its scenario's model gives them (the checks
// index them by joint): a damaged or edited file is refused, never read out of bounds.
void check_shapes(const data::LoadedRun& loaded, const data::RunResult& model, const std::string& path) {
  for (const auto* group : {&model.trajectory.states, &model.trajectory.signals})
    for (const data::Channel& c : *group) {
      const auto& stored = group == &model.trajectory.states ? loaded.states : loaded.signals;
      const char* gname = group == &model.trajectory.states ? "states" : "signals";
      const auto it = stored.find(c.name);
      if (it == stored.end())
        throw data::InputError(fmt::format("{}: damaged settle run file (/{}/{} is missing)", path, gname, c.name));
      if (it->second.rows != c.rows || it->second.cols != c.cols)
        throw data::InputError(fmt::format("{}: damaged settle run file (/{}/{} is {} x {} per row; its scenario's model "
                                           "gives {} x {})", path, gname, c.name, it->second.rows, it->second.cols,
                                           c.rows, c.cols));
    }
}

json sim_json(const Sim& s) {
  const auto& o = s.run.scenario.solver;
  return {{"purpose", s.purpose},
          {"mode", solver::to_string(o.mode)},
          {"method", solver::to_string(o.integrator())},
          {"rtol", o.rtol},
          {"atol", o.atol},
          {"step", o.step},
          {"t_final", o.t_final},
          {"status", solver::to_string(s.run.summary.status)},
          {"message", s.run.summary.message},
          {"t_end", s.run.summary.t_end},
          {"steps", s.run.summary.stats.steps},
          {"events", s.run.events.size()},
          {"wall_seconds", s.run.wall_seconds}};
}

}  // namespace

// ---------------------------------------------------------------------------------------
const std::vector<std::string>& check_ids() {
  static const std::vector<std::string> ids = [] {
    std::vector<std::string> out;
    for (const auto& c : check_catalog()) out.push_back(c.id);
    return out;
  }();
  return ids;
}

Report verify(const Input& input, const Tolerances& tol, const std::function<void(const std::string&)>& progress) {
  auto say = [&](const std::string& s) { if (progress) progress(s); };
  Report R;
  R.input = input;
  R.tolerances = tol;
  data::Scenario sc = input.scenario;
  if (input.kind == Input::Kind::RunFile && input.loaded && !input.loaded->t.empty()) {
    // Re-simulate exactly the stored span (an interrupted file ends early).
    sc.solver.t_final = input.loaded->t.back();
  }
  const Setup S(sc, tol);

  // Levels located by root functions (SOLVER.md item 2).
  const std::vector<models::Threshold> thr = located_levels(S);
  say(input.kind == Input::Kind::Scenario ? "verify: simulating the scenario with the verification levels as roots"
                                          : "verify: re-simulating the stored scenario to locate the verification levels by roots");
  std::vector<Sim> sims;
  sims.push_back({input.kind == Input::Kind::Scenario ? "primary run (levels located)" : "re-simulation of the stored run (levels located)",
                  data::simulate(sc, thr)});
  R.located = sims.back().run;
  if (solver::stop_requested()) { R.interrupted = true; return R; }
  if (input.kind == Input::Kind::RunFile) check_shapes(*input.loaded, R.located, input.path);
  const View located = make_view(R.located);
  const View primary = input.kind == Input::Kind::RunFile ? make_view(*input.loaded) : located;
  const Eta eta = S.has_aso ? lyapunov_eta(S, primary) : Eta{};

  // The other runs, in parallel. Each gets a budget of steps scaled from the primary run's
  // (numerics.rerun_steps), so that a rerun that crawls is reported, not waited on, and stops
  // at the same step on every machine; the wall clock (numerics.rerun_wall) is only a safety
  // net whose stop decides nothing.
  const double primary_steps = static_cast<double>(R.located.summary.stats.steps);
  std::vector<std::pair<std::string, std::future<data::RunResult>>> jobs;
  auto launch = [&](std::string purpose, data::Scenario s, std::vector<models::Threshold> th = {}) {
    say("verify: starting " + purpose);
    double budget = std::max(1e5, tol["numerics.rerun_steps"] * primary_steps);
    if (s.solver.mode != solver::Mode::Continuous)
      budget = std::max(budget, 10.0 * (s.solver.t_final - s.solver.t0) / s.solver.step);
    s.solver.max_steps = std::min(s.solver.max_steps, static_cast<long>(std::min(budget, 9e18)));
    const double wall = tol["numerics.rerun_wall"];
    if (wall > 0 && (!(s.solver.max_wall_seconds > 0) || s.solver.max_wall_seconds > wall)) s.solver.max_wall_seconds = wall;
    // A rerun that throws is a failed, recorded simulation, not the end of the verification.
    jobs.emplace_back(purpose, std::async(std::launch::async, [s = std::move(s), th = std::move(th)] {
                        try {
                          return data::simulate(s, th);
                        } catch (const std::exception& e) {
                          data::RunResult r;
                          r.scenario = s;
                          r.summary.status = solver::Status::SolverFailure;
                          r.summary.message = e.what();
                          return r;
                        }
                      }));
  };
  {
    data::Scenario t = sc;
    if (t.solver.mode == solver::Mode::Continuous || t.solver.mode == solver::Mode::Sampled) {
      t.solver.rtol = std::max(1e-14, t.solver.rtol / tol["numerics.factor"]);
      t.solver.atol = t.solver.atol / tol["numerics.factor"];
    } else {
      t.solver.step = t.solver.step / 10.0;
    }
    launch("self-convergence rerun", t);
  }
  if (sc.solver.mode == solver::Mode::Continuous) {
    data::Scenario r = sc;
    r.solver.mode = solver::Mode::RK4;
    r.solver.step = tol["gap.step"];
    launch("rk4 at the paper's step", r);
    launch("sampled-data at the paper's step", sampled_at(sc, tol["gap.step"]));
  }
  double band_p = NAN;
  if (S.has_aso && eta.rows && S.kappa > 0 && eta.eta > tol["lyapunov.eta"] && std::isfinite(eta.eta)) {
    band_p = std::pow(eta.eta / ((1 - tol["reaching.theta"]) * S.kappa), 1.0 / S.lambda);
    if (std::isfinite(band_p) && band_p > 0) launch("practical-band run (Theorem 1, η > 0)", sc, {{"V1", 0, band_p}});
  }
  const double reach_band = !S.arm && sc.approach.band > 0 ? sc.approach.band : tol["approach.band"];
  if (!S.arm && models::has_exact_reaching_time(sc.approach) &&
      sc.approach.disturbance == models::ApproachDisturbance::None) {
    data::Scenario a = sc;
    a.approach.band = reach_band;
    const double T = models::approach_reaching_time(sc.approach);
    a.solver.t_final = std::max(a.solver.t_final, sc.solver.t0 + 2 * T + 1);
    a.solver.output_dt = 0;
    launch("reaching-time run (band located)", a);
  }
  auto collect = [&] {
    for (auto& [purpose, fut] : jobs) {
      sims.push_back({purpose, fut.get()});
      say(fmt::format("verify: finished {} ({}, {:.2f} s)", purpose, solver::to_string(sims.back().run.summary.status), sims.back().run.wall_seconds));
    }
    jobs.clear();
  };
  collect();
  if (solver::stop_requested()) { R.interrupted = true; return R; }
  auto find = [&](const std::string& prefix) -> const Sim* {
    for (const auto& s : sims)
      if (s.purpose.rfind(prefix, 0) == 0) return &s;
    return nullptr;
  };
  // The gap fails: is it the 1 ms setting's, or is the continuous run the outlier? The
  // sampled-data loop at h/2 and h/4 gives its h -> 0 limit to decide (issue 12).
  if (const Sim* smp = find("sampled-data at the paper");
      smp && smp->ok() &&
      check_gap(S, primary, sc, find("rk4"), smp, nullptr, nullptr).status == Status::Fail) {
    const data::Scenario base = smp->run.scenario;
    for (double f : {2.0, 4.0}) launch(fmt::format("sampled-data at h/{:g} (the h → 0 limit)", f), sampled_at(base, tol["gap.step"] / f));
    collect();
    if (solver::stop_requested()) { R.interrupted = true; return R; }
  }
  for (const auto& s : sims) R.simulations.push_back(sim_json(s));

  const Context ctx{S, primary, located, R.located, eta, find, band_p, reach_band, &R.plot, &R.findings};
  for (const auto& info : check_catalog()) R.checks.push_back(run_check(info.id, ctx));
  R.plot["phi_min"] = tol["nn.phi_min"];
  // A run that did not finish cannot support any claim: say so on every check.
  if (!primary.complete || !located.complete)
    for (auto& c : R.checks)
      if (c.status == Status::Pass)
        c.status = Status::Warn,
        c.explanation += fmt::format(" (The run itself stopped early: {}.)", !primary.complete ? primary.status : located.status);
  return R;
}

}  // namespace settle::verify
