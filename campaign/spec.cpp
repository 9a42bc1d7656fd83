// settle/campaign: the campaign-file loader (spec.hpp; every key in docs/campaign.md).
#include "campaign/spec.hpp"

#include <boost/math/distributions/normal.hpp>

#include <cmath>
#include <filesystem>
#include <set>

#include <fmt/format.h>

#include "campaign/run.hpp"
#include "data/process.hpp"
#include "verify/checks.hpp"

namespace settle::campaign {

using data::InputError;
using Reader = data::TomlReader;

namespace {

// Each choice of the file, one list: its value and its name (to_string, parsing and the
// "expected ..." of an error read it).
template <class E>
struct Named {
  E value;
  const char* name;
};
constexpr Named<Distribution> kDistributions[] = {{Distribution::Uniform, "uniform"},
                                                  {Distribution::Normal, "normal"},
                                                  {Distribution::TruncatedNormal, "truncated_normal"},
                                                  {Distribution::LogUniform, "log_uniform"}};
constexpr Named<Sampler> kSamplers[] = {{Sampler::MonteCarlo, "monte_carlo"},
                                        {Sampler::LatinHypercube, "latin_hypercube"},
                                        {Sampler::Sobol, "sobol"},
                                        {Sampler::Grid, "grid"},
                                        {Sampler::AdaptiveGrid, "adaptive_grid"}};
constexpr Named<Claim::Kind> kClaimKinds[] = {{Claim::Kind::ErrorAfter, "error_after"},
                                              {Claim::Kind::SettlesBy, "settles_by"},
                                              {Claim::Kind::ReachesByEq36, "reaches_by_eq36"},
                                              {Claim::Kind::SaturatedBelow, "saturated_below"},
                                              {Claim::Kind::StatusOk, "status_ok"},
                                              {Claim::Kind::Check, "check"}};

template <class E, std::size_t N>
const char* name_of(const Named<E> (&list)[N], E v) {
  for (const auto& n : list)
    if (n.value == v) return n.name;
  return "?";
}

// The value named `name`, or a one-line error at `key`: expected "a", "b" or "c".
template <class E, std::size_t N>
E parse_choice(const data::TomlReader& r, const toml::node* at, const std::string& key, const Named<E> (&list)[N],
               const std::string& name) {
  std::string expected;
  for (std::size_t i = 0; i < N; ++i) {
    if (name == list[i].name) return list[i].value;
    expected += fmt::format("{}\"{}\"", i == 0 ? "" : i + 1 == N ? " or " : ", ", list[i].name);
  }
  r.fail(at, key, fmt::format("expected {} (got \"{}\")", expected, name));
}

}  // namespace

const char* to_string(Distribution d) { return name_of(kDistributions, d); }
const char* to_string(Sampler s) { return name_of(kSamplers, s); }

double Input::from_unit(double u) const {
  switch (distribution) {
    case Distribution::Uniform: return low + u * (high - low);
    case Distribution::LogUniform: return std::exp(std::log(low) + u * (std::log(high) - std::log(low)));
    case Distribution::Normal: {
      const boost::math::normal_distribution<double> n(mean, sd);
      return boost::math::quantile(n, u);
    }
    case Distribution::TruncatedNormal: {
      const boost::math::normal_distribution<double> n(mean, sd);
      const double a = boost::math::cdf(n, low), b = boost::math::cdf(n, high);
      // Strictly inside (0, 1): far in a tail the cdf of a bound is exactly 0 or 1, where the
      // quantile is infinite.
      const double p = std::clamp(a + u * (b - a), std::max(a, 0x1p-1000), std::min(b, 1 - 0x1p-53));
      return std::clamp(boost::math::quantile(n, p), low, high);
    }
  }
  return NAN;
}

std::string Input::describe() const {
  switch (distribution) {
    case Distribution::Uniform: return fmt::format("uniform({:g}, {:g})", low, high);
    case Distribution::LogUniform: return fmt::format("log_uniform({:g}, {:g})", low, high);
    case Distribution::Normal: return fmt::format("normal({:g}, {:g})", mean, sd);
    case Distribution::TruncatedNormal: return fmt::format("truncated_normal({:g}, {:g}, [{:g}, {:g}])", mean, sd, low, high);
  }
  return "?";
}

std::string Claim::kind_name() const { return name_of(kClaimKinds, kind); }

std::string Claim::describe() const {
  switch (kind) {
    case Kind::ErrorAfter: return fmt::format("|e1| <= {:g} from t = {:g} s on", max, after);
    case Kind::SettlesBy: return fmt::format("|{}| settles into its band by t = {:g} s", signal, by);
    case Kind::ReachesByEq36: return "V1 reaches its band within eq 36's bound";
    case Kind::SaturatedBelow: return fmt::format("saturated less than {:g} of the time", max);
    case Kind::StatusOk: return "the run reaches t_final (status ok)";
    case Kind::Check: return fmt::format("verify check {} passes", check);
  }
  return "?";
}

const std::vector<std::string>& single_run_checks() {
  static const std::vector<std::string> ids = [] {
    std::vector<std::string> out;
    for (const auto& c : verify::check_catalog())
      if (c.single_run) out.push_back(c.id);
    return out;
  }();
  return ids;
}

std::vector<std::string> Spec::overrides(const std::vector<double>& x) const {
  std::vector<std::string> ov = base_overrides;
  const auto px = data::key_overrides(base, std::vector<data::KeyRef>(inputs.begin(), inputs.end()), x);
  ov.insert(ov.end(), px.begin(), px.end());
  return ov;
}

std::size_t Spec::lattice() const {
  if (sampler != Sampler::AdaptiveGrid || inputs.empty()) return 0;
  return static_cast<std::size_t>(inputs[0].points - 1) * (std::size_t{1} << levels) + 1;
}

void Spec::coarsen(int points, int new_levels) {
  if (sampler != Sampler::AdaptiveGrid) throw std::logic_error("coarsen: not an adaptive grid");
  for (auto& i : inputs) i.points = points;
  levels = new_levels;
  samples = lattice() * lattice();
  text += fmt::format("\n# drawn coarser than written: sampling.points = {}, sampling.levels = {}\n", points, new_levels);
}

data::Scenario Spec::scenario(const std::vector<double>& x) const { return data::load_scenario(base_path, overrides(x)); }

namespace {

Input read_input(const Reader& r, const toml::table& t, const data::Scenario& base, Sampler sampler, long grid_points,
                 const std::vector<Input>& seen, const std::vector<std::string>& sets) {
  r.only(t, "input.", {"key", "component", "distribution", "low", "high", "mean", "sd", "points"});
  Input in;
  in.key = r.str(t, "key", "input.key", "", true);
  in.line = static_cast<int>(t.source().begin.line);
  bool found = false;
  const std::vector<double> base_v = data::resolved_numbers(base, in.key, &found);
  if (!found) {
    std::vector<std::string> all;
    for (const auto& [k, doc] : data::schema_keys()) all.push_back(k);
    const std::string hint = data::suggest_key(in.key, all);
    r.fail(t.get("key"), "input.key",
           fmt::format("\"{}\" is not a key of the base scenario{}", in.key, hint.empty() ? "" : " (" + hint + ")"));
  }
  if (base_v.empty()) r.fail(t.get("key"), "input.key", fmt::format("\"{}\" is not a numeric key", in.key));
  // The one element it names ("plant.q0[0]" is plant.q0's first component), so that two
  // spellings of one element are seen to be the same input.
  data::KeyRef ref;
  try {
    ref = data::canonical_ref(base, in.key, -1);
  } catch (const InputError& e) {
    r.fail(t.get("key"), "input.key", e.what());
  }
  const bool vec = ref.width > 1 || data::is_vector_key(base, ref.key);
  if (t.get("component") && (!vec || ref.component >= 0))
    r.fail(t.get("component"), "input.component",
           ref.component >= 0 ? fmt::format("\"{}\" already names one component", in.key) : "the key is a scalar, not a vector");
  const long comp = r.integer(t, "component", "input.component", 0, 1, vec ? ref.width : 0);
  if (comp > 0) ref.component = static_cast<int>(comp - 1);
  static_cast<data::KeyRef&>(in) = ref;
  if (!vec) in.width = 1;
  data::refuse_twice(r, t.get("key"), "input.key", in, std::vector<data::KeyRef>(seen.begin(), seen.end()), sets, "an input");

  in.distribution = parse_choice(r, t.get("distribution"), "input.distribution", kDistributions,
                                 r.str(t, "distribution", "input.distribution", "uniform"));
  const bool bounded = in.distribution != Distribution::Normal;
  const bool gaussian = in.distribution == Distribution::Normal || in.distribution == Distribution::TruncatedNormal;
  auto refuse = [&](const char* key, const std::string& why) {
    if (t.get(key)) r.fail(t.get(key), std::string("input.") + key, why);
  };
  if (bounded) {
    in.low = r.num(t, "low", "input.low", 0, true, -INFINITY, false, INFINITY, "a finite number");
    in.high = r.num(t, "high", "input.high", 0, true, -INFINITY, false, INFINITY, "a finite number");
    if (!(in.high > in.low))
      r.fail(t.get("high"), "input.high", fmt::format("expected > input.low = {:g}: the range is empty (got {:g})", in.low, in.high));
    if (in.distribution == Distribution::LogUniform && !(in.low > 0))
      r.fail(t.get("low"), "input.low", fmt::format("expected > 0 for a log-uniform input (got {:g})", in.low));
  } else {
    refuse("low", "a normal input is unbounded; use distribution = \"truncated_normal\" for bounds");
    refuse("high", "a normal input is unbounded; use distribution = \"truncated_normal\" for bounds");
  }
  if (gaussian) {
    in.mean = r.num(t, "mean", "input.mean", 0, true, -INFINITY, false, INFINITY, "a finite number");
    in.sd = r.num(t, "sd", "input.sd", 0, true, 0, true, INFINITY, "> 0");
    if (in.distribution == Distribution::TruncatedNormal) {
      const boost::math::normal_distribution<double> n(in.mean, in.sd);
      if (!(boost::math::cdf(n, in.high) - boost::math::cdf(n, in.low) > 1e-12))
        r.fail(t.get("low"), "input.low",
               fmt::format("[{:g}, {:g}] holds no probability of normal({:g}, {:g})", in.low, in.high, in.mean, in.sd));
    }
  } else {
    refuse("mean", fmt::format("a {} input has no mean key (it takes low and high)", to_string(in.distribution)));
    refuse("sd", fmt::format("a {} input has no sd key (it takes low and high)", to_string(in.distribution)));
  }
  if (sampler == Sampler::Grid || sampler == Sampler::AdaptiveGrid) {
    if (!bounded) r.fail(t.get("distribution"), "input.distribution", "a grid needs bounds: an unbounded normal input cannot be gridded");
    if (sampler == Sampler::AdaptiveGrid) refuse("points", "an adaptive grid has one sampling.points for both inputs");
    in.points = static_cast<int>(r.integer(t, "points", "input.points", grid_points, 2, 100000));
  } else {
    refuse("points", "points is for sampling.method = \"grid\" or \"adaptive_grid\"");
  }
  return in;
}

Claim read_claim(const Reader& r, const toml::table& t, const Spec& s, std::size_t index) {
  Claim c;
  c.line = static_cast<int>(t.source().begin.line);
  c.kind = parse_choice(r, t.get("kind"), "claim.kind", kClaimKinds, r.str(t, "kind", "claim.kind", "", true));
  const double tf = s.base.solver.t_final, t0 = s.base.solver.t0;
  const std::string in_span = fmt::format("in [t0, t_final] = [{:g}, {:g}]", t0, tf);
  if (c.kind == Claim::Kind::ErrorAfter) {
    r.only(t, "claim.", {"name", "kind", "after", "max"});
    c.after = r.num(t, "after", "claim.after", 0, true, t0, false, tf, in_span);
    c.max = r.num(t, "max", "claim.max", 0, true, 0, true, INFINITY, "> 0");
  } else if (c.kind == Claim::Kind::SettlesBy) {
    r.only(t, "claim.", {"name", "kind", "signal", "by"});
    c.signal = r.str(t, "signal", "claim.signal", s.approach() ? "s" : "e1");
    if (c.signal != "e1" && c.signal != "s")
      r.fail(t.get("signal"), "claim.signal", fmt::format("expected \"e1\" or \"s\" (got \"{}\")", c.signal));
    if (s.approach() && c.signal != "s") r.fail(t.get("signal"), "claim.signal", "the approach-law model has s only");
    if (!s.approach() && c.signal == "s" && !s.base.controller.caps().surface)
      r.fail(t.get("signal"), "claim.signal", fmt::format("controller.kind = \"{}\" has no surface s", s.base.controller_name()));
    c.by = r.num(t, "by", "claim.by", 0, true, t0, false, tf, in_span);
  } else if (c.kind == Claim::Kind::ReachesByEq36) {
    r.only(t, "claim.", {"name", "kind"});
    const verify::Tolerances tol;
    if (!verify::Setup(s.base, tol).has_aso)
      r.fail(t.get("kind"), "claim.kind",
             fmt::format("Theorem 1's eq 36 is stated for a controller with the ASO (cffop_fnitsmc_nn_aso); the base scenario's is \"{}\"",
                         s.approach() ? "the approach law" : s.base.controller_name()));
  } else if (c.kind == Claim::Kind::SaturatedBelow) {
    r.only(t, "claim.", {"name", "kind", "max"});
    if (s.approach()) r.fail(t.get("kind"), "claim.kind", "the approach-law model has no actuator to saturate");
    c.max = r.num(t, "max", "claim.max", 0, true, 0, false, 1, "in [0, 1]");
  } else if (c.kind == Claim::Kind::StatusOk) {
    r.only(t, "claim.", {"name", "kind"});
  } else {
    r.only(t, "claim.", {"name", "kind", "id"});
    c.check = r.str(t, "id", "claim.id", "", true);
    const auto& ok = single_run_checks();
    if (std::find(ok.begin(), ok.end(), c.check) == ok.end()) {
      std::string list;
      for (const auto& id : ok) list += (list.empty() ? "" : ", ") + id;
      const std::string hint = data::suggest_key(c.check, ok);
      r.fail(t.get("id"), "claim.id",
             fmt::format("\"{}\" is not a check of one run{} (one of {}; the others rerun the scenario)", c.check,
                         hint.empty() ? "" : " (" + hint + ")", list));
    }
  }
  c.name = r.str(t, "name", "claim.name", fmt::format("claim{}", index + 1));
  return c;
}

}  // namespace

Spec load_spec(const std::string& path) {
  namespace fs = std::filesystem;
  Spec s;
  s.path = path;
  const toml::table root = data::read_toml_file(path, "campaign", &s.text);
  const Reader r(path);
  r.only(root, "", {"campaign", "sampling", "measures", "input", "claim", "statistics", "falsify"});

  const toml::table* ca = r.table(root, "campaign", "campaign");
  if (!ca) r.fail(&root, "campaign", "missing (required: the [campaign] table with base = \"SCENARIO.toml\")");
  r.only(*ca, "campaign.", {"name", "description", "base", "set"});
  s.name = r.str(*ca, "name", "campaign.name", fs::path(path).stem().string());
  s.description = r.str(*ca, "description", "campaign.description", "");
  const std::string base = r.str(*ca, "base", "campaign.base", "", true);
  s.base_path = fs::path(base).is_absolute() ? base : (fs::path(path).parent_path() / base).lexically_normal().string();
  s.base_overrides = r.strings(*ca, "set", "campaign.set");
  try {
    s.base = data::load_scenario(s.base_path, s.base_overrides);
  } catch (const InputError& e) {
    throw InputError(fmt::format("{}: campaign.base: {}", r.at(ca->get("base")), e.what()));
  }

  static const toml::table empty;
  const toml::table* sa = r.table(root, "sampling", "sampling");
  const toml::table& smp = sa ? *sa : empty;
  r.only(smp, "sampling.", {"method", "samples", "seed", "points", "levels", "claim", "max_memory_mb"});
  s.sampler = parse_choice(r, smp.get("method"), "sampling.method", kSamplers, r.str(smp, "method", "sampling.method", "monte_carlo"));
  constexpr long kMaxSamples = 100000000;
  const bool gridded = s.sampler == Sampler::Grid || s.sampler == Sampler::AdaptiveGrid;
  if (gridded && smp.get("samples"))
    r.fail(smp.get("samples"), "sampling.samples", "a grid's size is the product of its points (sampling.points, input.points)");
  const long samples = gridded ? 0 : r.integer(smp, "samples", "sampling.samples", 100, 1, kMaxSamples);
  if (!gridded && smp.get("points"))
    r.fail(smp.get("points"), "sampling.points", "points is for sampling.method = \"grid\" or \"adaptive_grid\"");
  for (const char* k : {"levels", "claim"})
    if (s.sampler != Sampler::AdaptiveGrid && smp.get(k))
      r.fail(smp.get(k), std::string("sampling.") + k, "only for sampling.method = \"adaptive_grid\"");
  s.levels = static_cast<int>(r.integer(smp, "levels", "sampling.levels", 3, 0, 10));
  const long grid_points = r.integer(smp, "points", "sampling.points", 9, 2, 100000);
  s.seed = static_cast<std::uint64_t>(r.integer(smp, "seed", "sampling.seed", 1, 0, std::numeric_limits<long>::max()));
  s.max_memory_mb = r.num(smp, "max_memory_mb", "sampling.max_memory_mb", 1024, false, 0, true, 1e7, "> 0 (MiB)");
  // A declared budget beyond the machine's memory is no budget: the run would die of it later.
  if (const double machine = data::physical_memory_mb(); machine > 0 && s.max_memory_mb > machine)
    r.fail(smp.get("max_memory_mb"), "sampling.max_memory_mb",
           fmt::format("expected at most this machine's memory, {:.0f} MiB (got {:g})", machine, s.max_memory_mb));

  const toml::table* me = r.table(root, "measures", "measures");
  const toml::table& mt = me ? *me : empty;
  r.only(mt, "measures.", {"e1_band", "s_band", "v1_band", "peak_after"});
  const verify::Tolerances defaults;
  s.e1_band = r.num(mt, "e1_band", "measures.e1_band", 0.01, false, 0, true, INFINITY, "> 0");
  s.s_band = r.num(mt, "s_band", "measures.s_band", 0.01, false, 0, true, INFINITY, "> 0");
  s.v1_band = r.num(mt, "v1_band", "measures.v1_band", defaults["reaching.band"], false, 0, true, INFINITY, "> 0");
  s.peak_after = r.num(mt, "peak_after", "measures.peak_after", s.base.solver.t0, false, s.base.solver.t0, false,
                       s.base.solver.t_final, fmt::format("in [t0, t_final] = [{:g}, {:g}]", s.base.solver.t0, s.base.solver.t_final));

  const toml::node* in = root.get("input");
  if (!in) r.fail(&root, "input", "missing (required: at least one [[input]] with key and a distribution)");
  if (!in->is_array_of_tables()) r.fail(in, "input", "expected an array of tables [[input]]");
  std::vector<const toml::table*> input_tables;
  for (const auto& e : *in->as_array()) {
    input_tables.push_back(e.as_table());
    s.inputs.push_back(read_input(r, *e.as_table(), s.base, s.sampler, grid_points, s.inputs, s.base_overrides));
  }
  if (s.sampler == Sampler::Sobol && s.inputs.size() > 1000)
    r.fail(in, "input", fmt::format("{} inputs: Boost.Random's Sobol sequence has at most 1000 dimensions here", s.inputs.size()));

  if (s.sampler == Sampler::AdaptiveGrid && s.inputs.size() != 2)
    r.fail(in, "input", fmt::format("an adaptive grid maps two inputs (got {})", s.inputs.size()));
  if (s.sampler == Sampler::AdaptiveGrid) {
    const double m = static_cast<double>(s.lattice());
    if (m * m > kMaxSamples)
      r.fail(smp.get("levels") ? smp.get("levels") : sa ? sa : &root, "sampling.levels",
             fmt::format("the finest lattice has {:g} x {:g} points (at most {} in all)", m, m, kMaxSamples));
    s.samples = static_cast<std::size_t>(m * m);
  } else if (s.sampler == Sampler::Grid) {
    double n = 1;
    for (const auto& i : s.inputs) n *= i.points;
    if (n > kMaxSamples)
      r.fail(sa ? sa : &root, "sampling.points", fmt::format("the grid has {:g} points (at most {})", n, kMaxSamples));
    s.samples = static_cast<std::size_t>(n);
  } else {
    s.samples = static_cast<std::size_t>(samples);
  }

  if (const toml::node* cn = root.get("claim")) {
    if (!cn->is_array_of_tables()) r.fail(cn, "claim", "expected an array of tables [[claim]]");
    std::set<std::string> names;
    std::size_t i = 0;
    for (const auto& e : *cn->as_array()) {
      s.claims.push_back(read_claim(r, *e.as_table(), s, i++));
      if (!names.insert(s.claims.back().name).second)
        r.fail(e.as_table()->get("name"), "claim.name", fmt::format("the claim name \"{}\" is used twice", s.claims.back().name));
    }
  }
  if (s.claims.empty()) {
    Claim c;
    c.kind = Claim::Kind::StatusOk;
    c.name = "status_ok";
    s.claims.push_back(c);
  }

  // The declared memory holds the results table at its peak (table_bytes_per_sample: the
  // table, the copy a checkpoint writes from, and the file's message column).
  {
    const double per_sample = table_bytes_per_sample(s.inputs.size(), static_cast<std::size_t>(s.joints()), s.claims.size());
    const double mb = per_sample * static_cast<double>(s.samples) / (1024.0 * 1024.0);
    if (mb > s.max_memory_mb)
      r.fail(sa && smp.get(gridded ? "points" : "samples") ? smp.get(gridded ? "points" : "samples") : &root,
             gridded ? "sampling.points" : "sampling.samples",
             fmt::format("{} samples need {:.0f} MiB for the results, more than sampling.max_memory_mb = {:g}", s.samples, mb,
                         s.max_memory_mb));
  }

  // A claim named by `key` in table t (default: the first claim).
  auto claim_named = [&](const toml::table& t, const char* k, const std::string& key) {
    const std::string want = r.str(t, k, key, s.claims.front().name);
    std::vector<std::string> names;
    for (std::size_t i = 0; i < s.claims.size(); ++i) {
      if (s.claims[i].name == want) return i;
      names.push_back(s.claims[i].name);
    }
    const std::string hint = data::suggest_key(want, names);
    r.fail(t.get(k), key, fmt::format("\"{}\" is not a claim of this campaign{}", want, hint.empty() ? "" : " (" + hint + ")"));
  };
  if (s.sampler == Sampler::AdaptiveGrid) s.map_claim = claim_named(smp, "claim", "sampling.claim");

  if (const toml::table* fa = r.table(root, "falsify", "falsify")) {
    r.only(*fa, "falsify.", {"claim", "algorithm", "budget", "polish", "polish_share", "stop_at_violation"});
    Falsify& F = s.falsify;
    F.present = true;
    F.claim = claim_named(*fa, "claim", "falsify.claim");
    auto algorithm = [&](const char* key, const std::string& def, bool global) {
      const std::string name = r.str(*fa, key, std::string("falsify.") + key, def);
      using tuning::Algorithm;
      const std::vector<Algorithm> ok = global ? std::vector<Algorithm>{Algorithm::GnIsres, Algorithm::GnDirectL, Algorithm::GnCrs2Lm}
                                               : std::vector<Algorithm>{Algorithm::LnBobyqa, Algorithm::LnSbplx, Algorithm::LnCobyla};
      std::string list;
      for (Algorithm a : ok) {
        if (name == tuning::to_string(a)) return a;
        list += fmt::format("{}\"{}\"", list.empty() ? "" : ", ", tuning::to_string(a));
      }
      r.fail(fa->get(key), std::string("falsify.") + key,
             fmt::format("expected one of {}{} (got \"{}\")", list, global ? "" : ", or \"none\"", name));
    };
    F.algorithm = algorithm("algorithm", "GN_ISRES", true);
    F.polish = r.str(*fa, "polish", "falsify.polish", "LN_BOBYQA") != "none";
    if (F.polish) F.polish_algorithm = algorithm("polish", "LN_BOBYQA", false);
    F.budget = static_cast<std::size_t>(r.integer(*fa, "budget", "falsify.budget", 200, 4, 1000000));
    F.polish_share = r.num(*fa, "polish_share", "falsify.polish_share", 0.25, false, 0, false, 0.9, "in [0, 0.9]");
    F.stop_at_violation = r.boolean(*fa, "stop_at_violation", "falsify.stop_at_violation", false);
  }

  const toml::table* st = r.table(root, "statistics", "statistics");
  const toml::table& stt = st ? *st : empty;
  r.only(stt, "statistics.", {"confidence"});
  s.confidence = r.num(stt, "confidence", "statistics.confidence", 0.95, false, 0, true, 1 - 1e-12, "in (0, 1)");
  if (!(s.confidence < 1)) r.fail(stt.get("confidence"), "statistics.confidence", fmt::format("expected in (0, 1) (got {:g})", s.confidence));

  // Every input must give a loadable scenario at the ends of its range (or at mean +- 3 sd).
  for (std::size_t i = 0; i < s.inputs.size(); ++i) {
    const bool bounded = s.inputs[i].distribution != Distribution::Normal;
    for (double u : {bounded ? 0.0 : 1e-3, 0.5, bounded ? 1.0 : 1 - 1e-3}) {
      std::vector<double> x;
      for (std::size_t j = 0; j < s.inputs.size(); ++j) x.push_back(s.inputs[j].from_unit(j == i ? u : 0.5));
      try {
        (void)s.scenario(x);
      } catch (const std::exception& e) {
        r.fail(input_tables[i], "input.key",
               fmt::format("{} = {:g} gives a scenario that does not load: {}", s.inputs[i].name(), x[i], e.what()));
      }
    }
  }
  return s;
}

}  // namespace settle::campaign
