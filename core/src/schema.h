// The XML schema (XSD) of experiment files, generated from the registry.
#pragma once

#include <string>

#include "registry.h"

namespace myodem {
std::string experiment_schema(const PluginRegistry& registry);
// `myodem describe NAME`: the parameter table of one plugin.
std::string describe_plugin(const PluginDescriptor& descriptor);
}  // namespace myodem
