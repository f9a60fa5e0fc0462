// Plugin registry and loader (dlopen).
#include "registry.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>

#include "experiment.h"
#include "expression.h"

namespace myodem {

namespace fs = std::filesystem;

namespace {

// A plugin's own table must be usable: refused at registration, naming the
// library and the plugin, rather than blamed on an attribute the user never
// wrote when the default is parsed
void check_descriptor(const PluginDescriptor& d) {
  auto bad = [&](const std::string& why) {
    throw Error("plugin library " + d.library + ": plugin '" + d.name + "': " + why);
  };
  for (const auto& own : host_elements())
    if (d.name == own.name)
      bad("its name is that of the experiment file's own element <" + own.name +
          ">, which it could never be used as; give it another");
  std::set<std::string> names;
  for (const auto& spec : d.params) {
    if (spec.name.empty()) bad("a parameter has no name");
    if (!names.insert(spec.name).second) bad("parameter '" + spec.name + "' is declared twice");
    if (spec.type == ParamType::Choice && spec.choices.empty())
      bad("parameter '" + spec.name + "' is a choice without choices");
    const std::string& v = spec.default_value;
    if (spec.required || v.find("${") != std::string::npos) continue;
    auto bad_default = [&](const std::string& why) {
      bad("parameter '" + spec.name + "': its default '" + v + "' " + why);
    };
    switch (spec.type) {
      case ParamType::Real:
      case ParamType::Integer: {
        double x = 0;
        try {
          x = evaluate_number(v);
        } catch (const Error& e) {
          bad_default(std::string("is not a number (") + e.what() + ")");
        }
        if (spec.type == ParamType::Integer && x != std::floor(x)) bad_default("is not a whole number");
        break;
      }
      case ParamType::Bool: {
        std::string t = v;
        std::transform(t.begin(), t.end(), t.begin(), ::tolower);
        if (t != "true" && t != "false" && t != "1" && t != "0" && t != "yes" && t != "no")
          bad_default("is not true or false");
        break;
      }
      case ParamType::Choice:
        if (std::find(spec.choices.begin(), spec.choices.end(), v) == spec.choices.end())
          bad_default("is not one of its choices");
        break;
      default:
        break;
    }
  }
}

}  // namespace

void PluginRegistry::add(PluginDescriptor descriptor) {
  if (descriptor.name.empty()) throw Error(current_library_ + ": a plugin has no name");
  if (!descriptor.create)
    throw Error(current_library_ + ": plugin '" + descriptor.name + "' has no factory");
  descriptor.library = current_library_;
  check_descriptor(descriptor);
  for (const auto& existing : descriptors_)
    if (existing.name == descriptor.name)
      throw Error(existing.library == descriptor.library
                      ? "plugin '" + descriptor.name + "' is registered twice by " + descriptor.library
                      : "plugin '" + descriptor.name + "' is defined twice: in " + existing.library + " and in " +
                            descriptor.library);
  descriptors_.push_back(std::move(descriptor));
}

const PluginDescriptor* PluginRegistry::find(const std::string& name) const {
  for (const auto& d : descriptors_)
    if (d.name == name) return &d;
  return nullptr;
}

std::vector<std::string> PluginRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& d : descriptors_) out.push_back(d.name);
  std::sort(out.begin(), out.end());
  return out;
}

void PluginRegistry::load_library(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec))
    throw Error("plugin library " + file.string() + ": no such file");
  if (!fs::is_regular_file(file, ec))
    throw Error("plugin library " + file.string() + ": not a regular file");
  const std::string canonical = fs::canonical(file, ec).string();
  if (loaded_.count(canonical)) return;

  void* handle = dlopen(canonical.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    throw Error("plugin library " + file.string() + ": cannot be loaded: " +
                (why ? why : "unknown reason"));
  }
  using EntryFn = const myodem_plugin_entry_t* (*)();
  dlerror();
  auto entry = reinterpret_cast<EntryFn>(dlsym(handle, MYODEM_PLUGIN_ENTRY_SYMBOL));
  if (!entry) {
    dlclose(handle);
    throw Error("plugin library " + file.string() +
                ": not a myodem plugin (no '" MYODEM_PLUGIN_ENTRY_SYMBOL
                "' entry point; write MYODEM_PLUGIN_LIBRARY(name) in one source)");
  }
  const myodem_plugin_entry_t* info = entry();
  if (!info || !info->register_plugins) {
    dlclose(handle);
    throw Error("plugin library " + file.string() + ": its entry point returned no plugins");
  }
  if (info->abi_version != kSdkAbiVersion) {
    const int theirs = info->abi_version;
    dlclose(handle);
    std::ostringstream msg;
    msg << "plugin library " << file.string() << ": built for myodem SDK ABI version "
        << theirs << ", but this myodem has SDK ABI version " << kSdkAbiVersion
        << "; rebuild the plugin against this SDK";
    throw Error(msg.str());
  }
  // the library stays loaded for the life of the process: descriptors hold
  // function pointers into it
  current_library_ = file.string();
  const std::size_t before = descriptors_.size();
  auto undo = [&] {
    // none of the library's plugins stays registered
    descriptors_.resize(before);
    current_library_.clear();
  };
  try {
    info->register_plugins(this);
  } catch (const Error&) {
    undo();
    throw;
  } catch (const std::exception& e) {
    undo();
    throw Error("plugin library " + file.string() + ": its registration function failed: " + e.what());
  } catch (...) {
    undo();
    throw Error("plugin library " + file.string() +
                ": its registration function failed (an exception that is not a std::exception)");
  }
  current_library_.clear();
  loaded_.insert(canonical);
  files_.push_back(file);
}

void PluginRegistry::load_folder(const fs::path& folder, bool must_exist) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    if (must_exist) throw Error("plugin folder " + folder.string() + ": no such folder");
    return;
  }
  std::vector<fs::path> libraries;
  for (const auto& entry : fs::directory_iterator(folder, ec))
    if (entry.path().extension() == ".so") libraries.push_back(entry.path());
  std::sort(libraries.begin(), libraries.end());
  for (const auto& lib : libraries) load_library(lib);
}

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> path;
  std::error_code ec;
  // the folder of the build this binary belongs to, or the installed one
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path build_dir = MYODEM_BUILD_PLUGIN_DIR;
  bool in_build_tree = false;
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / MYODEM_INSTALL_PLUGIN_DIR;
    // a binary of this build lives in <build>/bin; an installed one does not,
    // even when it was installed to a prefix inside the build tree
    in_build_tree = fs::equivalent(exe.parent_path(), build_dir.parent_path() / "bin", ec);
    if (!in_build_tree && fs::is_directory(installed, ec)) path.push_back(installed);
  }
  if ((in_build_tree || path.empty()) && fs::is_directory(build_dir, ec))
    path.insert(path.begin(), build_dir);
  if (const char* env = std::getenv("MYODEM_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string item;
    while (std::getline(in, item, ':'))
      if (!item.empty()) path.emplace_back(item);
  }
  return path;
}

void PluginRegistry::load_default() {
  const auto path = default_search_path();
  std::error_code ec;
  for (const auto& entry : path) {
    // MYODEM_PLUGIN_PATH may name libraries as well as folders; a name that
    // does not exist is the user's mistake and an error
    if (fs::is_regular_file(entry, ec))
      load_library(entry);
    else if (fs::is_directory(entry, ec))
      load_folder(entry, false);
    else
      throw Error("MYODEM_PLUGIN_PATH: " + entry.string() + ": no such file or folder");
  }
}

}  // namespace myodem
