// The XML schema (XSD) of experiment files, generated from the registry.
#pragma once

#include <string>

#include "experiment.h"
#include "registry.h"

namespace myodem {
std::string experiment_schema(const PluginRegistry& registry);
// `myodem describe NAME`: the parameter table of one plugin.
std::string describe_plugin(const PluginDescriptor& descriptor);
// `myodem describe Experiment` (or Step, Param, ...): the host's own elements
std::string describe_host_element(const HostElement& element);
}  // namespace myodem
