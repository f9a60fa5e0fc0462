// A plugin that calls a function no library defines. Linked with
// --unresolved-symbols=ignore-all, so it builds; dlopen(RTLD_NOW) must fail.
#include <memory>

#include "myodem/plugin.h"

extern "C" int myodem_test_function_defined_nowhere(int);

namespace {
class Unresolved final : public myodem::Plugin {
 public:
  void force(myodem::Context& ctx) override { ctx.step += myodem_test_function_defined_nowhere(1); }
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "Unresolved";
  d.summary = "test plugin: needs a symbol that does not exist";
  d.phases = myodem::kForce;
  d.create = [](const myodem::Params&) { return std::make_unique<Unresolved>(); };
  return d;
}
}  // namespace

MYODEM_PLUGIN_LIBRARY(unresolved) { registry.add(descriptor()); }
