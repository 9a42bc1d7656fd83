// settle/data: controller plugins, loaded only with the user's consent (docs/plugins.md).
//
// A scenario names a plugin (controller.kind = "plugin", controller.plugin = "libpd.so",
// relative to the scenario), but a scenario alone can never load one: scenarios and run files
// travel between people, and loading a library runs its code. The user consents by naming the
// library on the command line (settle --plugin LIB), or by listing its directory in the
// environment variable SETTLE_PLUGIN_PATH. The consent is process-wide and empty by default:
// a program that never calls set_plugin_consent() loads no plugin.
#pragma once

#include <string>
#include <vector>

#include "models/registry.hpp"

namespace settle::data {

struct PluginConsent {
  std::vector<std::string> libraries;    // plugin files the user named (settle --plugin LIB)
  std::vector<std::string> directories;  // directories whose plugins the user allows
  // How the caller names a library, for the refusal's advice ("{}": the library's path): the
  // command line's "--plugin {}", Python's "plugins=[\"{}\"]".
  std::string how = "--plugin {}";
};

// Replace the process-wide consent.
void set_plugin_consent(PluginConsent consent);

// While one lives, loads on this thread count only the consented libraries, not the
// directories: a run file's plugin needs the user to have named it (verify RUN.h5).
class RunFilePluginScope {
 public:
  RunFilePluginScope();
  ~RunFilePluginScope();
  RunFilePluginScope(const RunFilePluginScope&) = delete;
  RunFilePluginScope& operator=(const RunFilePluginScope&) = delete;

 private:
  bool outer_;
};
// `libraries`, and when `environment` the directories of SETTLE_PLUGIN_PATH (':'-separated).
PluginConsent plugin_consent(std::vector<std::string> libraries, bool environment);

// The controller of the plugin library at `path` (as the scenario wrote it, resolved against
// `base_dir`), loaded once per process. Throws InputError with the reason (the caller adds
// the location) when the user has not consented, or the library is missing, is not a settle
// plugin, was built for another plugin ABI, or its declaration throws or is invalid.
const models::ControllerInfo& load_plugin(const std::string& path, const std::string& base_dir);

}  // namespace settle::data
