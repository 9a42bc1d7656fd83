// settle/verify: one read-only view of a run, whether simulated now or read from a file.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "data/run.hpp"

namespace settle::verify {

struct View {
  const std::vector<double>* t = nullptr;
  const std::vector<std::int8_t>* kind = nullptr;
  std::map<std::string, const data::Channel*> channels;
  const std::vector<data::EventRow>* events = nullptr;
  const data::Metrics* metrics = nullptr;
  std::string status;        // solver::to_string(Status)
  bool complete = false;     // ran to t_final (or its terminal root)
  double t0 = 0.0, t_end = 0.0;

  std::size_t rows() const { return t->size(); }
  const data::Channel* get(const std::string& name) const {
    const auto it = channels.find(name);
    return it == channels.end() ? nullptr : it->second;
  }
  static double at(const data::Channel& c, std::size_t row, int comp = 0) {
    return c.data[row * static_cast<std::size_t>(c.width()) + static_cast<std::size_t>(comp)];
  }
};

View make_view(const data::RunResult& r);
View make_view(const data::LoadedRun& r);

// Rows of two runs at the same uniform output time (kind 0, 3, 4), as index pairs.
std::vector<std::pair<std::size_t, std::size_t>> common_rows(const View& a, const View& b);

// The time after which |signal_component| stays at or below its level, from the located
// threshold events of kind `kind` ("threshold_e1", ...): the last entry into the band when
// the run ends inside it, t0 when it never left, nothing when it ends outside.
std::optional<double> settled_after(const View& v, const std::string& kind, int component,
                                    bool inside_at_start);

// The latest settling time of every component of `channel` into |x| <= band: from the located
// level events of kind `level_kind` ("threshold_e1", ...) when it is given, else from the
// recorded rows (the first row after the last one outside the band). +inf when a component
// ends outside the band (or the channel is missing), t0 when none ever leaves it.
double settling_time(const View& v, const std::string& channel, const std::string& level_kind, double band);

// max |x| over every component of `channel` and every recorded row (uniform, event and end
// points) at t >= after; 0 when there is none, NaN when the channel is missing.
double peak_abs_after(const View& v, const std::string& channel, double after);

// Intervals [a, b) during which joint i saturates, from the located saturation events and the
// commanded torque at t0.
std::vector<std::pair<double, double>> saturation_intervals(const View& v, int joint, double tau_max);

// The deepest saturation of joint i, max(|tau_c,i| - tau_max, 0) over the recorded rows, and
// the first row time where it occurs (0 and t = t0 when it never saturates).
struct SaturationDepth {
  double depth = 0.0, t = 0.0;
};
SaturationDepth deepest_saturation(const View& v, int joint, double tau_max);

}  // namespace settle::verify
