// settle/verify: the reproduction of the paper's Sections 4 and 5 as a library (settle
// reproduce is its command line, app/reproduce_cmd.cpp): the experiments, what each verified
// run gave (Outcome, from verify's Report), the tables, the verdicts per paper figure, and the
// index page. Pure functions of typed data: no process, no file but the scenarios it reads
// annotations from.
#include "verify/reproduce.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include <unistd.h>

#include "data/process.hpp"
#include "data/run.hpp"
#include "models/approach_law.hpp"
#include "models/registry.hpp"
#include "solver/hybrid.hpp"

namespace settle::reproduce {

namespace fs = std::filesystem;
using nlohmann::json;
namespace fs = std::filesystem;
using nlohmann::json;


const std::vector<std::string>& laws() {
  static const std::vector<std::string> l = settle::models::reaching_law_family().names();
  return l;
}
const char* kModes[] = {"continuous", "sampled", "rk4"};


std::vector<Experiment> experiments(bool quick) {
  std::vector<Experiment> out;
  for (const char* fig : {"fig3", "fig4"}) {
    for (const std::string& law : laws()) {
      out.push_back({fmt::format("approach/{}/{}", fig, law), fig, law,
                     fmt::format("approach_{}.toml", fig),
                     {fmt::format("approach.law=\"{}\"", law)}, "continuous"});
    }
  }
  struct Arm { const char* group; const char* label; const char* file; const char* kind; };
  const Arm arms[] = {
      {"case1", "cffop_fnitsmc", "paper_case1.toml", nullptr},
      {"case1", "afnitsmc", "paper_case1.toml", "afnitsmc"},
      {"case1", "anftsmc", "paper_case1.toml", "anftsmc"},
      {"case2", "cffop_fnitsmc_nn_aso", "paper_case2_aso.toml", nullptr},
      {"case2", "cffop_fnitsmc_nn", "paper_case2_no_aso.toml", nullptr},
  };
  for (const auto& a : arms) {
    for (const char* mode : kModes) {
      Experiment e{fmt::format("{}/{}/{}", a.group, a.label, mode), a.group, a.label, a.file, {}, mode};
      if (a.kind) e.overrides.push_back(fmt::format("controller.kind=\"{}\"", a.kind));
      e.overrides.push_back(fmt::format("solver.mode=\"{}\"", mode));
      if (std::string(mode) != "continuous") e.overrides.push_back("solver.step=0.001");
      if (quick) e.overrides.push_back("solver.t_final=2.0");
      out.push_back(std::move(e));
    }
  }
  return out;
}

constexpr double kConvLevel = 1e-2;

double sum(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? kNaN : s;
}

void extract(const verify::Report& r, Outcome& o) {
  o.status = solver::to_string(r.located.summary.status);
  o.wall = r.located.wall_seconds;
  for (const auto& c : r.checks) {
    o.checks[c.id] = verify::to_string(c.status);
    o.check_json[c.id] = {{"status", verify::to_string(c.status)}, {"measured", c.measured.text},
                          {"bound", c.bound.text}, {"evidence", c.evidence}};
  }
  o.pass = r.count(verify::Status::Pass);
  o.fail = r.count(verify::Status::Fail);
  o.warn = r.count(verify::Status::Warn);
  o.na = r.count(verify::Status::NA);
  const auto& m = r.located.metrics;
  o.iae = m.iae;
  o.itae = m.itae;
  o.isv_m = m.isv_m;
  o.isv_c = m.isv_c;
  const auto& tr = r.located.trajectory;
  if (r.located.scenario.model == data::Model::ApproachLaw) {
    for (const auto& ev : r.located.events)
      if ((ev.kind == "sign_slide" || ev.kind == "sta_hold") && std::isnan(o.t_reach)) o.t_reach = ev.t;
    o.t_exact = models::approach_reaching_time(r.located.scenario.approach);
    if (r.located.scenario.approach.disturbance != models::ApproachDisturbance::None) o.t_exact = kNaN;
    if (const auto* s = tr.find("s")) {
      const double tf = r.located.summary.t_end, t0 = r.located.scenario.solver.t0;
      double band = 0.0;
      for (std::size_t k = 0; k < tr.size(); ++k) {
        const double v = std::abs(s->data[k]);
        if (std::isnan(o.t_conv) && v <= kConvLevel) o.t_conv = tr.t[k];
        if (tr.t[k] >= t0 + 0.5 * (tf - t0)) band = std::max(band, v);
      }
      o.s_band = band;
    }
    return;
  }
  // Settling and chattering, from verify's typed findings.
  const auto& f = r.findings;
  auto latest = [](const std::vector<double>& v) {
    double w = -1;
    for (double t : v) w = std::max(w, t);
    return w >= 0 ? w : kNaN;
  };
  o.settle_e1 = latest(f.settled_e1);
  o.settle_s = latest(f.settled_s);
  for (double h : f.hf_fraction)
    if (std::isfinite(h)) o.hf = std::isnan(o.hf) ? h : std::max(o.hf, h);
  if (const auto* e1 = tr.find("e1")) {
    const int n = e1->rows * e1->cols;
    double over = 0.0;  // no zero crossing: no overshoot
    for (int j = 0; j < n; ++j) {
      bool crossed = false;
      for (std::size_t k = 1; k < tr.size(); ++k) {
        const double a = e1->data[n * (k - 1) + j], b = e1->data[n * k + j];
        if (!crossed && a * b <= 0 && a != b) crossed = true;
        if (crossed) over = std::max(over, std::abs(b));
      }
    }
    o.overshoot = over;
  }
}

// ---------------------------------------------------------------------------------------
// The scenario files' own annotations: `key = value  # comment` under [section] headers.
struct Annotated {
  std::string key, value, comment;
};

std::vector<Annotated> scan_annotations(const std::string& path) {
  std::vector<Annotated> out;
  std::ifstream in(path);
  std::string line, section;
  auto trim = [](std::string s) {
    const auto a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t\r");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t[0] == '[') {
      const auto a = t.find_first_not_of('['), b = t.find(']');
      section = b == std::string::npos ? "" : t.substr(a, b - a);
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string::npos) continue;
    // The comment starts at the first # outside a string.
    std::size_t hash = std::string::npos;
    bool in_str = false;
    for (std::size_t i = eq; i < t.size(); ++i) {
      if (t[i] == '"') in_str = !in_str;
      if (t[i] == '#' && !in_str) { hash = i; break; }
    }
    const std::string key = trim(t.substr(0, eq));
    const std::string value = trim(t.substr(eq + 1, hash == std::string::npos ? std::string::npos : hash - eq - 1));
    const std::string comment = hash == std::string::npos ? "" : trim(t.substr(hash + 1));
    out.push_back({section.empty() ? key : section + "." + key, value, comment});
  }
  return out;
}

