// settle/python: the Python module `settle` (pybind11). It calls the same library as the
// command line, without files in between:
//
//   settle.load_scenario(path, set=None, plugins=None) -> dict
//   settle.simulate(path, set=None, mode=None, method=None, rtol=None, atol=None,
//                   t_final=None, output_rate=None, plugins=None) -> dict of numpy arrays
//   settle.verify(path, set=None, tolerances=None, plugins=None) -> the report as a dict
//   settle.controllers() -> the registry's declarations
//
// `set` is a dict {dotted.key: value} (Python values become TOML) or a list of "key=value"
// strings, as --set. Bad input raises settle.InputError with the command line's one-line
// message. The GIL is released while the integrator runs.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <fmt/core.h>

#include <cmath>
#include <string>
#include <vector>

#include "data/plugins.hpp"
#include "data/run.hpp"
#include "data/scenario.hpp"
#include "models/registry.hpp"
#include "verify/verify.hpp"

namespace py = pybind11;
using namespace settle;

namespace {

// A Python value as TOML (the value side of --set).
std::string toml_value(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return std::to_string(v.cast<long long>());
  if (py::isinstance<py::float_>(v)) {
    const double x = v.cast<double>();
    if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
    std::string s = fmt::format("{:.17g}", x);
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";
    return s;
  }
  if (py::isinstance<py::str>(v)) {
    std::string out = "\"";
    for (char c : v.cast<std::string>()) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }
  if (py::isinstance<py::sequence>(v)) {
    std::string out = "[";
    bool first = true;
    for (const auto& e : v.cast<py::sequence>()) {
      out += (first ? "" : ", ") + toml_value(e, key);
      first = false;
    }
    return out + "]";
  }
  // numpy scalars and arrays
  if (py::hasattr(v, "tolist")) return toml_value(v.attr("tolist")(), key);
  throw data::InputError(fmt::format("set {}: expected a bool, int, float, str or a sequence of them (got {})", key,
                                     py::str(py::type::of(v)).cast<std::string>()));
}

std::vector<std::string> overrides(const py::object& set) {
  std::vector<std::string> ov;
  if (set.is_none()) return ov;
  if (py::isinstance<py::dict>(set)) {
    for (const auto& [k, v] : set.cast<py::dict>()) {
      const std::string key = py::str(k).cast<std::string>();
      ov.push_back(key + "=" + toml_value(v, key));
    }
    return ov;
  }
  for (const auto& e : set.cast<py::sequence>()) ov.push_back(py::str(e).cast<std::string>());
  return ov;
}

// Plugins named here are the caller's consent (as --plugin), with SETTLE_PLUGIN_PATH's.
void consent(const std::vector<std::string>& plugins) {
  data::PluginConsent c = data::plugin_consent(plugins, true);
  c.how = "plugins=[\"{}\"]";
  data::set_plugin_consent(std::move(c));
}

py::dict scenario_dict(const data::Scenario& sc) {
  py::dict d;
  d["name"] = sc.name;
  d["description"] = sc.description;
  d["model"] = sc.model_name();
  d["controller"] = sc.controller_name();
  d["joints"] = sc.model == data::Model::Arm ? sc.plant.joints : 1;
  d["source_path"] = sc.source_path;
  d["resolved_toml"] = sc.resolved_toml;
  return d;
}

py::array_t<double> channel_array(const data::Channel& c, std::size_t n) {
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(n), c.rows};
  if (c.cols > 1) shape.push_back(c.cols);
  py::array_t<double> a(shape);
  std::copy(c.data.begin(), c.data.end(), a.mutable_data());
  return a;
}

py::dict run_dict(const data::RunResult& r) {
  py::dict d;
  const auto& tr = r.trajectory;
  py::array_t<double> t(static_cast<py::ssize_t>(tr.t.size()));
  std::copy(tr.t.begin(), tr.t.end(), t.mutable_data());
  py::array_t<std::int8_t> kind(static_cast<py::ssize_t>(tr.kind.size()));
  std::copy(tr.kind.begin(), tr.kind.end(), kind.mutable_data());
  d["t"] = t;
  d["row_kind"] = kind;
  py::dict states, signals, units;
  for (const auto& c : tr.states) {
    states[py::str(c.name)] = channel_array(c, tr.t.size());
    units[py::str(c.name)] = c.unit;
  }
  for (const auto& c : tr.signals) {
    signals[py::str(c.name)] = channel_array(c, tr.t.size());
    units[py::str(c.name)] = c.unit;
  }
  d["states"] = states;
  d["signals"] = signals;
  d["units"] = units;
  py::list events;
  for (const auto& e : r.events) {
    py::dict ev;
    ev["t"] = e.t;
    ev["kind"] = e.kind;
    ev["component"] = e.component;
    ev["direction"] = e.direction;
    ev["located"] = e.located;
    events.append(ev);
  }
  d["events"] = events;
  py::dict m;
  m["iae"] = r.metrics.iae;
  m["itae"] = r.metrics.itae;
  m["isv_tau_m"] = r.metrics.isv_m;
  m["isv_tau_c"] = r.metrics.isv_c;
  m["peak_tau_c"] = r.metrics.peak_tau_c;
  m["saturated_fraction"] = r.metrics.saturated_fraction;
  d["metrics"] = m;
  const auto& s = r.summary;
  py::dict st;
  st["status"] = solver::to_string(s.status);
  st["ok"] = s.ok();
  st["trusted"] = s.trusted();
  st["message"] = s.message;
  st["t_end"] = s.t_end;
  st["suspicions"] = s.suspicion_report();
  st["steps"] = s.stats.steps;
  st["rhs_evals"] = s.stats.rhs_evals;
  st["root_evals"] = s.stats.root_evals;
  st["restarts"] = s.stats.reinits;
  st["events_by_kind"] = s.stats.events_by_kind;
  st["wall_seconds"] = r.wall_seconds;
  d["summary"] = st;
  d["scenario"] = scenario_dict(r.scenario);
  return d;
}

