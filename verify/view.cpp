#include "verify/view.hpp"

#include <cmath>

namespace settle::verify {

View make_view(const data::RunResult& r) {
  View v;
  v.t = &r.trajectory.t;
  v.kind = &r.trajectory.kind;
  for (const auto& c : r.trajectory.states) v.channels[c.name] = &c;
  for (const auto& c : r.trajectory.signals) v.channels[c.name] = &c;
  v.events = &r.events;
  v.metrics = &r.metrics;
  v.status = solver::to_string(r.summary.status);
  v.complete = r.summary.ok();
  v.t0 = r.scenario.solver.t0;
  v.t_end = r.summary.t_end;
  return v;
}

View make_view(const data::LoadedRun& r) {
  View v;
  v.t = &r.t;
  v.kind = &r.kind;
  for (const auto& [name, c] : r.states) v.channels[name] = &c;
  for (const auto& [name, c] : r.signals) v.channels[name] = &c;
  v.events = &r.events;
  v.metrics = &r.metrics;
  const auto st = r.attributes.find("status");
  v.status = st == r.attributes.end() ? "unknown" : st->second;
  const auto co = r.attributes.find("complete");
  v.complete = co != r.attributes.end() && co->second == "true";
  v.t0 = r.t.empty() ? 0.0 : r.t.front();
  v.t_end = r.t.empty() ? 0.0 : r.t.back();
  return v;
}

std::vector<std::pair<std::size_t, std::size_t>> common_rows(const View& a, const View& b) {
  // Both runs put their uniform rows at t0 + k dt, computed the same way: merge on time.
  std::vector<std::pair<std::size_t, std::size_t>> out;
  auto uniform = [](const View& v, std::size_t k) {
    const int kd = (*v.kind)[k];
    return kd == 0 || kd == 3 || kd == 4;
  };
  std::size_t j = 0;
  for (std::size_t i = 0; i < a.rows(); ++i) {
    if (!uniform(a, i)) continue;
    const double ti = (*a.t)[i];
    while (j < b.rows() && ((*b.t)[j] < ti - 1e-12 * std::max(1.0, std::abs(ti)) || !uniform(b, j))) ++j;
    if (j == b.rows()) break;
    if (std::abs((*b.t)[j] - ti) <= 1e-12 * std::max(1.0, std::abs(ti))) out.emplace_back(i, j);
  }
  return out;
}

std::optional<double> settled_after(const View& v, const std::string& kind, int component,
                                    bool inside_at_start) {
  bool inside = inside_at_start;
  double since = v.t0;
  for (const auto& e : *v.events) {
    if (e.kind != kind || e.component != component) continue;
    inside = e.direction < 0;  // |x| - level fell through 0: entered the band
    since = e.t;
  }
  if (!inside) return std::nullopt;
  return since;
}

double settling_time(const View& v, const std::string& channel, const std::string& level_kind, double band) {
  const data::Channel* c = v.get(channel);
  if (!c || v.rows() == 0) return INFINITY;
  const int n = c->width();
  double worst = v.t0;
  for (int i = 0; i < n; ++i) {
    if (!level_kind.empty()) {
      const auto t = settled_after(v, level_kind, i, std::abs(View::at(*c, 0, i)) <= band);
      if (!t) return INFINITY;
      worst = std::max(worst, *t);
      continue;
    }
    for (std::size_t k = v.rows(); k-- > 0;)
      if (std::abs(View::at(*c, k, i)) > band) {
        if (k + 1 == v.rows()) return INFINITY;
        worst = std::max(worst, (*v.t)[k + 1]);
        break;
      }
  }
  return worst;
}

double peak_abs_after(const View& v, const std::string& channel, double after) {
  const data::Channel* c = v.get(channel);
  if (!c) return NAN;
  double peak = 0;
  for (std::size_t k = 0; k < v.rows(); ++k)
    if ((*v.t)[k] >= after)
      for (int i = 0; i < c->width(); ++i) {
        const double a = std::abs(View::at(*c, k, i));
        if (!(a <= peak)) peak = a;  // a NaN is the peak: it must not make a claim hold
      }
  return peak;
}

std::vector<std::pair<double, double>> saturation_intervals(const View& v, int joint, double tau_max) {
  std::vector<std::pair<double, double>> out;
  const data::Channel* tc = v.get("tau_c");
  if (!tc || v.rows() == 0) return out;
  const double c0 = View::at(*tc, 0, joint);
  bool upper = c0 > tau_max, lower = c0 < -tau_max;
  double start = v.t0;
  for (const auto& e : *v.events) {
    if (e.component != joint) continue;
    const bool was = upper || lower;
    if (e.kind == "sat_upper") upper = e.direction > 0;
    else if (e.kind == "sat_lower") lower = e.direction < 0;
    else continue;
    const bool now = upper || lower;
    if (now && !was) start = e.t;
    if (!now && was) out.emplace_back(start, e.t);
  }
  if (upper || lower) out.emplace_back(start, v.t_end);
  return out;
}

SaturationDepth deepest_saturation(const View& v, int joint, double tau_max) {
  SaturationDepth d{0.0, v.t0};
  const data::Channel* tc = v.get("tau_c");
  if (!tc) return d;
  for (std::size_t k = 0; k < v.rows(); ++k) {
    const double x = std::abs(View::at(*tc, k, joint)) - tau_max;
    if (x > d.depth) d = {x, (*v.t)[k]};
  }
  return d;
}

}  // namespace settle::verify
