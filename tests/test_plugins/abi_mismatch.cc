// An entry point written by hand (not with MYODEM_PLUGIN_LIBRARY) that
// reports the SDK ABI version after this one. The loader must refuse it
// before calling register_plugins.
#include <cstdlib>

#include "myodem/plugin.h"

namespace {
void register_plugins(myodem::Registry*) {
  // never reached: the loader checks the ABI version first
  std::abort();
}
}  // namespace

extern "C" __attribute__((visibility("default"))) const myodem_plugin_entry_t* myodem_plugin_entry() {
  static const myodem_plugin_entry_t entry = {MYODEM_SDK_ABI_VERSION + 1, "abi_mismatch", &register_plugins};
  return &entry;
}