data::Scenario load(const std::string& path, const py::object& set, const std::vector<std::string>& plugins,
                    std::vector<std::string> extra = {}) {
  consent(plugins);
  std::vector<std::string> ov = overrides(set);
  ov.insert(ov.end(), extra.begin(), extra.end());
  return data::load_scenario(path, ov);
}

}  // namespace

PYBIND11_MODULE(settle, m) {
  m.doc() = "settle: high-accuracy verification of finite-time sliding-mode controllers (docs/python.md)";
  m.attr("__version__") = data::kVersion;
  py::register_exception<data::InputError>(m, "InputError", PyExc_ValueError);

  m.def("load_scenario",
        [](const std::string& path, const py::object& set, const std::vector<std::string>& plugins) {
          return scenario_dict(load(path, set, plugins));
        },
        py::arg("scenario"), py::arg("set") = py::none(), py::arg("plugins") = std::vector<std::string>{},
        "Load and validate a scenario (as settle simulate does); returns its name, model, controller and resolved TOML.");

  m.def("simulate",
        [](const std::string& path, const py::object& set, const std::optional<std::string>& mode,
           const std::optional<std::string>& method, std::optional<double> rtol, std::optional<double> atol,
           std::optional<double> t_final, std::optional<double> output_rate, const std::vector<std::string>& plugins) {
          std::vector<std::string> extra;
          if (mode) extra.push_back(fmt::format("solver.mode=\"{}\"", *mode));
          if (rtol) extra.push_back(fmt::format("solver.rtol={:.17g}", *rtol));
          if (atol) extra.push_back(fmt::format("solver.atol={:.17g}", *atol));
          if (t_final) extra.push_back(fmt::format("solver.t_final={:.17g}", *t_final));
          if (output_rate) extra.push_back(fmt::format("solver.output_rate={:.17g}", *output_rate));
          data::Scenario sc = load(path, set, plugins, extra);
          if (method) {
            // As --method: the integrator the run uses (the holds' in sampled-data mode).
            extra.push_back(fmt::format("solver.{}=\"{}\"", sc.solver.mode == solver::Mode::Sampled ? "hold_method" : "method", *method));
            sc = load(path, set, plugins, extra);
          }
          data::RunResult r;
          {
            py::gil_scoped_release release;
            r = data::simulate(sc);
          }
          return run_dict(r);
        },
        py::arg("scenario"), py::arg("set") = py::none(), py::arg("mode") = py::none(), py::arg("method") = py::none(),
        py::arg("rtol") = py::none(), py::arg("atol") = py::none(), py::arg("t_final") = py::none(),
        py::arg("output_rate") = py::none(), py::arg("plugins") = std::vector<std::string>{},
        "Simulate a scenario; returns time, states and signals (numpy arrays), events, metrics and the summary.");

  m.def("verify",
        [](const std::string& path, const py::object& set, const py::object& tolerances,
           const std::vector<std::string>& plugins) {
          consent(plugins);
          verify::Tolerances tol;
          for (const auto& kv : overrides(tolerances)) tol.set(kv);
          const verify::Input in = verify::load_input(path, overrides(set));
          std::string text;
          {
            py::gil_scoped_release release;
            const verify::Report rep = verify::verify(in, tol);
            text = verify::to_json(rep, {}).dump();
          }
          return py::module_::import("json").attr("loads")(text);
        },
        py::arg("input"), py::arg("set") = py::none(), py::arg("tolerances") = py::none(),
        py::arg("plugins") = std::vector<std::string>{},
        "Verify a scenario or a run file (as settle verify, without writing files); returns the report as a dict.");

  m.def("controllers",
        [] {
          py::list out;
          for (const auto& c : models::builtin_controllers()) {
            py::dict d;
            d["name"] = c.name;
            d["doc"] = c.doc;
            d["source"] = c.source;
            d["tunable"] = c.tunable_keys();
            py::list params;
            for (const auto& p : c.params) {
              py::dict q;
              q["key"] = p.key;
              q["type"] = p.type_name();
              q["default"] = p.default_text();
              q["range"] = p.range_doc();
              q["unit"] = p.unit;
              q["doc"] = p.doc;
              params.append(q);
            }
            d["params"] = params;
            out.append(d);
          }
          return out;
        },
        "The built-in controllers' declarations (the registry).");
}