bool contains_assumed(const std::string& s) {
  std::string l = s;
  for (auto& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return l.find("assumed") != std::string::npos;
}

// The gain keys each controller reads: its declaration's tunable keys.
std::vector<std::string> gain_keys(const std::string& label) {
  const settle::models::ControllerInfo* c = settle::models::find_builtin_controller(label);
  return c ? c->tunable_keys() : std::vector<std::string>{};
}

// ---------------------------------------------------------------------------------------
// Formatting.
std::string esc(const std::string& s) { return verify::html_escape(s); }
std::string g6(double v) {
  if (std::isnan(v)) return "–";
  if (std::isinf(v)) return "never";
  return fmt::format("{:.6g}", v);
}
std::string secs(double v) { return std::isnan(v) || std::isinf(v) ? g6(v) : g6(v) + " s"; }

// A run that compares: it ran and its primary simulation reached t_f (a run that stopped
// early covers a shorter horizon and is ranked against none).
bool complete(const Outcome& o) { return o.ran() && (o.status == "ok" || o.status == "terminated"); }

const Outcome* find(const std::vector<Outcome>& all, const std::string& group, const std::string& label,
                    const std::string& mode) {
  for (const auto& o : all)
    if (o.e.group == group && o.e.label == label && o.e.mode == mode) return complete(o) ? &o : nullptr;
  return nullptr;
}

// ---------------------------------------------------------------------------------------
// Tables of the indices (Figures 9 and 16): one row per controller and mode.

Table index_table(const std::vector<Outcome>& all, const std::string& group, const std::string& title) {
  Table t{group + "_indices", title, {"controller", "mode", "IAE[1]", "IAE[2]", "ITAE[1]", "ITAE[2]", "ISV_tau_m[1]",
                                       "ISV_tau_m[2]", "ISV_tau_c[1]", "ISV_tau_c[2]", "settling_e1_s", "checks"}, {}};
  for (const auto& o : all) {
    if (o.e.group != group) continue;
    std::vector<std::string> r = {o.e.label, o.e.mode};
    if (!o.ran()) {
      for (std::size_t i = 2; i + 1 < t.header.size(); ++i) r.push_back("");
      r.push_back("did not run");
    } else {
      for (const auto* v : {&o.iae, &o.itae, &o.isv_m, &o.isv_c})
        for (std::size_t j = 0; j < 2; ++j) r.push_back(j < v->size() ? fmt::format("{:.9g}", (*v)[j]) : "");
      r.push_back(std::isinf(o.settle_e1) ? "never" : std::isnan(o.settle_e1) ? "" : fmt::format("{:.9g}", o.settle_e1));
      r.push_back(fmt::format("{} pass, {} fail, {} warn, {} n/a", o.pass, o.fail, o.warn, o.na));
    }
    t.rows.push_back(std::move(r));
  }
  return t;
}

Table approach_table(const std::vector<Outcome>& all) {
  Table t{"approach_laws", "Approach laws (Figures 3 and 4): reaching and steady state",
          {"figure", "law", "t_reach_s", "t_exact_s", "rel_error", "t_conv_s", "max_abs_s_second_half", "IAE_s", "checks"}, {}};
  for (const auto& o : all) {
    if (o.e.group != "fig3" && o.e.group != "fig4") continue;
    if (!o.ran()) {
      t.rows.push_back({o.e.group, o.e.label, "", "", "", "", "", "", "did not run"});
      continue;
    }
    const double rel = std::abs(o.t_reach - o.t_exact) / o.t_exact;
    auto num = [](double v) { return std::isnan(v) ? std::string() : fmt::format("{:.9g}", v); };
    t.rows.push_back({o.e.group, o.e.label, num(o.t_reach), num(o.t_exact), num(rel), num(o.t_conv), num(o.s_band),
                      o.iae.empty() ? "" : num(o.iae[0]), fmt::format("{} pass, {} fail, {} warn, {} n/a", o.pass, o.fail, o.warn, o.na)});
  }
  return t;
}

std::string to_csv(const Table& t) {
  std::string s;
  auto row = [&](const std::vector<std::string>& r) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      const bool q = r[i].find_first_of(",\"") != std::string::npos;
      std::string c = r[i];
      if (q) {
        std::string e;
        for (char ch : c) e += ch == '"' ? std::string("\"\"") : std::string(1, ch);
        c = "\"" + e + "\"";
      }
      s += (i ? "," : "") + c;
    }
    s += "\n";
  };
  row(t.header);
  for (const auto& r : t.rows) row(r);
  return s;
}

