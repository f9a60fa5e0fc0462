// ConstantForce: a tiny valid test plugin. Adds a constant force (N) along an
// axis to every element of a set, in the force phase.
#include <memory>
#include <string>
#include <vector>

#include "myodem/plugin.h"

namespace {

class ConstantForce final : public myodem::Plugin {
 public:
  explicit ConstantForce(const myodem::Params& p)
      : set_(p.text("set")), force_(p.real("force")), axis_(p.text("axis")[0] - 'x') {}

  void init(myodem::Context& ctx) override {
    if (!ctx.model.has_set(set_)) throw myodem::Error("ConstantForce: no set '" + set_ + "'");
    elements_ = ctx.model.set(set_);
  }

  void force(myodem::Context& ctx) override {
    myodem::State& s = ctx.model.state();
    std::vector<double>& f = axis_ == 0 ? s.fx : axis_ == 1 ? s.fy : s.fz;
    for (myodem::Index i : elements_) f[i] += force_;
  }

 private:
  std::string set_;
  double force_;
  int axis_;
  std::vector<myodem::Index> elements_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "ConstantForce";
  d.summary = "test plugin: a constant force on every element of a set";
  d.phases = myodem::kForce;
  d.params = {
      myodem::set_param("set", "", "elements the force acts on"),
      myodem::real_param("force", "0", "N", "force on each element"),
      myodem::choice_param("axis", "z", {"x", "y", "z"}, "direction of the force"),
  };
  d.create = [](const myodem::Params& p) { return std::make_unique<ConstantForce>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(constant_force) { registry.add(descriptor()); }
