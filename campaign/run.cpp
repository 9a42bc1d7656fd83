// settle/campaign: the samples, the claims and their statistics (run.hpp).
#include "campaign/run.hpp"

#include <boost/math/distributions/binomial.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

#include "campaign/internal.hpp"
#include "campaign/sampling.hpp"
#include "data/run.hpp"
#include "verify/checks.hpp"

namespace settle::campaign {

std::string status_name(std::int8_t s) {
  if (s == kNotRun) return "not_run";
  if (s == kBuildError) return "build_error";
  return solver::to_string(static_cast<solver::Status>(s));
}

namespace {
constexpr std::size_t kMaxMessage = 400;  // a sample's message in the table and the file
}  // namespace

bool undecided_status(std::int8_t s) { return s == static_cast<std::int8_t>(solver::Status::WallLimit); }

const std::vector<MeasureInfo>& measures() {
  static const std::vector<MeasureInfo> list = {
      {"iae", true, "rad s", "integral of |e1| per joint (|s| on the approach-law model), MODEL.md §10"},
      {"itae", true, "rad s^2", "integral of t |e1| per joint (NaN on the approach-law model), MODEL.md §10"},
      {"isv", true, "N^2 m^2 s", "integral of tau_m^2 per joint (u^2 on the approach-law model), MODEL.md §10"},
      {"settle_e1", false, "s", "located settling time of |e1| into measures.e1_band, the latest over the joints (inf: ends outside; NaN on the approach-law model)"},
      {"settle_s", false, "s", "located settling time of |s| into measures.s_band, the latest over the joints (inf: ends outside; NaN without a surface)"},
      {"peak_e1", false, "rad", "max |e1| over the joints and the recorded rows at t >= measures.peak_after (|s| on the approach-law model)"},
      {"saturated", false, "1", "largest time fraction of a joint with |tau_c| > tau_max (NaN on the approach-law model)"},
      {"t_end", false, "s", "where the run ended (t_final unless it failed or hit a limit)"},
      {"reach_v1", false, "s", "located time from which V1 = (s's + z'z)/2 stays <= measures.v1_band (Theorem 1; inf: ends outside; NaN without the ASO)"},
      {"bound_eq36", false, "s", "t0 + V1(0)^(1-lambda) / (kappa (1-lambda)), eq 36's bound on the reaching time of this sample (NaN without the ASO or with kappa = 0)"},
      {"eta", false, "1", "sup(V1_dot + kappa V1^lambda) over the rows and event limits: eq 36's hypothesis holds for eta <= 0 (NaN without the ASO)"},
  };
  return list;
}

std::size_t measure_column(std::string_view name) {
  const auto& list = measures();
  for (std::size_t m = 0; m < list.size(); ++m)
    if (name == list[m].name) return m;
  throw std::logic_error("no campaign measure " + std::string(name));
}

double bytes_per_sample(std::size_t inputs, std::size_t joints, std::size_t claims) {
  std::size_t doubles = 2 * inputs + claims + 1;
  for (const auto& m : measures()) doubles += m.per_joint ? joints : 1;
  return 8.0 * static_cast<double>(doubles) + 2;
}

void clopper_pearson(std::size_t failures, std::size_t n, double confidence, double* lower, double* upper,
                     double* upper_one_sided) {
  using boost::math::binomial_distribution;
  *lower = *upper = *upper_one_sided = NAN;
  if (n == 0) return;
  const double alpha = 1 - confidence, N = static_cast<double>(n), k = static_cast<double>(failures);
  constexpr auto exact = binomial_distribution<>::clopper_pearson_exact_interval;
  *lower = binomial_distribution<>::find_lower_bound_on_p(N, k, alpha / 2, exact);
  *upper = binomial_distribution<>::find_upper_bound_on_p(N, k, alpha / 2, exact);
  *upper_one_sided = binomial_distribution<>::find_upper_bound_on_p(N, k, alpha, exact);
}

double table_bytes_per_sample(std::size_t inputs, std::size_t joints, std::size_t claims) {
  return 2 * (bytes_per_sample(inputs, joints, claims) + static_cast<double>(sizeof(std::string))) +
         static_cast<double>(kMaxMessage + 1);
}

Results::Results(const Spec& spec)
    : n(spec.samples), d(spec.inputs.size()), joints(static_cast<std::size_t>(spec.joints())), claims(spec.claims.size()) {
  u.assign(n * d, NAN);
  x.assign(n * d, NAN);
  status.assign(n, kNotRun);
  message.assign(n, "");
  for (const auto& m : measures()) measure.emplace_back(n * (m.per_joint ? joints : 1), NAN);
  robustness.assign(n * claims, NAN);
  wall.assign(n, NAN);
  done.assign(n, 0);
}

std::size_t Results::completed() const { return static_cast<std::size_t>(std::count(done.begin(), done.end(), 1)); }

namespace {
// NaN equals NaN, bit for bit: a determinism comparison, not arithmetic.
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) {
           return std::memcmp(&x, &y, sizeof x) == 0;
         });
}
}  // namespace

