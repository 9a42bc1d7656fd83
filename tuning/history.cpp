// settle/tuning: tune.h5 writer and reader (history.hpp; layout in docs/tuning.md).
#include "tuning/history.hpp"

#include "data/process.hpp"

#include <cmath>

#include <fmt/format.h>

#include "data/h5base.hpp"
#include "data/run.hpp"

namespace settle::tuning {
namespace {

using namespace data::h5;

constexpr const char* kFormat = "settle-tune";
constexpr const char* kFormatVersion = "2";

std::string scale_name(Scale s) { return s == Scale::Log ? "log" : "linear"; }

class Writer : public WriterBase {
 public:
  explicit Writer(const std::string& path) : WriterBase(path, "tune: ") {}

  void write(const std::string& tmp, const Spec& spec, const Evaluator& ev, const RunOutcome& out,
             const std::string& status, const Summary& sum) {
    Handle file = create_file(tmp);
    const hid_t f = file.get();
    const std::pair<const char*, std::string> strings[] = {
        {"format", kFormat},
        {"format_version", kFormatVersion},
        {"settle_version", data::kVersion},
        {"git_revision", data::kGitRevision},
        {"tuning_name", spec.name},
        {"tuning_path", spec.path},
        {"tuning_toml", spec.text},
        {"base_scenario_path", spec.base_path},
        {"base_scenario_toml", spec.base.resolved_toml},
        {"algorithm", to_string(spec.settings.algorithm)},
        {"polish", spec.settings.polish ? to_string(spec.settings.polish_algorithm) : ""},
        {"aggregate", spec.aggregate == Aggregate::Mean ? "mean" : "worst"},
        {"isv_of", spec.isv_of},
        // "running": a checkpoint of a run still going (or killed); "complete"; "interrupted"
        // (SIGINT / SIGTERM); "stopped" (the wall-time budget). Every state is resumable.
        {"status", status},
        {"stop_reason", out.stop_reason},
        {"created_utc", iso8601_utc_now()},
    };
    for (const auto& [name, value] : strings) attr_string(f, name, value, "/");
    attr_scalar<std::int64_t>(f, "seed", spec.settings.seed, "/");
    attr_scalar<std::int64_t>(f, "max_evaluations", spec.settings.max_evaluations, "/");
    attr_scalar<double>(f, "penalty", spec.penalty, "/");

    const std::size_t n = spec.params.size(), S = spec.training.size(), P = spec.parts.size(),
                      C = spec.constraints.size();
    {
      Handle g = create_group(f, "params", "/params");
      std::vector<std::string> names, scales;
      std::vector<double> lo, hi, start;
      for (const auto& p : spec.params) {
        names.push_back(p.name());
        scales.push_back(scale_name(p.scale));
        lo.push_back(p.lower);
        hi.push_back(p.upper);
        start.push_back(p.start);
      }
      write_strings(g.get(), "name", names, "/params/name", false);
      write_strings(g.get(), "scale", scales, "/params/scale", false);
      write_vector(g.get(), "lower", lo, "/params/lower", false);
      write_vector(g.get(), "upper", hi, "/params/upper", false);
      write_vector(g.get(), "start", start, "/params/start", false);
      close(g, "H5Gclose /params");
    }
    {
      Handle g = create_group(f, "objective", "/objective");
      std::vector<std::string> names, cases, cons, val;
      std::vector<double> w;
      for (const auto& p : spec.parts) {
        names.push_back(p.name());
        w.push_back(p.weight);
      }
      for (const auto& c : spec.training) cases.push_back(c.name);
      for (const auto& c : spec.validation) val.push_back(c.name);
      for (const auto& c : spec.constraints) cons.push_back(c.name());
      write_strings(g.get(), "parts", names, "/objective/parts", false);
      write_vector(g.get(), "weights", w, "/objective/weights", false);
      write_strings(g.get(), "training", cases, "/objective/training", false);
      write_strings(g.get(), "validation", val, "/objective/validation", false);
      write_strings(g.get(), "constraints", cons, "/objective/constraints", false);
      matrix(g.get(), "start_raw", {S, P}, ev.start_raw(), "/objective/start_raw",
             "each part on each training case at the starting gains (the normalisation)");
      close(g, "H5Gclose /objective");
    }
    const auto& h = ev.history();
    const std::size_t N = h.size();
    {
      Handle g = create_group(f, "evaluations", "/evaluations");
      std::vector<double> z, x, obj, raw, cons, wall, res;
      std::vector<std::int8_t> st;
      std::vector<std::int32_t> phase;
      std::vector<std::string> msg;
      std::size_t R = 0;
      for (const auto& e : h) R = std::max(R, e.residuals.size());
      for (const auto& e : h) {
        z.insert(z.end(), e.z.begin(), e.z.end());
        x.insert(x.end(), e.x.begin(), e.x.end());
        obj.push_back(e.objective);
        raw.insert(raw.end(), e.raw.begin(), e.raw.end());
        cons.insert(cons.end(), e.constraints.begin(), e.constraints.end());
        st.push_back(static_cast<std::int8_t>(e.status));
        wall.push_back(e.wall);
        phase.push_back(e.phase);
        msg.push_back(e.message);
        if (R) {
          res.insert(res.end(), e.residuals.begin(), e.residuals.end());
          res.insert(res.end(), R - e.residuals.size(), NAN);
        }
      }
      matrix(g.get(), "z", {N, n}, z, "/evaluations/z", "scaled parameters in [0, 1] (what the optimiser sees)");
      matrix(g.get(), "x", {N, n}, x, "/evaluations/x", "parameter values, in the order of /params/name");
      matrix(g.get(), "objective", {N}, obj, "/evaluations/objective", "normalised weighted objective (penalty when failed)");
      matrix(g.get(), "raw", {N, S, P}, raw, "/evaluations/raw", "each part on each training case, unnormalised (NaN: failed)");
      matrix(g.get(), "constraints", {N, C}, cons, "/evaluations/constraints", "constraint values, <= 0 when met");
      matrix(g.get(), "wall", {N}, wall, "/evaluations/wall", "wall time of the evaluation [s]");
      Handle d = write_dataset(g.get(), "status", {N}, st.data(), H5Types<std::int8_t>::file(),
                               H5Types<std::int8_t>::mem(), true, "/evaluations/status");
      attr_string(d.get(), "description", "0 ok, 1 a simulation failed (penalised), 2 suspect: every simulation ran but one cannot be trusted (message; never the best)", "/evaluations/status");
      close(d, "H5Dclose /evaluations/status");
      Handle dp = write_dataset(g.get(), "phase", {N}, phase.data(), H5Types<std::int32_t>::file(),
                                H5Types<std::int32_t>::mem(), true, "/evaluations/phase");
      attr_string(dp.get(), "description", "0 main, 1 polish, k + 1: Pareto point k (/phases)", "/evaluations/phase");
      close(dp, "H5Dclose /evaluations/phase");
      write_strings(g.get(), "message", msg, "/evaluations/message", true);
      if (R) matrix(g.get(), "residuals", {N, R}, res, "/evaluations/residuals", "least-squares residuals (Ceres runs)");
      close(g, "H5Gclose /evaluations");
    }
    {
      Handle g = create_group(f, "phases", "/phases");
      std::vector<std::int32_t> id;
      std::vector<std::int64_t> count;
      std::vector<std::string> alg, term;
      std::vector<double> lambda;
      for (const auto& p : out.phases) {
        id.push_back(p.phase);
        count.push_back(static_cast<std::int64_t>(p.evaluations));
        alg.push_back(p.algorithm);
        term.push_back(p.termination);
        lambda.push_back(p.lambda.empty() ? NAN : p.lambda[0]);
      }
      write_vector(g.get(), "phase", id, "/phases/phase", false);
      write_vector(g.get(), "evaluations", count, "/phases/evaluations", false);
      write_strings(g.get(), "algorithm", alg, "/phases/algorithm", false);
      write_strings(g.get(), "termination", term, "/phases/termination", false);
      write_vector(g.get(), "lambda", lambda, "/phases/lambda", false);
      close(g, "H5Gclose /phases");
    }
    // With gates, only a final record names a best (the first candidate that passed them); a
    // Pareto sweep has none (its points minimise different weights).
    bool pareto = false;
    for (const auto& e : h) pareto = pareto || e.phase >= 2;
    const Evaluation* chosen = sum.present ? sum.best : sum.gates.empty() && spec.gates.empty() ? ev.best() : nullptr;
    if (const Evaluation* b = pareto ? nullptr : chosen) {
      Handle g = create_group(f, "best", "/best");
      attr_scalar<std::int64_t>(g.get(), "index", b - h.data(), "/best");
      attr_scalar<double>(g.get(), "objective", b->objective, "/best");
      write_vector(g.get(), "z", b->z, "/best/z", false);
      write_vector(g.get(), "x", b->x, "/best/x", false);
      close(g, "H5Gclose /best");
    }
    if (!sum.gates.empty()) {
      Handle g = create_group(f, "gates", "/gates");
      std::vector<std::int64_t> index;
      std::vector<double> obj;
      std::vector<std::int8_t> passed;
      std::vector<std::string> status, why, checks;
      for (const auto& gt : spec.gates) checks.push_back(gt.check);
      for (const auto& t : sum.gates) {
        index.push_back(static_cast<std::int64_t>(t.index));
        obj.push_back(t.objective);
        passed.push_back(t.passed ? 1 : 0);
        std::string st, wh;
        for (std::size_t k = 0; k < t.statuses.size(); ++k) {
          st += (k ? "; " : "") + checks[k] + "=" + t.statuses[k];
          wh += (k ? " | " : "") + t.explanations[k];
        }
        status.push_back(st);
        why.push_back(wh);
      }
      write_strings(g.get(), "checks", checks, "/gates/checks", false);
      write_vector(g.get(), "evaluation", index, "/gates/evaluation", false);
      write_vector(g.get(), "objective", obj, "/gates/objective", false);
      write_vector(g.get(), "passed", passed, "/gates/passed", false);
      write_strings(g.get(), "status", status, "/gates/status", false);
      write_strings(g.get(), "explanation", why, "/gates/explanation", false);
      close(g, "H5Gclose /gates");
    }
    if (sum.present) {
      Handle g = create_group(f, "summary", "/summary");
      for (const auto* set : {&sum.training, &sum.validation}) {
        const std::string name = set == &sum.training ? "training" : "validation";
        Handle s = create_group(g.get(), name.c_str(), "/summary/" + name);
        const std::size_t cs = set->cases.size();
        write_strings(s.get(), "cases", set->cases, "/summary/" + name + "/cases", false);
        matrix(s.get(), "start", {cs, P}, set->start, "/summary/" + name + "/start", "raw parts at the start");
        matrix(s.get(), "best", {cs, P}, set->best, "/summary/" + name + "/best", "raw parts at the best point");
        attr_scalar<double>(s.get(), "start_objective", set->start_objective, "/summary/" + name);
        attr_scalar<double>(s.get(), "best_objective", set->best_objective, "/summary/" + name);
        close(s, "H5Gclose /summary/" + name);
      }
      close(g, "H5Gclose /summary");
    }
    finish_file(file);
  }
};

class Reader : public ReaderBase {
 public:
  explicit Reader(const std::string& path) : ReaderBase(path, "settle tuning record") {}