std::string to_markdown(const Table& t) {
  std::string s = "# " + t.title + "\n\n|";
  for (const auto& h : t.header) s += " " + h + " |";
  s += "\n|";
  for (std::size_t i = 0; i < t.header.size(); ++i) s += "---|";
  s += "\n";
  for (const auto& r : t.rows) {
    s += "|";
    for (const auto& c : r) s += " " + (c.empty() ? std::string("–") : c) + " |";
    s += "\n";
  }
  return s;
}

std::string to_html(const Table& t) {
  std::string s = "<table><tr>";
  for (const auto& h : t.header) s += "<th>" + esc(h) + "</th>";
  s += "</tr>\n";
  for (const auto& r : t.rows) {
    s += "<tr>";
    for (const auto& c : r) s += "<td>" + esc(c.empty() ? "–" : c) + "</td>";
    s += "</tr>\n";
  }
  return s + "</table>\n";
}

// ---------------------------------------------------------------------------------------

std::string rate(int held, int of) {
  if (of == 0) return "not checked";
  return held == of ? "supported" : held == 0 ? "not supported" : "partly supported";
}

// Ranks `label` among the outcomes by a value (smaller is better). place 1 only when it is
// strictly better than every other value (a tie counts against it); place 0 when the label
// has no value (missing run or NaN): the sub-claim is not checked. Others without a value
// are listed but not ranked.
struct Rank {
  int place = 0, of = 0;
  std::string list;  // "a 1.2, b 3.4"
};
Rank rank(const std::vector<std::pair<std::string, double>>& v, const std::string& label) {
  Rank r;
  double mine = kNaN;
  bool have = false;
  for (const auto& [l, x] : v)
    if (l == label) { mine = x; have = true; }
  for (const auto& [l, x] : v) r.list += (r.list.empty() ? "" : ", ") + l + " " + g6(x);
  if (!have || std::isnan(mine)) return r;
  r.place = 1;
  for (const auto& [l, x] : v) {
    if (l == label || std::isnan(x)) continue;
    ++r.of;
    if (x <= mine) ++r.place;
  }
  ++r.of;
  if (r.of < 2) r.place = 0;  // nothing to compare with
  return r;
}

// A sub-claim "label is best": 1 held, 0 not, -1 not checked.
int best(const Rank& r) { return r.place == 0 ? -1 : r.place == 1 ? 1 : 0; }
std::string place_text(const Rank& r, const std::string& who) {
  return r.place == 0 ? who + " is not ranked (no value)" : fmt::format("{} is {} of {}", who, r.place, r.of);
}
// Several sub-claims (1 held, 0 not, -1 not checked): rated on those that were checked.
std::string rate_parts(const std::vector<int>& parts) {
  int held = 0, of = 0;
  for (int p : parts)
    if (p >= 0) { ++of; held += p; }
  return rate(held, of);
}

