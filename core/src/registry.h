// The plugin registry and the shared-object loader.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "myodem/plugin.h"

namespace myodem {

class PluginRegistry : public Registry {
 public:
  PluginRegistry() = default;
  PluginRegistry(const PluginRegistry&) = delete;
  PluginRegistry& operator=(const PluginRegistry&) = delete;

  // Registry: a second plugin of the same name is an Error naming both files.
  void add(PluginDescriptor descriptor) override;

  const PluginDescriptor* find(const std::string& name) const;
  std::vector<std::string> names() const;
  const std::vector<PluginDescriptor>& all() const { return descriptors_; }

  // Opens one plugin library (RTLD_NOW | RTLD_LOCAL), checks its SDK ABI
  // version and registers its plugins. A file already loaded is skipped.
  // Errors name the file and the reason: missing, not loadable (dlerror),
  // not a myodem plugin (no entry point), ABI mismatch (both versions).
  void load_library(const std::filesystem::path& file);

  // Loads every *.so of a folder (sorted by name). A missing folder is an
  // Error only when `must_exist`.
  void load_folder(const std::filesystem::path& folder, bool must_exist);

  // The build's plugin folder, the installed one (relative to the running
  // executable) and the folders of MYODEM_PLUGIN_PATH (':'-separated), in
  // that order; only those that exist.
  static std::vector<std::filesystem::path> default_search_path();

  // Loads the default search path.
  void load_default();

  const std::vector<std::filesystem::path>& loaded_files() const { return files_; }

 private:
  std::vector<PluginDescriptor> descriptors_;
  std::vector<std::filesystem::path> files_;
  std::set<std::string> loaded_;  // canonical paths
  std::string current_library_;
};

}  // namespace myodem