bool Results::same_table(const Results& o) const {
  if (n != o.n || d != o.d || joints != o.joints || claims != o.claims) return false;
  if (!same_bits(u, o.u) || !same_bits(x, o.x) || !same_bits(robustness, o.robustness)) return false;
  if (status != o.status || message != o.message || done != o.done || measure.size() != o.measure.size()) return false;
  for (std::size_t m = 0; m < measure.size(); ++m)
    if (!same_bits(measure[m], o.measure[m])) return false;
  return true;
}

std::string Shard::text() const { return fmt::format("{}/{}", k, of); }

namespace {

// A check's robustness; reaching.theorem1's is its margin to eq 36's bound [s] (the check
// measures the absolute time V1 enters its band, and its bound is a duration from t0).
double robustness_of_check(const verify::CheckResult& c, double t0) {
  using verify::Status;
  if (c.status == Status::NA) return NAN;
  if (c.id == "reaching.theorem1" && std::isfinite(c.measured.value) && std::isfinite(c.bound.value) &&
      (c.status == Status::Pass || c.status == Status::Fail))
    return t0 + c.bound.value - c.measured.value;
  return c.status == Status::Pass ? 1.0 : c.status == Status::Warn ? 0.0 : -1.0;
}

}  // namespace

Row evaluate(const Spec& spec, const Design& design, std::size_t i) { return evaluate_at(spec, design.unit(i)); }

namespace {
void simulate_and_judge(const Spec& spec, Row& row);
}  // namespace

// Sample at u: its row starts with the inputs and every measure NaN and every claim failed
// (-inf); the simulation fills it in. Any exception (an input's quantile, the scenario, the
// run, a check) makes it a build_error with the message: a sample never stops the campaign,
// and no exception leaves a worker.
Row evaluate_at(const Spec& spec, const std::vector<double>& u) {
  const auto wall0 = std::chrono::steady_clock::now();
  Row row;
  row.u = u;
  row.x.assign(u.size(), NAN);
  for (const auto& m : measures()) row.measure.emplace_back(m.per_joint ? static_cast<std::size_t>(spec.joints()) : 1, NAN);
  row.robustness.assign(spec.claims.size(), -INFINITY);
  try {
    for (std::size_t j = 0; j < u.size(); ++j) row.x[j] = spec.inputs[j].from_unit(u[j]);
    simulate_and_judge(spec, row);
  } catch (const std::exception& e) {
    row.status = kBuildError;
    row.message = e.what();
    for (std::size_t c = 0; c < spec.claims.size(); ++c)
      if (spec.claims[c].kind == Claim::Kind::StatusOk) row.robustness[c] = -1;
  }
  row.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return row;
}

