// A plugin whose parameter table is wrong, one way per build
// (MYODEM_BAD_TABLE): 1 a parameter declared twice, 2 a choice default that
// is not a choice, 3 a real default that is not a number, 4 the name of an
// experiment file's own element (Step).
#include <memory>

#include "myodem/plugin.h"

namespace {

class Nothing final : public myodem::Plugin {
 public:
  explicit Nothing(const myodem::Params&) {}
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = MYODEM_BAD_TABLE == 4 ? "Step" : "BadTable";
  d.summary = "test plugin: a wrong parameter table";
  d.phases = myodem::kForce;
  if (MYODEM_BAD_TABLE == 1)
    d.params = {myodem::real_param("c", "1", "1", "a"), myodem::real_param("c", "2", "1", "b")};
  if (MYODEM_BAD_TABLE == 2) d.params = {myodem::choice_param("axis", "w", {"x", "y", "z"}, "an axis")};
  if (MYODEM_BAD_TABLE == 3) d.params = {myodem::real_param("c", "abc", "1", "a number")};
  d.create = [](const myodem::Params& p) { return std::make_unique<Nothing>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(bad_table) { registry.add(descriptor()); }
