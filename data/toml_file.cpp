// settle/data: TomlReader's file reading, and scenario keys as overrides (toml_file.hpp).
#include "data/toml_file.hpp"

#include <climits>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <sstream>

namespace settle::data {

namespace {

std::string float_text(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);  // the shortest text that reads back to v
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string key_text(const std::string& k) {
  const bool bare = !k.empty() && k.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") == std::string::npos;
  if (bare) return k;
  std::ostringstream o;
  o << toml::value<std::string>(k);
  return o.str();
}

bool is_array_of_tables(const toml::node& n) { return n.is_array() && !n.as_array()->empty() && n.as_array()->is_array_of_tables(); }

void value_text(std::ostream& o, const toml::node& n) {
  if (const auto* f = n.as_floating_point()) {
    o << float_text(f->get());
  } else if (const auto* a = n.as_array()) {
    if (a->empty()) {
      o << "[]";
      return;
    }
    o << "[ ";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i) o << ", ";
      value_text(o, (*a)[i]);
    }
    o << " ]";
  } else if (const auto* t = n.as_table()) {
    o << "{ ";
    bool first = true;
    for (const auto& [k, v] : *t) {
      o << (first ? "" : ", ") << key_text(std::string(k.str())) << " = ";
      value_text(o, v);
      first = false;
    }
    o << (first ? "}" : " }");
  } else {
    n.visit([&](const auto& x) { o << x; });  // strings (quoted), integers, booleans, dates
  }
}

void table_text(std::ostream& o, const toml::table& t, const std::string& path, int depth) {
  const std::string indent(static_cast<std::size_t>(std::max(0, depth - 1)) * 4, ' ');
  for (const auto& [k, v] : t)
    if (!v.is_table() && !is_array_of_tables(v)) {
      o << indent << key_text(std::string(k.str())) << " = ";
      value_text(o, v);
      o << "\n";
    }
  for (const auto& [k, v] : t) {
    const std::string p = (path.empty() ? "" : path + ".") + key_text(std::string(k.str()));
    const std::string sub(static_cast<std::size_t>(depth) * 4, ' ');
    if (const auto* s = v.as_table()) {
      o << "\n" << sub << "[" << p << "]\n";
      table_text(o, *s, p, depth + 1);
    } else if (is_array_of_tables(v)) {
      for (const auto& e : *v.as_array()) {
        o << "\n" << sub << "[[" << p << "]]\n";
        table_text(o, *e.as_table(), p, depth + 1);
      }
    }
  }
}

}  // namespace

std::string toml_text(const toml::table& t) {
  std::ostringstream o;
  table_text(o, t, "", 0);
  std::string s = o.str();
  if (!s.empty() && s.front() == '\n') s.erase(0, 1);
  return s;
}

toml::table read_toml_file(const std::string& path, const std::string& noun, std::string* text) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": cannot read the " + noun + " file (no such file)");
  if (fs::is_directory(path, ec)) throw InputError(path + ": cannot read the " + noun + " file (is a directory)");
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": cannot read the " + noun + " file (not a regular file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the " + noun + " file (permission denied or unreadable)");
  std::stringstream buf;
  buf << in.rdbuf();
  *text = buf.str();
  try {
    return toml::parse(*text, path);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

std::vector<double> resolved_numbers(const Scenario& sc, const std::string& key, bool* found) {
  toml::table t = toml::parse(sc.resolved_toml);
  const toml::node_view<toml::node> v = t.at_path(key);
  std::vector<double> out;
  *found = static_cast<bool>(v);
  if (!v) return out;
  if (v.is_array()) {
    for (const auto& e : *v.as_array()) {
      if (e.is_integer()) out.push_back(static_cast<double>(e.as_integer()->get()));
      else if (e.is_floating_point()) out.push_back(e.as_floating_point()->get());
      else return {};
    }
    return out;
  }
  if (v.is_integer()) return {static_cast<double>(v.as_integer()->get())};
  if (v.is_floating_point()) return {v.as_floating_point()->get()};
  return out;
}

bool is_vector_key(const Scenario& sc, const std::string& key) {
  toml::table t = toml::parse(sc.resolved_toml);
  return t.at_path(key).is_array();
}


KeyRef canonical_ref(const Scenario& base, const std::string& key, int component) {
  KeyRef r;
  r.key = key;
  r.component = component;
  const toml::table doc = toml::parse(base.resolved_toml);
  // A trailing [i] on an array of numbers is a component, not a part of the key.
  if (!key.empty() && key.back() == ']') {
    const auto open = key.rfind('[');
    const std::string head = open == std::string::npos ? "" : key.substr(0, open);
    const std::string index = open == std::string::npos ? "" : key.substr(open + 1, key.size() - open - 2);
    const toml::node_view<const toml::node> v = doc.at_path(head);
    if (!head.empty() && v.is_array() && !index.empty() && index.find_first_not_of("0123456789") == std::string::npos) {
      bool numbers = true;
      for (const auto& e : *v.as_array()) numbers = numbers && (e.is_integer() || e.is_floating_point());
      if (numbers) {
        if (component >= 0)
          throw InputError(fmt::format("{}: names component [{}] and also gives a component: give one of them", key, index));
        r.key = head;
        r.component = index.size() > 9 ? INT32_MAX : std::stoi(index);
      }
    }
  }
  const toml::node_view<const toml::node> v = doc.at_path(r.key);
  if (!v) throw InputError(fmt::format("{}: not a key of the base scenario", key));
  if (v.is_array()) {
    for (const auto& e : *v.as_array())
      if (!e.is_integer() && !e.is_floating_point()) throw InputError(fmt::format("{}: not a numeric key", key));
    r.width = static_cast<int>(v.as_array()->size());
    if (r.component >= r.width)
      throw InputError(fmt::format("{}: component {} (0-based) is out of range: the vector has {} components", key, r.component, r.width));
  } else {
    if (!v.is_integer() && !v.is_floating_point()) throw InputError(fmt::format("{}: not a numeric key", key));
    if (r.component >= 0) throw InputError(fmt::format("{}: a scalar has no components", key));
    r.width = 1;
  }
  return r;
}

bool overlaps(const KeyRef& a, const KeyRef& b) {
  if (a.key != b.key) return false;
  return a.component < 0 || b.component < 0 || a.component == b.component;
}

std::string override_key(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos) return "";
  const auto b = text.find_first_not_of(" \t");
  const auto e = text.find_last_not_of(" \t", eq == 0 ? 0 : eq - 1);
  return b == std::string::npos || e == std::string::npos || b >= eq ? "" : text.substr(b, e - b + 1);
}