namespace {
void simulate_and_judge(const Spec& spec, Row& row) {
  verify::Tolerances tol;
  tol.set(fmt::format("tracking.e1={:.17g}", spec.e1_band));
  tol.set(fmt::format("tracking.s={:.17g}", spec.s_band));
  tol.set(fmt::format("reaching.band={:.17g}", spec.v1_band));
  const data::Scenario sc = spec.scenario(row.x);
  const verify::Setup S(sc, tol);
  std::vector<models::Threshold> levels = verify::located_levels(S);
  // The approach-law model's settling time is located too: |s| = measures.s_band as a root.
  if (spec.approach()) levels.push_back({"s", 0, spec.s_band});
  const data::RunResult run = data::simulate(sc, levels);
  if (run.summary.status == solver::Status::Interrupted) {
    row.interrupted = true;
    return;
  }
  row.status = static_cast<std::int8_t>(run.summary.status);
  if (!run.summary.ok()) row.message = run.summary.message;
  if (undecided_status(row.status)) {
    // Stopped by the wall clock: where it stopped depends on the machine, so nothing it
    // measured is recorded and it decides no claim.
    std::fill(row.robustness.begin(), row.robustness.end(), NAN);
    return;
  }
  const verify::View v = verify::make_view(run);
  const bool arm = !spec.approach();
  const std::string e = arm ? "e1" : "s";
  const auto& m = run.metrics;
  auto per_joint = [&](std::vector<double>& out, const std::vector<double>& in) {
    for (std::size_t j = 0; j < out.size() && j < in.size(); ++j) out[j] = in[j];
  };
  static const std::size_t kIae = measure_column("iae"), kItae = measure_column("itae"), kIsv = measure_column("isv"),
                           kSettleE1 = measure_column("settle_e1"), kSettleS = measure_column("settle_s"),
                           kPeak = measure_column("peak_e1"), kSaturated = measure_column("saturated"),
                           kTEnd = measure_column("t_end"), kReachV1 = measure_column("reach_v1"),
                           kBound = measure_column("bound_eq36"), kEta = measure_column("eta");
  auto one = [&](std::size_t col) -> double& { return row.measure[col][0]; };
  per_joint(row.measure[kIae], m.iae);
  per_joint(row.measure[kItae], m.itae);
  per_joint(row.measure[kIsv], m.isv_m);
  if (arm) one(kSettleE1) = verify::settling_time(v, "e1", "threshold_e1", spec.e1_band);
  if (!arm) one(kSettleS) = verify::settling_time(v, "s", "threshold_s", spec.s_band);
  else if (S.has_s) one(kSettleS) = verify::settling_time(v, "s", "threshold_s", spec.s_band);
  one(kPeak) = verify::peak_abs_after(v, e, spec.peak_after);
  if (arm && !m.saturated_fraction.empty())
    one(kSaturated) = *std::max_element(m.saturated_fraction.begin(), m.saturated_fraction.end());
  one(kTEnd) = run.summary.t_end;
  // Theorem 1 (the ASO): V1's located reaching time, eq 36's bound from this sample's V1(0), and
  // whether its hypothesis V1' <= -kappa V1^lambda held (eta).
  std::optional<verify::Eta> eta;
  if (S.has_aso) {
    eta = verify::lyapunov_eta(S, v);
    one(kEta) = eta->rows ? eta->eta : NAN;
    if (const data::Channel* V = v.get("V1"); V && v.rows()) {
      one(kReachV1) = verify::settling_time(v, "V1", "threshold_V1", spec.v1_band);
      one(kBound) = v.t0 + verify::theorem1_time(S, verify::View::at(*V, 0));
    }
  }

  // A run that did not reach t_final supports no claim: each stays at -inf (a failure).
  const bool ok = run.summary.ok();
  for (std::size_t c = 0; c < spec.claims.size(); ++c) {
    const Claim& k = spec.claims[c];
    double& r = row.robustness[c];
    if (k.kind == Claim::Kind::StatusOk) {
      r = ok ? 1.0 : -1.0;
      continue;
    }
    if (!ok) continue;
    switch (k.kind) {
      case Claim::Kind::ErrorAfter: {
        const double peak = verify::peak_abs_after(v, e, k.after);
        r = std::isnan(peak) ? -INFINITY : k.max - peak;  // a NaN error is a failure, not "does not apply"
        break;
      }
      case Claim::Kind::SettlesBy: {
        const double t = k.signal == "s" ? one(kSettleS) : one(kSettleE1);
        r = std::isnan(t) ? NAN : k.by - t;
        break;
      }
      case Claim::Kind::ReachesByEq36: {
        // kappa = 0: eq 36 gives no bound. V1 still outside its band at the end: a failure by at
        // least the time past the bound, or undecided (NaN) when the run ends before the bound.
        const double t = one(kReachV1), bound = one(kBound), end = one(kTEnd);
        if (std::isnan(bound) || std::isnan(t)) r = NAN;
        else if (std::isfinite(t)) r = bound - t;
        else r = end < bound ? NAN : std::min(bound - end, -std::numeric_limits<double>::denorm_min());
        break;
      }
      case Claim::Kind::SaturatedBelow: r = k.max - one(kSaturated); break;
      case Claim::Kind::Check: {
        if (!eta) eta = verify::Eta{};  // set above with the ASO
        const verify::Context ctx{S, v, v, run, *eta};
        r = robustness_of_check(verify::run_check(k.check, ctx), v.t0);
        break;
      }
      case Claim::Kind::StatusOk: break;
    }
  }
}
}  // namespace