std::vector<Verdict> verdicts(const std::vector<Outcome>& all, bool quick) {
  std::vector<Verdict> out;
  auto law_values = [&](const char* fig, double Outcome::*field) {
    std::vector<std::pair<std::string, double>> v;
    for (const std::string& law : laws())
      if (const auto* o = find(all, fig, law)) v.emplace_back(law, o->*field);
    return v;
  };
  {
    Verdict d{"Figure 3", "fig3", "Approach laws, Δ = 0: s(t) of CFFOP (eq 44) and the five standard laws",
              "CFFOP (eq 44) is superior to the other approach laws in convergence rate.", "", {}};
    const auto v = law_values("fig3", &Outcome::t_reach);
    const Rank r = rank(v, "cffop");
    d.verdict = rate_parts({best(r)});
    d.evidence.push_back(fmt::format("Time to reach s = 0 (located sign_slide / sta_hold event): {}; {}.", r.list, place_text(r, "CFFOP")));
    if (const auto* o = find(all, "fig3", "cffop"))
      d.evidence.push_back(fmt::format("approach.theorem2 on the CFFOP run: {} (exact quadrature {}).", o->check("approach.theorem2"), secs(o->t_exact)));
    out.push_back(d);
  }
  {
    Verdict d{"Figure 4", "fig4", "Approach laws under Δ = 5 sin t + 0.5 sin 200πt with |u| ≤ 30",
              "CFFOP shows less steady-state error and a faster convergence rate under the same saturated output.", "", {}};
    const auto band = law_values("fig4", &Outcome::s_band), conv = law_values("fig4", &Outcome::t_conv);
    const Rank rb = rank(band, "cffop"), rc = rank(conv, "cffop");
    d.verdict = rate_parts({best(rb), best(rc)});
    d.evidence.push_back(fmt::format("Steady-state error max |s| over the second half: {}; {}.", rb.list, place_text(rb, "CFFOP")));
    d.evidence.push_back(fmt::format("Convergence: first output row with |s| ≤ {}: {}; {}.", g6(kConvLevel), rc.list, place_text(rc, "CFFOP")));
    out.push_back(d);
  }
  const std::vector<std::string> c1 = {"cffop_fnitsmc", "afnitsmc", "anftsmc"};
  auto arm_values = [&](const std::string& group, const std::vector<std::string>& labels, const std::string& mode,
                        const std::function<double(const Outcome&)>& f) {
    std::vector<std::pair<std::string, double>> v;
    for (const auto& l : labels)
      if (const auto* o = find(all, group, l, mode)) v.emplace_back(l, f(*o));
    return v;
  };
  {
    Verdict d{"Figures 6–8", "fig6 fig7 fig8", "Case 1: joint positions, tracking errors e1 and applied torques of CFFOP-FNITSMC, AFNITSMC and ANFTSMC",
              "The proposed controller converges faster, with less overshoot than AFNITSMC and less torque chattering than ANFTSMC.", "", {}};
    const auto st = arm_values("case1", c1, "continuous", [](const Outcome& o) { return o.settle_e1; });
    const auto ov = arm_values("case1", {"cffop_fnitsmc", "afnitsmc"}, "continuous", [](const Outcome& o) { return o.overshoot; });
    const auto hf = arm_values("case1", {"cffop_fnitsmc", "anftsmc"}, "continuous", [](const Outcome& o) { return o.hf; });
    const Rank a = rank(st, "cffop_fnitsmc"), b = rank(ov, "cffop_fnitsmc"), c = rank(hf, "cffop_fnitsmc");
    d.verdict = rate_parts({best(a), best(b), best(c)});
    d.evidence.push_back(fmt::format("Settling of every |e1,i| into the tracking band (root-located, tracking.settling): {}; {}.", a.list, place_text(a, "CFFOP-FNITSMC")));
    d.evidence.push_back(fmt::format("Overshoot, the largest |e1| after its first zero crossing: {}.", b.list));
    d.evidence.push_back(fmt::format("Chattering, the largest fraction of applied-torque power above the chattering frequency: {}.", c.list));
    out.push_back(d);
  }
  auto index_claim = [&](Verdict d, const std::string& group, const std::vector<std::string>& labels, const std::string& me) {
    std::vector<int> parts;
    for (const auto& [name, field] : std::vector<std::pair<std::string, std::vector<double> Outcome::*>>{
             {"IAE", &Outcome::iae}, {"ITAE", &Outcome::itae}, {"ISV(τ_m)", &Outcome::isv_m}}) {
      const auto v = arm_values(group, labels, "continuous", [f = field](const Outcome& o) { return sum(o.*f); });
      const Rank r = rank(v, me);
      parts.push_back(v.size() < labels.size() ? -1 : best(r));
      std::string same;
      for (const char* mode : {"sampled", "rk4"}) {
        const auto w = arm_values(group, labels, mode, [f = field](const Outcome& o) { return sum(o.*f); });
        const Rank rw = rank(w, me);
        if (w.size() == labels.size() && rw.place > 0) same += fmt::format("; {} 1 ms: {} of {}", mode, rw.place, rw.of);
      }
      d.evidence.push_back(fmt::format("{} summed over the joints: {}; {} (continuous{}).", name, r.list, place_text(r, me), same));
    }
    d.verdict = rate_parts(parts);
    return d;
  };
  out.push_back(index_claim({"Figure 9", "fig9", "Case 1 indices IAE, ITAE and ISV of the three controllers",
                             "The proposed controller gives satisfactory accuracy and energy: the lowest IAE, ITAE and ISV of the three.", "", {}},
                            "case1", c1, "cffop_fnitsmc"));
  const std::vector<std::string> c2 = {"cffop_fnitsmc_nn_aso", "cffop_fnitsmc_nn"};
  {
    Verdict d{"Figures 10–13", "fig10 fig11 fig12 fig13", "Case 2: positions, velocities and their errors with the ASO (eq 49) and without it (eq 50)",
              "With the ASO the transient is faster with less overshoot: the ASO improves the errors' convergence rate.", "", {}};
    const auto st = arm_values("case2", c2, "continuous", [](const Outcome& o) { return o.settle_e1; });
    const auto ov = arm_values("case2", c2, "continuous", [](const Outcome& o) { return o.overshoot; });
    const Rank a = rank(st, c2[0]), b = rank(ov, c2[0]);
    d.verdict = rate_parts({best(a), best(b)});
    d.evidence.push_back(fmt::format("Settling of every |e1,i| into the tracking band: {}.", a.list));
    d.evidence.push_back(fmt::format("Overshoot, the largest |e1| after its first zero crossing: {}.", b.list));
    if (const auto* o = find(all, "case2", c2[0]))
      d.evidence.push_back(fmt::format("On the ASO run: reaching.theorem1 {}, lyapunov.inequality {}, aso.activity {}, saturation {}.",
                                       o->check("reaching.theorem1"),
                                       o->check("lyapunov.inequality"),
                                       o->check("aso.activity"),
                                       o->check("saturation")));
    out.push_back(d);
  }
  {
    Verdict d{"Figure 14", "fig14", "Case 2: control torques of eq 49 and eq 50",
              "The control signals of eq 49 and eq 50 are continuous and chattering-free.", "", {}};
    std::vector<int> parts;
    for (const auto& l : c2) {
      const auto* o = find(all, "case2", l);
      if (!o) { parts.push_back(-1); continue; }
      for (const char* id : {"switching.continuity", "chattering"}) {
        const std::string st = o->check(id);
        parts.push_back(st == "pass" ? 1 : st == "fail" || st == "warn" ? 0 : -1);
        d.evidence.push_back(fmt::format("{} on {}: {} ({}).", id, l, st, o->check_json.count(id) ? o->check_json.at(id).value("evidence", "") : ""));
      }
    }
    d.verdict = rate_parts(parts);
    out.push_back(d);
  }
  {
    Verdict d{"Figure 15", "fig15", "Case 2: sliding variables s with and without the ASO",
              "The ASO greatly improves the transient response of the sliding surface.", "", {}};
    const auto st = arm_values("case2", c2, "continuous", [](const Outcome& o) { return o.settle_s; });
    const Rank a = rank(st, c2[0]);
    d.verdict = rate_parts({best(a)});
    d.evidence.push_back(fmt::format("Settling of every |s_i| into its band (root-located): {}.", a.list));
    out.push_back(d);
  }
  out.push_back(index_claim({"Figure 16", "fig16", "Case 2 indices IAE, ITAE and ISV with and without the ASO",
                             "Eq 49 (with the ASO) gives higher accuracy and faster response with lower control energy.", "", {}},
                            "case2", c2, c2[0]));
  if (quick)
    for (auto& d : out)
      if (d.paper != "Figure 3" && d.paper != "Figure 4")
        d.evidence.push_back("Quick run: the arm experiments stop at t = 2 s, not the paper's 10 s; the verdict is for that horizon.");
  return out;
}