  Record read() {
    return guarded([&] { return read_unguarded(); });
  }

 private:
  Record read_unguarded() {
    std::map<std::string, std::string> attrs;
    Handle file = open_file(kFormat, kFormatVersion, &attrs);
    const hid_t f = file.get();
    Record r;
    r.status = attrs["status"];
    r.stop_reason = attrs["stop_reason"];
    r.tuning_text = attrs["tuning_toml"];
    r.tuning_path = attrs["tuning_path"];
    const auto names = read_strings(f, "params/name", "/params/name");
    const std::size_t n = names.size();
    auto mat = [&](const char* name, std::size_t per_row, std::size_t* rows) {
      std::vector<hsize_t> dims;
      const std::string where = std::string("/") + name;
      Handle d = open_dataset(f, name, where, &dims);
      auto v = read_all<double>(d.get(), dims, where);
      if (dims.empty()) fail(where + " is a scalar");
      *rows = static_cast<std::size_t>(dims[0]);
      if (v.size() != *rows * per_row) fail(fmt::format("{} has {} values, expected {} x {}", where, v.size(), *rows, per_row));
      close(d, "H5Dclose " + where);
      return v;
    };
    std::size_t N = 0, rows = 0;
    const auto obj = read_vector<double>(f, "evaluations/objective", "/evaluations/objective");
    N = obj.size();
    const auto z = mat("evaluations/z", n, &rows);
    if (rows != N) fail("/evaluations/z and /evaluations/objective differ in length");
    const auto x = mat("evaluations/x", n, &rows);
    const auto wall = read_vector<double>(f, "evaluations/wall", "/evaluations/wall");
    const auto st = read_vector<std::int8_t>(f, "evaluations/status", "/evaluations/status");
    const auto ph = read_vector<std::int32_t>(f, "evaluations/phase", "/evaluations/phase");
    const auto msg = read_strings(f, "evaluations/message", "/evaluations/message");
    std::vector<hsize_t> dims;
    Handle dr = open_dataset(f, "evaluations/raw", "/evaluations/raw", &dims);
    const auto raw = read_all<double>(dr.get(), dims, "/evaluations/raw");
    close(dr, "H5Dclose /evaluations/raw");
    const std::size_t SP = dims.size() == 3 ? static_cast<std::size_t>(dims[1] * dims[2]) : 0;
    const std::vector<hsize_t> dims_raw = dims;
    Handle dc = open_dataset(f, "evaluations/constraints", "/evaluations/constraints", &dims);
    const auto cons = read_all<double>(dc.get(), dims, "/evaluations/constraints");
    close(dc, "H5Dclose /evaluations/constraints");
    const std::size_t C = dims.size() == 2 ? static_cast<std::size_t>(dims[1]) : 0;
    std::vector<double> res;
    std::size_t R = 0;
    const htri_t has_res = H5Lexists(f, "evaluations/residuals", H5P_DEFAULT);
    if (has_res < 0) fail_call("H5Lexists /evaluations/residuals");
    if (has_res > 0) {
      Handle d = open_dataset(f, "evaluations/residuals", "/evaluations/residuals", &dims);
      res = read_all<double>(d.get(), dims, "/evaluations/residuals");
      close(d, "H5Dclose /evaluations/residuals");
      R = dims.size() == 2 ? static_cast<std::size_t>(dims[1]) : 0;
    }
    if (x.size() != N * n || wall.size() != N || st.size() != N || ph.size() != N || msg.size() != N ||
        raw.size() != N * SP || cons.size() != N * C || res.size() != N * R)
      fail("the /evaluations datasets differ in length");
    for (std::size_t i = 0; i < N; ++i) {
      Evaluation e;
      e.z.assign(z.begin() + static_cast<long>(i * n), z.begin() + static_cast<long>((i + 1) * n));
      e.x.assign(x.begin() + static_cast<long>(i * n), x.begin() + static_cast<long>((i + 1) * n));
      e.objective = obj[i];
      e.raw.assign(raw.begin() + static_cast<long>(i * SP), raw.begin() + static_cast<long>((i + 1) * SP));
      e.constraints.assign(cons.begin() + static_cast<long>(i * C), cons.begin() + static_cast<long>((i + 1) * C));
      for (std::size_t k = 0; k < R; ++k)
        if (!std::isnan(res[i * R + k])) e.residuals.push_back(res[i * R + k]);
      e.status = st[i] == 0 ? EvalStatus::Ok : (st[i] == 2 ? EvalStatus::Suspect : EvalStatus::Failed);
      e.message = msg[i];
      e.wall = wall[i];
      e.phase = ph[i];
      r.evaluations.push_back(std::move(e));
    }
    // (cases, parts): the rows of /evaluations/raw's second and third dimensions.
    std::size_t cases = 0;
    const std::size_t P = SP && dims_raw.size() == 3 ? static_cast<std::size_t>(dims_raw[2]) : 0;
    r.start_raw = mat("objective/start_raw", P, &cases);
    if (P && cases != static_cast<std::size_t>(dims_raw[1]))
      fail(fmt::format("/objective/start_raw has {} cases, /evaluations/raw {}", cases, dims_raw[1]));
    close(file, "H5Fclose");
    return r;
  }
};

}  // namespace

void write_record(const std::string& path, const Spec& spec, const Evaluator& ev, const RunOutcome& outcome,
                  const std::string& status, const Summary& summary) {
  write_published(path, [&](const std::string& tmp) { Writer(path).write(tmp, spec, ev, outcome, status, summary); });
}

Record read_record(const std::string& path) { return Reader(path).read(); }

std::vector<std::string> plot_record(const std::string& path, const std::string& prefix, std::string* error) {
  std::string log;
  const int rc = data::run_capture({data::python3(), data::tool_script("SETTLE_TUNE_PLOT_SCRIPT", "plot_tune.py"), path, prefix}, &log);
  error->clear();
  if (rc != 0) {
    *error = data::last_line(log);
    if (error->empty()) *error = fmt::format("plot_tune.py exited with {}", rc);
  }
  return data::written_figures(log);
}

}  // namespace settle::tuning