namespace {

void store(Results& res, std::size_t i, const Row& row) {
  std::copy(row.u.begin(), row.u.end(), res.u.begin() + static_cast<std::ptrdiff_t>(i * res.d));
  std::copy(row.x.begin(), row.x.end(), res.x.begin() + static_cast<std::ptrdiff_t>(i * res.d));
  res.status[i] = row.status;
  // Fixed-length strings in the file: one long solver message must not widen every row.
  res.message[i] = row.message.size() > kMaxMessage ? row.message.substr(0, kMaxMessage - 3) + "..." : row.message;
  for (std::size_t m = 0; m < row.measure.size(); ++m) {
    const std::size_t w = row.measure[m].size();
    std::copy(row.measure[m].begin(), row.measure[m].end(), res.measure[m].begin() + static_cast<std::ptrdiff_t>(i * w));
  }
  std::copy(row.robustness.begin(), row.robustness.end(), res.robustness.begin() + static_cast<std::ptrdiff_t>(i * res.claims));
  res.wall[i] = row.wall;
  res.done[i] = 1;
}

void put_doubles(std::vector<double>& out, const std::vector<double>& v) {
  out.push_back(static_cast<double>(v.size()));
  out.insert(out.end(), v.begin(), v.end());
}

std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 60) return fmt::format("{:.0f} s", s);
  if (s < 3600) return fmt::format("{:.0f} min {:02.0f} s", std::floor(s / 60), std::fmod(s, 60));
  return fmt::format("{:.0f} h {:02.0f} min", std::floor(s / 3600), std::fmod(s, 3600) / 60);
}

}  // namespace

std::vector<char> pack(std::size_t i, const Row& row) {
  std::vector<double> v = {static_cast<double>(i), static_cast<double>(row.status), row.interrupted ? 1.0 : 0.0, row.wall};
  put_doubles(v, row.u);
  put_doubles(v, row.x);
  v.push_back(static_cast<double>(row.measure.size()));
  for (const auto& m : row.measure) put_doubles(v, m);
  put_doubles(v, row.robustness);
  std::vector<char> out(sizeof(std::uint64_t) + v.size() * sizeof(double) + row.message.size());
  const std::uint64_t n = v.size();
  std::memcpy(out.data(), &n, sizeof n);
  std::memcpy(out.data() + sizeof n, v.data(), v.size() * sizeof(double));
  std::memcpy(out.data() + sizeof n + v.size() * sizeof(double), row.message.data(), row.message.size());
  return out;
}

Row unpack(const std::vector<char>& bytes, std::size_t* i) {
  std::uint64_t n = 0;
  if (bytes.size() < sizeof n) throw std::runtime_error("campaign: a truncated result message");
  std::memcpy(&n, bytes.data(), sizeof n);
  if (bytes.size() < sizeof n + n * sizeof(double)) throw std::runtime_error("campaign: a truncated result message");
  std::vector<double> v(n);
  std::memcpy(v.data(), bytes.data() + sizeof n, n * sizeof(double));
  std::size_t k = 0;
  auto next = [&] {
    if (k >= v.size()) throw std::runtime_error("campaign: a malformed result message");
    return v[k++];
  };
  auto vec = [&] {
    std::vector<double> out(static_cast<std::size_t>(next()));
    for (auto& x : out) x = next();
    return out;
  };
  Row row;
  *i = static_cast<std::size_t>(next());
  row.status = static_cast<std::int8_t>(next());
  row.interrupted = next() != 0;
  row.wall = next();
  row.u = vec();
  row.x = vec();
  row.measure.resize(static_cast<std::size_t>(next()));
  for (auto& m : row.measure) m = vec();
  row.robustness = vec();
  const std::size_t at = sizeof n + n * sizeof(double);
  row.message.assign(bytes.data() + at, bytes.size() - at);
  return row;
}