std::string modelling_assumptions_html() {
  const char* items[] = {
      "The two Case 1 baselines are the standard forms of the paper's refs [13] (AFNITSMC) and [34] (ANFTSMC); the paper prints neither law nor gain (BASELINES.md). Their gains are the assumed defaults listed below.",
      "Eq 45, the laws CFFOP is compared with in Figures 3 and 4, is lost; the standard laws of MODEL.md §12 stand in (exponential, power-rate, fast power, double power, super-twisting), with the figure's ρ1, ρ2, α, β and assumed super-twisting gains.",
      "Every sign() is simulated as a Filippov switch in continuous mode (the run slides on s = 0 with the equivalent value, SOLVER.md item 4); super-twisting holds its second-order sliding set once k2|s| + (v + Δ)²/2 falls below 1e3 k2 atol. The paper's MATLAB runs used a 1 ms step: the sampled-data (zero-order hold) and rk4 runs at 1 ms stand for them.",
      "Ξ is simulated as printed (xi_form = \"paper\"), which jumps at |s| = ε (MODEL.md §6).",
      "Settling is judged with settle verify's default tolerances (docs/verify.md): the last entry of |e1,i| into 0.01 rad and of |s_i| into 0.05, held to the end; overshoot is the largest |e1,i| after its first zero crossing, over the output rows.",
  };
  std::string s = "<ul>\n";
  for (const char* i : items) s += "<li>" + esc(i) + "</li>\n";
  return s + "</ul>\n";
}