std::string repeated_key(const std::vector<std::string>& overrides) {
  std::set<std::string> seen;
  for (const auto& ov : overrides) {
    const std::string k = override_key(ov);
    if (!k.empty() && !seen.insert(k).second) return k;
  }
  return "";
}

void refuse_twice(const TomlReader& r, const toml::node* at, const std::string& what, const KeyRef& ref,
                  const std::vector<KeyRef>& seen, const std::vector<std::string>& sets, const std::string& noun) {
  // Both spellings of a component: the file's 1-based component and toml++'s 0-based path.
  auto spell = [](const KeyRef& k) {
    return k.component < 0 ? fmt::format("\"{}\"", k.key)
                           : fmt::format("\"{}\" component {} (\"{}[{}]\")", k.key, k.component + 1, k.key, k.component);
  };
  for (const KeyRef& o : seen)
    if (overlaps(ref, o))
      r.fail(at, what, o.name() == ref.name() ? fmt::format("{} is {} twice", spell(ref), noun)
                                              : fmt::format("{} overlaps {}, declared before it: one element would be {} twice",
                                                            spell(ref), spell(o), noun));
  // An override sets a whole key. Under a component or a field of an array of tables it is
  // the base the input changes one element of; on the whole key it would have no effect.
  if (ref.component >= 0 || ref.key.find('[') != std::string::npos) return;
  for (const std::string& ov : sets) {
    const std::string k = override_key(ov);
    if (!k.empty() && k == ref.key)
      r.fail(at, what, fmt::format("\"{}\" is {} and also set (\"{}\"): one of them would have no effect; give it once", ref.name(),
                                   noun, ov));
  }
}

std::string KeyRef::name() const {
  return component < 0 ? key : fmt::format("{}[{}]", key, component + 1);
}

std::vector<std::string> key_overrides(const Scenario& base, const std::vector<KeyRef>& refs,
                                       const std::vector<double>& x) {
  auto exact = [](double v) { return fmt::format("{:.17g}", v); };
  // A key inside an array of tables ("disturbance.terms[1].amplitude") is set in the resolved
  // document, and the whole array becomes one override.
  std::optional<toml::table> doc;
  std::vector<std::string> arrays;
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const std::string& key = refs[i].key;
    const auto bracket = key.find('[');
    if (bracket == std::string::npos) continue;
    if (!doc) doc = toml::parse(base.resolved_toml);
    const toml::node_view<toml::node> v = doc->at_path(key);
    if (v.is_floating_point()) *v.as_floating_point() = x[i];
    else if (v.is_integer()) *v.as_integer() = static_cast<std::int64_t>(std::llround(x[i]));
    else throw InputError(fmt::format("{}: not a number of the base scenario", key));
    const std::string root = key.substr(0, bracket);
    if (std::find(arrays.begin(), arrays.end(), root) == arrays.end()) arrays.push_back(root);
  }
  std::vector<std::string> keys;
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, bool> vector;
  for (std::size_t i = 0; i < refs.size(); ++i) {
    const KeyRef& p = refs[i];
    if (p.key.find('[') != std::string::npos) continue;
    auto it = values.find(p.key);
    if (it == values.end()) {
      bool found = false;
      std::vector<double> v = p.width > 1 || p.component >= 0 ? resolved_numbers(base, p.key, &found)
                                                              : std::vector<double>(1, 0.0);
      if (v.empty()) v.assign(static_cast<std::size_t>(std::max(p.width, 1)), 0.0);
      it = values.emplace(p.key, std::move(v)).first;
      keys.push_back(p.key);
    }
    vector[p.key] = vector[p.key] || p.width > 1 || p.component >= 0;
    if (p.component >= 0) it->second.at(static_cast<std::size_t>(p.component)) = x[i];
    else std::fill(it->second.begin(), it->second.end(), x[i]);
  }
  std::vector<std::string> out;
  for (const auto& k : keys) {
    const auto& v = values[k];
    if (!vector[k]) {
      out.push_back(k + "=" + exact(v[0]));
      continue;
    }
    std::string s = k + "=[";
    for (std::size_t j = 0; j < v.size(); ++j) s += (j ? "," : "") + exact(v[j]);
    out.push_back(s + "]");
  }
  for (const auto& root : arrays) {
    std::ostringstream o;
    o << *doc->at_path(root).as_array();  // inline: [ { joint = 1, amplitude = ... }, ... ]
    out.push_back(root + "=" + o.str());
  }
  return out;
}

}  // namespace settle::data