namespace {

// An adaptive grid: level 0 is the coarse lattice; level L runs the midpoints of every cell of
// spacing s = 2^(levels - L + 1) whose four corners do not all agree on the map's claim (holds,
// fails, or does not apply). What runs depends only on the table, so a resumed or repeated map
// runs the same points.
std::string coordinate(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt, Remote* remote);

std::string refine(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt, Remote* remote) {
  const std::size_t m = spec.lattice(), step = std::size_t{1} << spec.levels;
  auto at = [m](std::size_t ix, std::size_t iy) { return ix * m + iy; };
  auto kind = [&](std::size_t i) {
    const double r = results.robustness[i * results.claims + spec.map_claim];
    return std::isnan(r) ? 2 : r >= 0 ? 1 : 0;
  };
  std::vector<std::uint8_t> want(results.n, 0);
  for (std::size_t ix = 0; ix < m; ix += step)
    for (std::size_t iy = 0; iy < m; iy += step) want[at(ix, iy)] = 1;
  RunOptions o = opt;
  o.want = &want;
  o.finished_state = "running";
  // --max-samples is one budget for the whole map, not one per level.
  auto budget_left = [&](std::size_t ran_before) {
    if (opt.max_samples == 0) return true;
    const std::size_t ran = results.completed() - ran_before;
    if (ran >= o.max_samples) return false;
    o.max_samples -= ran;
    return true;
  };
  std::size_t mark = results.completed();
  std::string state = coordinate(spec, results, out, o, remote);
  for (int level = 1; level <= spec.levels && state == "running"; ++level) {
    const std::size_t s = step >> (level - 1), h = s / 2;
    bool any = false;
    for (std::size_t ix = 0; ix + s < m; ix += s)
      for (std::size_t iy = 0; iy + s < m; iy += s) {
        const std::size_t c[4] = {at(ix, iy), at(ix + s, iy), at(ix, iy + s), at(ix + s, iy + s)};
        if (!(results.done[c[0]] && results.done[c[1]] && results.done[c[2]] && results.done[c[3]])) continue;
        const int k = kind(c[0]);
        if (kind(c[1]) == k && kind(c[2]) == k && kind(c[3]) == k) continue;
        for (const std::size_t p : {at(ix + h, iy), at(ix, iy + h), at(ix + s, iy + h), at(ix + h, iy + s), at(ix + h, iy + h)})
          want[p] = 1;
        any = true;
      }
    if (!any) break;
    if (!budget_left(mark)) {
      state = "partial";
      break;
    }
    mark = results.completed();
    state = coordinate(spec, results, out, o, remote);
  }
  if (state == "running") state = "complete";
  write_file(out, spec, results, opt.shard, state);
  return state;
}

}  // namespace

std::string run_with(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt, Remote* remote) {
  if (spec.sampler == Sampler::AdaptiveGrid) return refine(spec, results, out, opt, remote);
  return coordinate(spec, results, out, opt, remote);
}

std::string run(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt) {
  return run_with(spec, results, out, opt, nullptr);
}

