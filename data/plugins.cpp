// settle/data: controller plugins (plugins.hpp).
#include "data/plugins.hpp"

#include <dlfcn.h>
#include <fmt/core.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include "data/scenario.hpp"

namespace settle::data {
namespace {

namespace fs = std::filesystem;

struct Loaded {
  void* handle = nullptr;  // never closed: the controllers' code must outlive every run
  std::unique_ptr<models::ControllerInfo> info;
};

std::mutex& mutex() {
  static std::mutex m;
  return m;
}
PluginConsent& consent() {
  static PluginConsent c;
  return c;
}
std::map<std::string, Loaded>& loaded() {
  static std::map<std::string, Loaded> m;
  return m;
}

// The canonical form of a path, or "" when it does not exist.
std::string canonical(const std::string& p) {
  std::error_code ec;
  const fs::path c = fs::canonical(p, ec);
  return ec ? std::string() : c.string();
}

thread_local bool run_file_only = false;

bool allowed(const std::string& file) {
  for (const auto& l : consent().libraries)
    if (canonical(l) == file) return true;
  if (run_file_only) return false;
  const std::string dir = fs::path(file).parent_path().string();
  // Only absolute directories: a relative entry would mean another directory in every cwd.
  for (const auto& d : consent().directories)
    if (fs::path(d).is_absolute() && canonical(d) == dir) return true;
  return false;
}

// A plugin's own text in a one-line message: control characters as spaces.
std::string one_line_text(std::string s) {
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  return s;
}

}  // namespace

void set_plugin_consent(PluginConsent c) {
  std::lock_guard<std::mutex> lock(mutex());
  consent() = std::move(c);
}

RunFilePluginScope::RunFilePluginScope() : outer_(run_file_only) { run_file_only = true; }
RunFilePluginScope::~RunFilePluginScope() { run_file_only = outer_; }

PluginConsent plugin_consent(std::vector<std::string> libraries, bool environment) {
  PluginConsent c;
  c.libraries = std::move(libraries);
  if (environment) {
    if (const char* env = std::getenv("SETTLE_PLUGIN_PATH")) {
      std::string s(env);
      for (std::size_t start = 0; start <= s.size();) {
        const std::size_t colon = std::min(s.find(':', start), s.size());
        if (colon > start) c.directories.push_back(s.substr(start, colon - start));
        start = colon + 1;
      }
    }
  }
  return c;
}

const models::ControllerInfo& load_plugin(const std::string& path, const std::string& base_dir) {
  if (path.empty())
    throw InputError("expected the path of a plugin library, required by controller.kind = \"plugin\" (got nothing)");
  const fs::path p = fs::path(path).is_absolute() || base_dir.empty() ? fs::path(path) : fs::path(base_dir) / path;
  const std::string file = canonical(p.string());
  if (file.empty()) throw InputError(fmt::format("cannot load plugin {}: no such file", p.string()));
  // dlopen of a FIFO or a device would block or read forever.
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) throw InputError(fmt::format("cannot load plugin {}: not a regular file", file));
  std::lock_guard<std::mutex> lock(mutex());
  if (!allowed(file)) {
    const std::string how = fmt::format(fmt::runtime(consent().how), file);
    throw InputError(run_file_only
        ? fmt::format("refusing to load {}: loading a plugin runs its code, so a run file cannot do it alone (allow it "
                      "with {}; a run file's plugin must be named, SETTLE_PLUGIN_PATH does not apply to run files)", file, how)
        : fmt::format("refusing to load {}: loading a plugin runs its code, so a scenario cannot do it alone (allow it "
                      "with {}, or put its directory in SETTLE_PLUGIN_PATH)", file, how));
  }
  if (auto it = loaded().find(file); it != loaded().end()) return *it->second.info;

  void* h = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* e = dlerror();
    throw InputError(fmt::format("cannot load plugin {}: {}", file, e ? e : "dlopen failed"));
  }
  // A refused library stays mapped: its declaration may have left objects (std::function
  // targets) whose code is the library's, and they are destroyed after this returns.
  auto fail = [&](const std::string& why) { return InputError(fmt::format("{}: {}", file, why)); };
  using AbiFn = int (*)();
  using DeclareFn = void (*)(models::ControllerInfo*);
  auto abi = reinterpret_cast<AbiFn>(dlsym(h, "settle_plugin_abi"));
  auto declare = reinterpret_cast<DeclareFn>(dlsym(h, "settle_plugin_declare"));
  if (!abi || !declare) throw fail("not a settle plugin (no settle_plugin_abi or settle_plugin_declare: build it with SETTLE_PLUGIN)");
  if (const int v = abi(); v != models::kPluginAbi)
    throw fail(fmt::format("built for plugin ABI {}, this settle has ABI {} (rebuild it against this settle)", v, models::kPluginAbi));
  auto info = std::make_unique<models::ControllerInfo>();
  try {
    declare(info.get());
    models::check_plugin_declaration(*info);
  } catch (const std::exception& e) {
    throw fail(fmt::format("invalid plugin declaration: {}", one_line_text(e.what())));
  } catch (...) {
    throw fail("invalid plugin declaration: it threw a non-standard exception");
  }
  info->plugin = file;
  Loaded& l = loaded()[file];
  l.handle = h;
  l.info = std::move(info);
  return *l.info;
}

}  // namespace settle::data