std::string verdict_class(const std::string& v) {
  if (v == "supported") return "ok";
  if (v == "not supported") return "bad";
  if (v == "partly supported") return "part";
  return "na";
}


// The fair comparison's ranking (tools/fair_compare.py's ranking.csv) as a table. Throws
// std::runtime_error naming what is wrong with the file.
Table fair_table(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw std::runtime_error("no such file");
  std::ifstream in(path);
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::size_t a = 0;
    for (std::size_t b = l.find(','); ; b = l.find(',', a)) {
      v.push_back(l.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) break;
      a = b + 1;
    }
    return v;
  };
  Table t{"fair_comparison", "Fair comparison (tools/fair_compare.sh): every controller tuned on the same terms, "
                             "ranked on the held-out cases (values / the reference's start)", {}, {}};
  if (!std::getline(in, line)) throw std::runtime_error("empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  t.header = split(line);
  if (t.header.size() < 3 || t.header[0] != "rank" || t.header[1] != "controller")
    throw std::runtime_error("not a ranking.csv of tools/fair_compare.py (its header starts rank,controller)");
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto row = split(line);
    if (row.size() != t.header.size())
      throw std::runtime_error(fmt::format("row {} has {} fields, the header {}", t.rows.size() + 2, row.size(), t.header.size()));
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string index_html(const IndexPage& p) {
  const auto& all = p.outcomes;
  const auto& vs = p.verdicts;
  const auto& tables = p.tables;
  const auto& figs = p.figures;
  const auto& fig_note = p.figure_note;
  const double total = p.seconds;
  auto fig_link = [&](const std::string& name) -> std::string {
    for (const auto& [n, f] : figs)
      if (n == name) {
        const std::string svg = fs::path(f).replace_extension(".svg").string();
        return fmt::format("<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1} (<a href=\"{2}\">SVG</a>)</figcaption></figure>",
                           esc(f), esc(name), esc(svg));
      }
    return "<p class=\"na\">" + esc(name) + ": not rendered</p>";
  };
  std::ostringstream h;
  int ran = 0;
  for (const auto& o : all) ran += o.ran();
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>settle reproduce</title>\n"
    << "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.4}"
       "table{border-collapse:collapse;font-size:90%;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:left}"
       "figure{display:inline-block;margin:0.5em;max-width:560px}img{max-width:100%}"
       ".ok{color:#060;font-weight:bold}.bad{color:#a00;font-weight:bold}.part{color:#a60;font-weight:bold}.na{color:#666}"
       "section{border-top:2px solid #ddd;margin-top:1.5em}</style></head><body>\n";
  h << "<h1>settle reproduce: what survives of the paper's Sections 4 and 5</h1>\n";
  h << "<p>Li, Sai, Zhu, Xu, Mu: <em>Neural network-based continuous finite-time tracking control for uncertain robotic systems with actuator saturation</em>. "
    << fmt::format("{} experiments ({} ran), each simulated and checked by <code>settle verify</code>, in {:.0f} s{}.", all.size(), ran, total,
                   p.quick ? " (<strong>--quick</strong>: the arm experiments stop at t = 2 s)" : "")
    << " The paper's own figures are not reproduced here (its numbers cannot be read back); each section names the paper figure, states its claim in one line, shows settle's redrawn figure and says whether the verified runs support the claim, with the numbers that decide it.</p>\n";
  h << "<h2>Verdicts</h2>\n<table><tr><th>paper</th><th>claim</th><th>verdict</th></tr>\n";
  for (const auto& d : vs)
    h << "<tr><td><a href=\"#" << esc(d.figures.substr(0, d.figures.find(' '))) << "\">" << esc(d.paper) << "</a></td><td>" << esc(d.claim)
      << "</td><td class=\"" << verdict_class(d.verdict) << "\">" << esc(d.verdict) << "</td></tr>\n";
  h << "</table>\n";
  for (const auto& d : vs) {
    h << "<section id=\"" << esc(d.figures.substr(0, d.figures.find(' '))) << "\"><h2>" << esc(d.paper) << ": " << esc(d.what) << "</h2>\n";
    h << "<p><strong>Paper's claim:</strong> " << esc(d.claim) << "<br><strong>settle:</strong> <span class=\"" << verdict_class(d.verdict)
      << "\">" << esc(d.verdict) << "</span></p>\n<ul>";
    for (const auto& ev : d.evidence) h << "<li>" << esc(ev) << "</li>";
    h << "</ul>\n";
    std::istringstream names(d.figures);
    for (std::string n; names >> n;) h << fig_link(n) << "\n";
    h << "</section>\n";
  }
  h << "<section id=\"maps\"><h2>Where the paper's claims hold</h2>\n<p>The claims above are checked on one trajectory each. "
       "These maps run the same scenario from a grid of starts (<code>settle campaign</code>, an adaptive grid refined where the claim "
       "flips; docs/campaign.md), drawn coarse here to keep the reproduction fast; each fine map is one command.</p>\n";
  if (p.maps.empty()) h << "<p class=\"na\">Not drawn" << (p.quick ? " with --quick" : "") << ".</p>\n";
  for (const auto& m : p.maps) {
    h << "<h3>" << esc(m.title) << "</h3>\n";
    if (!m.note.empty()) h << "<p class=\"na\">" << esc(m.note) << "</p>\n";
    if (!m.summary.empty()) h << "<p>" << esc(m.summary) << "</p>\n";
    if (!m.figure.empty())
      h << fmt::format("<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>\n", esc(m.figure),
                       esc(m.title));
    h << "<p>The fine map: <code>" << esc(m.command) << "</code></p>\n";
  }
  h << "</section>\n";
  h << "<section><h2>Agreement of the 1 ms settings</h2><p>How far the paper's own setting (a 1 ms step) is from the error-controlled run, for the proposed controllers:</p>\n"
    << fig_link("modes_case1") << fig_link("modes_case2") << "</section>\n";
  h << "<section><h2>Tables</h2>\n";
  for (const auto& t : tables)
    h << "<h3>" << esc(t.title) << "</h3>\n<p><a href=\"tables/" << t.name << ".csv\">CSV</a> · <a href=\"tables/" << t.name << ".md\">Markdown</a></p>\n" << to_html(t);
  h << fig_link("fig9") << fig_link("fig16") << "</section>\n";
  h << "<section><h2>Every run and its verification report</h2><table><tr><th>experiment</th><th>run</th><th>checks</th><th>report</th></tr>\n";
  for (const auto& o : all) {
    h << "<tr><td>" << esc(o.e.group + " · " + o.e.label + " · " + o.e.mode) << "</td>";
    if (!o.ran()) {
      h << "<td class=\"bad\" colspan=\"3\">" << esc(o.error) << "</td></tr>\n";
      continue;
    }
    h << "<td>" << esc(o.status) << fmt::format(" ({:.2f} s)", o.wall) << "</td><td>" << o.pass << " pass, " << o.fail << " fail, " << o.warn
      << " warn, " << o.na << " n/a</td><td><a href=\"" << esc(o.e.id) << "/report.html\">report</a> · <a href=\"" << esc(o.e.id)
      << "/run.h5\">run.h5</a></td></tr>\n";
  }
  h << "</table></section>\n";
  // Gains and their sources.
  h << "<section><h2>Gains used, and where they come from</h2><p>Read from the shipped scenario files (the comment beside each key names its source: the paper's Table 1, a figure, or <em>assumed</em>).</p>\n";
  struct GainSet { std::string title, file; std::vector<std::string> keys; };
  std::vector<GainSet> sets;
  for (const char* l : {"cffop_fnitsmc", "afnitsmc", "anftsmc"}) sets.push_back({std::string("Case 1 · ") + l, "paper_case1.toml", gain_keys(l)});
  sets.push_back({"Case 2 · cffop_fnitsmc_nn_aso (eq 49)", "paper_case2_aso.toml", gain_keys("cffop_fnitsmc_nn_aso")});
  sets.push_back({"Case 2 · cffop_fnitsmc_nn (eq 50)", "paper_case2_no_aso.toml", gain_keys("cffop_fnitsmc_nn")});
  for (const char* f : {"approach_fig3.toml", "approach_fig4.toml"}) {
    std::vector<std::string> k;
    for (const auto& an : scan_annotations((p.scenario_dir + "/" + f)))
      if (an.key.rfind("approach.", 0) == 0) k.push_back(an.key);
    sets.push_back({std::string("Approach laws · ") + f, f, k});
  }
  std::set<std::string> assumed_seen;
  std::ostringstream assumed;
  for (const auto& gs : sets) {
    const auto ann = scan_annotations((p.scenario_dir + "/" + gs.file));
    h << "<h3>" << esc(gs.title) << " <small>(data/scenarios/" << esc(gs.file) << ")</small></h3><table><tr><th>key</th><th>value</th><th>source</th></tr>\n";
    for (const auto& k : gs.keys)
      for (const auto& an : ann)
        if (an.key == k)
          h << "<tr><td><code>" << esc(k) << "</code></td><td>" << esc(an.value) << "</td><td>" << esc(an.comment) << "</td></tr>\n";
    h << "</table>\n";
  }
  h << "</section>\n";
  for (const char* f : {"paper_case1.toml", "paper_case2_aso.toml", "paper_case2_no_aso.toml", "approach_fig3.toml", "approach_fig4.toml"}) {
    for (const auto& an : scan_annotations((p.scenario_dir + "/" + f))) {
      if (!contains_assumed(an.comment)) continue;
      const std::string line = an.key + " = " + an.value + " — " + an.comment;
      if (!assumed_seen.insert(line).second) continue;
      assumed << "<li><code>" << esc(an.key) << " = " << esc(an.value) << "</code> — " << esc(an.comment) << " <small>(" << esc(f) << ")</small></li>\n";
    }
  }
  h << "<section><h2>Assumptions this reproduction rests on</h2><p>Where the paper is silent (MODEL.md, BASELINES.md: the items marked <strong>assumed</strong>):</p>\n"
    << modelling_assumptions_html() << "<p>And every scenario value marked assumed in the shipped files:</p><ul>\n" << assumed.str() << "</ul></section>\n";
  if (!fig_note.empty()) h << "<p class=\"na\">" << esc(fig_note) << "</p>\n";
  h << "<p class=\"na\">Written by <code>settle reproduce" << (p.quick ? " --quick" : "") << "</code>. Every number on this page is computed from the runs in this directory.</p>\n</body></html>\n";
  return h.str();
}

}  // namespace settle::reproduce