namespace {

std::string coordinate(const Spec& spec, Results& results, const std::string& out, const RunOptions& opt, Remote* remote) {
  const Design design(spec);
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < results.n; ++i)
    if (opt.shard.mine(i) && !results.done[i] && (!opt.want || (*opt.want)[i])) todo.push_back(i);
  if (opt.max_samples > 0 && todo.size() > opt.max_samples) todo.resize(opt.max_samples);
  const std::size_t workers = std::max<std::size_t>(
      1, std::min<std::size_t>(todo.size(), opt.threads > 0 ? static_cast<std::size_t>(opt.threads)
                                                            : std::max(1u, std::thread::hardware_concurrency())));
  std::mutex mu;
  std::condition_variable cv;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> abort{false};
  std::size_t finished = 0, failed = 0, running = 0, lost = 0;
  const std::size_t before = results.completed();
  std::exception_ptr error;
  // The next sample for a local thread or a remote process; none once a signal or an error came.
  auto take = [&]() -> std::optional<std::size_t> {
    if (solver::stop_requested() || abort) return std::nullopt;
    const std::size_t k = next++;
    if (k >= todo.size()) return std::nullopt;
    return todo[k];
  };
  auto put = [&](std::size_t i, const Row& row) {
    std::lock_guard<std::mutex> lock(mu);
    if (row.interrupted) {  // a signal stopped it (here or on another rank): run again on --resume
      ++lost;
      return;
    }
    store(results, i, row);
    ++finished;
    if (row.status != 0) ++failed;
  };
  auto work = [&] {
    for (auto i = take(); i; i = take()) {
      try {
        put(*i, evaluate(spec, design, *i));
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
        abort = true;
      }
      cv.notify_one();
    }
    std::lock_guard<std::mutex> lock(mu);
    --running;
    cv.notify_one();
  };
  std::vector<std::thread> pool;
  if (!todo.empty()) {
    running = workers;
    for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(work);
  }
  bool remote_busy = remote != nullptr;

  const auto t0 = std::chrono::steady_clock::now();
  auto last_write = t0, last_say = t0;
  std::size_t said = 0;  // samples finished at the last line
  const std::size_t step = opt.progress_fraction > 0
                               ? std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(opt.progress_fraction * static_cast<double>(todo.size()))))
                               : 0;
  auto say = [&](bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!opt.progress) return;
    const bool due = now - last_say >= std::chrono::duration<double>(opt.progress_seconds) || (step > 0 && finished >= said + step);
    if (!force && !due) return;
    last_say = now;
    said = finished;
    const double el = std::chrono::duration<double>(now - t0).count();
    const double rate = el > 0 ? static_cast<double>(finished) / el : 0;
    const double left = rate > 0 ? static_cast<double>(todo.size() - finished) / rate : INFINITY;
    opt.progress(fmt::format("campaign: {}/{} samples of shard {} ({} not ok), {:.2f} samples/s, about {} left", before + finished,
                             before + todo.size(), opt.shard.text(), failed, rate, finished == todo.size() ? "0 s" : duration_text(left)));
  };
  // The coordinator's own failures (a checkpoint that cannot be written, an MPI error, the
  // progress line) stop the hand-out, and the threads are joined before anything is rethrown.
  try {
    {
      std::unique_lock<std::mutex> lock(mu);
      while (running > 0 || remote_busy) {
        if (remote) {
          lock.unlock();
          remote_busy = remote->serve(take, put);
          lock.lock();
          cv.wait_for(lock, std::chrono::milliseconds(1));  // a rank waits at most this for its next sample
        } else {
          cv.wait_for(lock, std::chrono::milliseconds(500));
        }
        say(false);
        const auto now = std::chrono::steady_clock::now();
        if (now - last_write > std::chrono::duration<double>(opt.checkpoint_seconds) && (running > 0 || remote_busy)) {
          const Results copy = results;
          lock.unlock();
          write_file(out, spec, copy, opt.shard, "running");
          lock.lock();
          last_write = std::chrono::steady_clock::now();
        }
      }
    }
  } catch (...) {
    abort = true;
    for (auto& t : pool)
      if (t.joinable()) t.join();
    throw;
  }
  for (auto& t : pool) t.join();
  if (error) {
    // What the threads recorded is kept (resumable) before the error goes up.
    try {
      write_file(out, spec, results, opt.shard, "interrupted");
    } catch (...) {
    }
    std::rethrow_exception(error);
  }
  say(true);
  std::size_t mine = 0, have = 0;
  for (std::size_t i = 0; i < results.n; ++i)
    if (opt.shard.mine(i) && (!opt.want || (*opt.want)[i])) ++mine, have += results.done[i];
  const std::string state = have == mine ? opt.finished_state : solver::stop_requested() || lost > 0 ? "interrupted" : "partial";
  write_file(out, spec, results, opt.shard, state);
  return state;
}

}  // namespace

