// settle/verify: the report in JSON (schema: verify/report.schema.json), Markdown, HTML and
// as a terminal table.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "verify/verify.hpp"

namespace settle::verify {

using json = nlohmann::json;

namespace {

json quantity(const Quantity& q) {
  return {{"value", std::isfinite(q.value) ? json(q.value) : json(nullptr)}, {"text", q.text}};
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Write `text` to `path` completely or not at all: a temporary file in the same directory,
// flushed to disk, then renamed over the target.
std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8);
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

std::string md_cell(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

std::string input_kind(const Report& r) { return r.input.kind == Input::Kind::Scenario ? "scenario" : "run"; }

// Display width of UTF-8 text (code points; the report uses no wide characters).
std::size_t width(const std::string& s) {
  std::size_t w = 0;
  for (unsigned char c : s) w += (c & 0xC0) != 0x80 ? 1 : 0;
  return w;
}
std::string pad(const std::string& s, std::size_t w) { return s + std::string(w > width(s) ? w - width(s) : 0, ' '); }
std::string clip(const std::string& s, std::size_t w) {
  if (width(s) <= w) return s;
  std::string o;
  std::size_t n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if ((c & 0xC0) != 0x80 && ++n > w - 1) break;
    o += s[i];
  }
  return o + "…";
}

}  // namespace

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

json to_json(const Report& r, const std::vector<std::pair<std::string, std::string>>& figures) {
  const auto& sc = r.input.scenario;
  json j;
  j["schema"] = "settle.verify.report/1";
  j["settle"] = {{"version", data::kVersion}, {"git_revision", data::kGitRevision}};
  j["created_utc"] = utc_now();
  j["input"] = {{"kind", input_kind(r)},
                {"path", r.input.path},
                {"scenario", sc.name},
                {"model", sc.model_name()},
                {"controller", sc.controller_name()},
                {"mode", solver::to_string(sc.solver.mode)},
                {"method", solver::to_string(sc.solver.integrator())},
                {"rtol", sc.solver.rtol},
                {"atol", sc.solver.atol},
                {"step", sc.solver.step},
                {"t_final", sc.solver.t_final},
                {"status", solver::to_string(r.located.summary.status)},
                {"scenario_toml", sc.resolved_toml}};
  json tol = json::object();
  for (const auto& [k, v] : r.tolerances.values()) tol[k] = v;
  j["tolerances"] = tol;
  j["summary"] = {{"pass", r.count(Status::Pass)}, {"fail", r.count(Status::Fail)}, {"warn", r.count(Status::Warn)}, {"n/a", r.count(Status::NA)}};
  json checks = json::array();
  for (const auto& c : r.checks)
    checks.push_back({{"id", c.id},
                      {"title", c.title},
                      {"status", to_string(c.status)},
                      {"measured", quantity(c.measured)},
                      {"bound", quantity(c.bound)},
                      {"evidence", c.evidence},
                      {"explanation", c.explanation},
                      {"inputs", c.inputs},
                      {"details", c.details}});
  j["checks"] = checks;
  j["simulations"] = r.simulations;
  j["plot"] = r.plot;
  json figs = json::array();
  for (const auto& [name, caption] : figures)
    figs.push_back({{"name", name}, {"png", name + ".png"}, {"svg", name + ".svg"}, {"caption", caption}});
  j["figures"] = figs;
  return j;
}

std::string terminal_table(const Report& r) {
  std::size_t wid = 5, wm = 8, wb = 5;
  for (const auto& c : r.checks) {
    wid = std::max(wid, width(c.id));
    wm = std::max(wm, std::min<std::size_t>(36, width(c.measured.text)));
    wb = std::max(wb, std::min<std::size_t>(30, width(c.bound.text)));
  }
  std::string o = pad("check", wid) + "  " + pad("status", 6) + "  " + pad("measured", wm) + "  " + pad("bound", wb) + "  evidence\n";
  for (const auto& c : r.checks) {
    const std::string m = c.status == Status::NA ? "-" : clip(c.measured.text, wm);
    const std::string b = c.status == Status::NA ? "-" : clip(c.bound.text, wb);
    const std::string ev = c.status == Status::NA ? c.explanation : c.evidence;
    o += pad(c.id, wid) + "  " + pad(to_string(c.status), 6) + "  " + pad(m, wm) + "  " + pad(b, wb) + "  " + clip(ev, 110) + "\n";
  }
  o += fmt::format("{} pass, {} fail, {} warn, {} n/a\n", r.count(Status::Pass), r.count(Status::Fail), r.count(Status::Warn), r.count(Status::NA));
  return o;
}

void write_reports(const Report& r, const std::string& dir, const std::vector<std::pair<std::string, std::string>>& figures,
                   const std::string& figure_note) {
  const json j = to_json(r, figures);
  const auto& sc = r.input.scenario;
  // Markdown
  std::ostringstream md;
  md << "# settle verify: " << sc.name << "\n\n";
  md << fmt::format("Input: {} `{}` · controller `{}` · mode `{}` · method `{}` · rtol {:g} · atol {:g} · run status `{}`\n\n",
                    input_kind(r), r.input.path, j["input"]["controller"].get<std::string>(), solver::to_string(sc.solver.mode),
                    solver::to_string(sc.solver.integrator()), sc.solver.rtol, sc.solver.atol, solver::to_string(r.located.summary.status));
  md << fmt::format("settle {} ({}), {}\n\n", data::kVersion, data::kGitRevision, j["created_utc"].get<std::string>());
  md << fmt::format("**{} pass, {} fail, {} warn, {} n/a**\n\n", r.count(Status::Pass), r.count(Status::Fail), r.count(Status::Warn), r.count(Status::NA));
  md << "| check | status | measured | bound | evidence |\n|---|---|---|---|---|\n";
  for (const auto& c : r.checks)
    md << fmt::format("| [{}](#{}) | **{}** | {} | {} | {} |\n", c.id, c.id, to_string(c.status), md_cell(c.measured.text), md_cell(c.bound.text),
                      md_cell(c.status == Status::NA ? c.explanation : c.evidence));
  md << "\n";
  for (const auto& c : r.checks) {
    md << fmt::format("<a id=\"{}\"></a>\n## {}: {} — {}\n\n{}\n\n", c.id, c.id, c.title, to_string(c.status), c.explanation);
    if (!c.evidence.empty()) md << "Evidence: " << c.evidence << "\n\n";
    if (!c.inputs.empty()) md << "Inputs:\n\n```json\n" << c.inputs.dump(2) << "\n```\n\n";
    if (!c.details.empty()) md << "Details:\n\n```json\n" << c.details.dump(2) << "\n```\n\n";
  }
  md << "## Simulations\n\n| purpose | mode | method | rtol | atol | step | status | steps | wall [s] |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& s : r.simulations)
    md << fmt::format("| {} | {} | {} | {:g} | {:g} | {:g} | {} | {} | {:.2f} |\n", s["purpose"].get<std::string>(), s["mode"].get<std::string>(),
                      s["method"].get<std::string>(), s["rtol"].get<double>(), s["atol"].get<double>(), s["step"].get<double>(),
                      s["status"].get<std::string>(), s["steps"].get<long>(), s["wall_seconds"].get<double>());
  md << "\n## Tolerances\n\n| key | value | meaning |\n|---|---|---|\n";
  for (const auto& t : tolerance_schema()) md << fmt::format("| `{}` | {:g} | {} |\n", t.key, r.tolerances[t.key], md_cell(t.doc));
  md << "\n## Figures\n\n";
  if (!figure_note.empty()) md << figure_note << "\n\n";
  for (const auto& [name, caption] : figures) md << fmt::format("![{}]({}.png)\n\n{} ([SVG]({}.svg))\n\n", caption, name, caption, name);

  // HTML, self-contained: inline style, figures embedded as data URIs.
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>settle verify: " << html_escape(sc.name) << "</title>\n"
    << "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 8px;vertical-align:top;font-size:14px}"
       "th{background:#f0f0f0}.pass{background:#d8f5d8}.fail{background:#f8d0d0}.warn{background:#fbecc0}.na{background:#e8e8e8}"
       "pre{background:#f6f6f6;padding:8px;overflow-x:auto;font-size:12px}img{max-width:100%;border:1px solid #ddd}"
       "figure{margin:1.5em 0}</style></head><body>\n";
  h << "<h1>settle verify: " << html_escape(sc.name) << "</h1>\n";
  h << "<p>Input: " << input_kind(r) << " <code>" << html_escape(r.input.path) << "</code> · controller <code>"
    << html_escape(j["input"]["controller"].get<std::string>()) << "</code> · mode <code>" << solver::to_string(sc.solver.mode)
    << "</code> · rtol " << fmt::format("{:g}", sc.solver.rtol) << " · atol " << fmt::format("{:g}", sc.solver.atol) << " · run status <code>"
    << solver::to_string(r.located.summary.status) << "</code><br>settle " << data::kVersion << " (" << data::kGitRevision << "), "
    << j["created_utc"].get<std::string>() << "</p>\n";
  h << fmt::format("<p><b>{} pass, {} fail, {} warn, {} n/a</b></p>\n", r.count(Status::Pass), r.count(Status::Fail), r.count(Status::Warn),
                   r.count(Status::NA));
  h << "<table><tr><th>check</th><th>status</th><th>measured</th><th>bound</th><th>evidence</th></tr>\n";
  auto cls = [](Status s) { return s == Status::NA ? std::string("na") : std::string(to_string(s)); };
  for (const auto& c : r.checks)
    h << "<tr class=\"" << cls(c.status) << "\"><td><a href=\"#" << c.id << "\">" << c.id << "</a></td><td>" << to_string(c.status) << "</td><td>"
      << html_escape(c.measured.text) << "</td><td>" << html_escape(c.bound.text) << "</td><td>"
      << html_escape(c.status == Status::NA ? c.explanation : c.evidence) << "</td></tr>\n";
  h << "</table>\n";
  h << "<h2>Figures</h2>\n";
  if (!figure_note.empty()) h << "<p>" << html_escape(figure_note) << "</p>\n";
  for (const auto& [name, caption] : figures) {
    std::ifstream in(std::filesystem::path(dir) / (name + ".png"), std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    h << "<figure><img alt=\"" << html_escape(caption) << "\" src=\"data:image/png;base64," << base64(bytes.str()) << "\"><figcaption>"
      << html_escape(caption) << " (<a href=\"" << name << ".svg\">SVG</a>)</figcaption></figure>\n";
  }
  h << "<h2>Checks</h2>\n";
  for (const auto& c : r.checks) {
    h << "<h3 id=\"" << c.id << "\" class=\"" << cls(c.status) << "\">" << c.id << ": " << html_escape(c.title) << " — " << to_string(c.status)
      << "</h3>\n<p>" << html_escape(c.explanation) << "</p>\n";
    if (!c.evidence.empty()) h << "<p>Evidence: " << html_escape(c.evidence) << "</p>\n";
    if (!c.inputs.empty()) h << "<p>Inputs:</p><pre>" << html_escape(c.inputs.dump(2)) << "</pre>\n";
    if (!c.details.empty()) h << "<details><summary>Details</summary><pre>" << html_escape(c.details.dump(2)) << "</pre></details>\n";
  }
  h << "<h2>Simulations</h2>\n<table><tr><th>purpose</th><th>mode</th><th>method</th><th>rtol</th><th>atol</th><th>step</th><th>status</th>"
       "<th>steps</th><th>wall [s]</th></tr>\n";
  for (const auto& s : r.simulations)
    h << fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{:g}</td><td>{:g}</td><td>{:g}</td><td>{}</td><td>{}</td><td>{:.2f}</td></tr>\n",
                     html_escape(s["purpose"].get<std::string>()), s["mode"].get<std::string>(), s["method"].get<std::string>(), s["rtol"].get<double>(),
                     s["atol"].get<double>(), s["step"].get<double>(), s["status"].get<std::string>(), s["steps"].get<long>(),
                     s["wall_seconds"].get<double>());
  h << "</table>\n<h2>Tolerances</h2>\n<table><tr><th>key</th><th>value</th><th>meaning</th></tr>\n";
  for (const auto& t : tolerance_schema())
    h << fmt::format("<tr><td><code>{}</code></td><td>{:g}</td><td>{}</td></tr>\n", t.key, r.tolerances[t.key], html_escape(t.doc));
  h << "</table>\n<h2>Scenario</h2>\n<pre>" << html_escape(sc.resolved_toml) << "</pre>\n</body></html>\n";

  const std::filesystem::path d(dir);
  data::write_file_atomic((d / "report.json").string(), j.dump(2) + "\n");
  data::write_file_atomic((d / "report.md").string(), md.str());
  data::write_file_atomic((d / "report.html").string(), h.str());
}

}  // namespace settle::verify