// --- the reproduction's directory --------------------------------------------------------
namespace settle::reproduce {

Directory open_directory(const std::string& given) {
  std::error_code ec;
  // Normalised (a trailing slash, "x/./y"), and never ".", ".." or "/": the directory is
  // replaced as a whole.
  fs::path out = fs::absolute(given, ec).lexically_normal();
  if (!ec && out.filename().empty() && out.has_parent_path() && out != out.root_path()) out = out.parent_path();
  if (ec || out.filename().empty() || out.filename() == "." || out.filename() == ".." || out == out.root_path())
    throw data::InputError(fmt::format("--out {}: expected a directory name (not ., .. or /)", given));
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw data::InputError(fmt::format("--out {}: exists and is not a directory", given));
  // An existing directory is replaced only when it is empty or an earlier reproduction.
  if (fs::is_directory(out, ec) && !fs::is_empty(out, ec) && !fs::exists(out / "manifest.json", ec))
    throw data::InputError(fmt::format(
        "--out {}: exists and is not a settle reproduction (no manifest.json); choose another directory", given));
  const fs::path parent = out.has_parent_path() ? out.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec || access(parent.c_str(), W_OK) != 0)
    throw data::InputError(fmt::format("--out {}: cannot write its parent directory {}", out.string(), parent.string()));
  const fs::path tmp = parent / fmt::format(".{}.partial-{}", out.filename().string(), getpid());
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot create {}: {}", tmp.string(), ec.message()));
  return {out.string(), parent.string(), tmp.string()};
}