std::vector<ClaimStats> claim_stats(const Spec& spec, const Results& r) {
  std::vector<ClaimStats> out(r.claims);
  for (std::size_t c = 0; c < r.claims; ++c) {
    ClaimStats& s = out[c];
    for (std::size_t i = 0; i < r.n; ++i) {
      if (!r.done[i]) continue;
      if (undecided_status(r.status[i])) {
        ++s.undecided;
        continue;
      }
      const double v = r.robustness[i * r.claims + c];
      if (std::isnan(v)) continue;
      ++s.evaluated;
      if (v < 0) ++s.failures;
      if (s.worst_sample < 0 || v < s.worst) s.worst = v, s.worst_sample = static_cast<std::int64_t>(i);
    }
    if (s.evaluated > 0) s.fraction = static_cast<double>(s.failures) / static_cast<double>(s.evaluated);
    clopper_pearson(s.failures, s.evaluated, spec.confidence, &s.lower, &s.upper, &s.upper_one_sided);
    if (s.undecided == 0) {
      s.upper_if_failed = s.upper_one_sided;
    } else {
      double lo = NAN, hi = NAN;
      clopper_pearson(s.failures + s.undecided, s.evaluated + s.undecided, spec.confidence, &lo, &hi, &s.upper_if_failed);
    }
  }
  return out;
}

std::string summary_table(const Spec& spec, const Results& r) {
  std::string o;
  std::map<std::string, std::size_t> counts;
  std::size_t recorded = 0;
  for (std::size_t i = 0; i < r.n; ++i)
    if (r.done[i]) ++recorded, ++counts[status_name(r.status[i])];
  o += fmt::format("campaign   {} ({}): {} of {} samples recorded, {} over {} input{}{}\n", spec.name, spec.path, recorded, r.n,
                   to_string(spec.sampler), r.d, r.d == 1 ? "" : "s",
                   spec.sampler == Sampler::Grid ? "" : fmt::format(", seed {}", spec.seed));
  std::string st;
  for (const auto& [k, v] : counts) st += fmt::format("{}{} {}", st.empty() ? "" : ", ", k, v);
  o += fmt::format("status     {}\n", st.empty() ? "none recorded" : st);
  const auto stats = claim_stats(spec, r);
  const double pct = 100 * spec.confidence;
  if (spec.sampler == Sampler::AdaptiveGrid || spec.sampler == Sampler::Grid)
    o += fmt::format("           ({}: the fractions are of the grid points run, not probabilities{})\n",
                     spec.sampler == Sampler::Grid ? "a grid" : "an adaptive grid",
                     spec.sampler == Sampler::AdaptiveGrid ? "; the points crowd at the boundary of claim " + spec.claims[spec.map_claim].name : "");
  o += fmt::format("\n{:<28} {:>9} {:>9} {:>22} {:>12} {:>12}\n", "claim", "failures", "fraction",
                   fmt::format("{:g} % Clopper-Pearson", pct), "upper 1-side", "worst");
  for (std::size_t c = 0; c < stats.size(); ++c) {
    const auto& s = stats[c];
    o += fmt::format("{:<28} {:>9} {:>9.4g} {:>22} {:>12.4g} {:>12.4g}\n", spec.claims[c].name,
                     fmt::format("{}/{}", s.failures, s.evaluated), s.fraction, fmt::format("[{:.4g}, {:.4g}]", s.lower, s.upper),
                     s.upper_one_sided, s.worst);
    if (s.undecided > 0)
      o += fmt::format("{:<28}   {} undecided (stopped by the wall clock, not counted above); counted as failures, the "
                       "one-sided upper bound is {:.4g}\n", "", s.undecided, s.upper_if_failed);
    if (s.failures == 0) {
      o += fmt::format("{:<28}   {}: holds on every sample that applies\n", "", spec.claims[c].describe());
    } else {
      const auto i = static_cast<std::size_t>(s.worst_sample);
      std::string at;
      for (std::size_t j = 0; j < r.d; ++j) at += fmt::format("{}{} = {:.6g}", j ? ", " : "", spec.inputs[j].name(), r.x[i * r.d + j]);
      o += fmt::format("{:<28}   {}; worst at sample {}: {}\n", "", spec.claims[c].describe(), i, at);
    }
  }
  return o;
}

}  // namespace settle::campaign
