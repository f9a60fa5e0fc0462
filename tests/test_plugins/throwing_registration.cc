// A library whose registration function registers a good plugin, then
// throws a std::exception: the library is refused, and the plugin it had
// registered must not stay.
#include <memory>
#include <stdexcept>

#include "myodem/plugin.h"

namespace {
class Nothing final : public myodem::Plugin {};
}  // namespace

MYODEM_PLUGIN_LIBRARY(throwing_registration) {
  myodem::PluginDescriptor d;
  d.name = "RegisteredBeforeTheThrow";
  d.summary = "test plugin: registered, then its library's registration throws";
  d.phases = myodem::kForce;
  d.create = [](const myodem::Params&) { return std::make_unique<Nothing>(); };
  registry.add(d);
  throw std::runtime_error("deliberate failure in registration");
}
