// Registers a plugin named "BondSpring", like the built-in one.
#include <memory>

#include "myodem/plugin.h"

namespace {
class Nothing final : public myodem::Plugin {};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "BondSpring";
  d.summary = "test plugin: a second BondSpring";
  d.phases = myodem::kForce;
  d.create = [](const myodem::Params&) { return std::make_unique<Nothing>(); };
  return d;
}
}  // namespace

MYODEM_PLUGIN_LIBRARY(duplicate_bondspring) { registry.add(descriptor()); }