void abandon(const Directory& d) {
  std::error_code ec;
  fs::remove_all(d.partial, ec);
}

void publish(const Directory& d) {
  std::error_code ec;
  const fs::path out(d.out);
  const fs::path old = fs::path(d.parent) / fmt::format(".{}.old-{}", out.filename().string(), getpid());
  const bool had = fs::exists(out, ec);
  if (had) fs::rename(out, old, ec);
  if (ec) throw std::runtime_error(fmt::format("cannot replace {}: {}", d.out, ec.message()));
  fs::rename(d.partial, out, ec);
  if (ec) {
    std::error_code e2;
    if (had) fs::rename(old, out, e2);
    throw std::runtime_error(fmt::format("cannot move the reproduction into {}: {}", d.out, ec.message()));
  }
  if (had) fs::remove_all(old, ec);
}

nlohmann::json manifest(const std::vector<Outcome>& all, bool quick) {
  json manifest = {{"quick", quick}, {"experiments", json::array()}};
  for (const auto& o : all) {
    json j = {{"id", o.e.id}, {"group", o.e.group}, {"label", o.e.label}, {"mode", o.e.mode}, {"ran", o.ran()},
              {"status", o.status}, {"complete", complete(o)},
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
  return manifest;
}

std::vector<std::pair<std::string, std::string>> write_tables_and_figures(const std::string& dir, const std::vector<Table>& tables,
                                                                           const nlohmann::json& manifest, bool figures,
                                                                           std::string* note, bool* failed) {
  const fs::path d(dir);
  auto write = [](const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    data::write_file_atomic(p.string(), text);
  };
  for (const auto& t : tables) {
    write(d / "tables" / (t.name + ".csv"), to_csv(t));
    write(d / "tables" / (t.name + ".md"), to_markdown(t));
  }
  write(d / "manifest.json", manifest.dump(1) + "\n");
  std::vector<std::pair<std::string, std::string>> figs;
  note->clear();
  *failed = false;
  if (!figures) {
    *note = "Figures were not requested (--no-figures).";
    return figs;
  }
  std::string cap;
  const int rc = data::run_capture({data::python3(), data::tool_script("SETTLE_REPRODUCE_SCRIPT", "reproduce_figs.py"),
                                    (d / "manifest.json").string(), (d / "figures").string()},
                                   &cap);
  if (rc != 0) {
    *note = fmt::format("The paper figures were not rendered: reproduce_figs.py exited with {} ({}).", rc, data::last_line(cap));
    *failed = true;
  }
  for (const auto& png : data::written_figures(cap)) {
    const fs::path p(png);
    figs.emplace_back(p.stem().string(), "figures/" + p.filename().string());
  }
  return figs;
}

}  // namespace settle::reproduce
