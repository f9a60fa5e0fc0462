// PennationSensor: the angle between each fiber's end-to-end direction and
// the axis of the muscle-tendon complex, published as quantities (mean, min,
// max, and the initial mean) computed when read: no work per time step.
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "myodem/plugin.h"

namespace {

using myodem::Context;
using myodem::Index;
using myodem::Model;
using myodem::Params;

constexpr double kDegreesPerRadian = 57.295779513082320876798154814105;

struct PennationSensorConfig {
  std::string name = "pennation";  // prefix of the published quantities
  int axis = 2;                    // 0 x, 1 y, 2 z
};

struct AngleStats {
  double mean = 0.0, min = 0.0, max = 0.0;  // deg
};

// Reads the model only: the fibers' end elements, resolved at init.
struct FiberAngles {
  const Model* model = nullptr;
  int axis = 2;
  std::vector<Index> first, last;

  // angle (deg, in [0, 90]) between the line first -> last and the axis; the
  // sign of the direction does not matter. atan2 of the perpendicular and
  // axial parts is accurate near 0 and 90 deg, where acos is not.
  // (`built`: in the model as built, State::x0, instead of now)
  double angle(std::size_t f, bool built = false) const {
    const myodem::State& s = model->state();
    const auto& x = built ? s.x0 : s.px;
    const auto& y = built ? s.y0 : s.py;
    const auto& z = built ? s.z0 : s.pz;
    const double d[3] = {x[last[f]] - x[first[f]], y[last[f]] - y[first[f]], z[last[f]] - z[first[f]]};
    const double along = std::fabs(d[axis]);
    const double a = d[(axis + 1) % 3], b = d[(axis + 2) % 3];
    const double across = std::sqrt(a * a + b * b);
    return std::atan2(across, along) * kDegreesPerRadian;
  }

  AngleStats stats(bool built = false) const {
    AngleStats out;
    out.min = INFINITY;
    out.max = -INFINITY;
    double sum = 0.0;
    for (std::size_t f = 0; f < first.size(); ++f) {
      const double a = angle(f, built);
      sum += a;
      out.min = std::min(out.min, a);
      out.max = std::max(out.max, a);
    }
    out.mean = sum / static_cast<double>(first.size());
    return out;
  }
};

class PennationSensor final : public myodem::Plugin {
 public:
  explicit PennationSensor(const Params& p) {
    config_.name = p.text("name");
    if (config_.name.empty()) throw myodem::ParamError("name", "must not be empty");
    const std::string& axis = p.text("axis");
    config_.axis = axis == "x" ? 0 : axis == "y" ? 1 : 2;
  }

  void declare(myodem::Declarations& d) const override {
    for (const char* q : {".mean_angle", ".min_angle", ".max_angle", ".initial_mean_angle"})
      d.publishes(config_.name + q);
  }

  void init(Context& ctx) override {
    const Model& model = ctx.model;
    const auto& fibers = model.fibers();
    if (fibers.empty())
      throw myodem::Error(
          "the model has no fibers (Model::fibers is empty): build them first, "
          "e.g. with BuildFiber (BuildLattice registers none)");
    auto angles = std::make_shared<FiberAngles>();
    angles->model = &model;
    angles->axis = config_.axis;
    const myodem::State& s = model.state();
    for (std::size_t f = 0; f < fibers.size(); ++f) {
      const auto& chain = fibers[f];
      if (chain.size() < 2)
        throw myodem::Error("fiber " + std::to_string(f) + " has " +
                            std::to_string(chain.size()) + " element(s); a direction needs two");
      const Index a = chain.front(), b = chain.back();
      const double dx = s.px[b] - s.px[a], dy = s.py[b] - s.py[a], dz = s.pz[b] - s.pz[a];
      if (!(dx * dx + dy * dy + dz * dz > 0))
        throw myodem::Error("fiber " + std::to_string(f) +
                            " has coincident end elements (" + std::to_string(a) + " and " +
                            std::to_string(b) + "): no direction");
      angles->first.push_back(a);
      angles->last.push_back(b);
    }
    // as built: the same as now, unless the run starts from a saved state
    const double initial = angles->stats(true).mean;
    std::shared_ptr<const FiberAngles> shared = angles;
    const std::string axis(1, "xyz"[config_.axis]);
    const std::string count = std::to_string(fibers.size());
    ctx.model.publish({config_.name + ".mean_angle", "deg",
                       "mean angle between the " + count + " fibers (end to end) and the " + axis +
                           " axis (PennationSensor)",
                       [shared] { return shared->stats().mean; }});
    ctx.model.publish({config_.name + ".min_angle", "deg",
                       "smallest fiber angle to the " + axis + " axis (PennationSensor)",
                       [shared] { return shared->stats().min; }});
    ctx.model.publish({config_.name + ".max_angle", "deg",
                       "largest fiber angle to the " + axis + " axis (PennationSensor)",
                       [shared] { return shared->stats().max; }});
    ctx.model.publish({config_.name + ".initial_mean_angle", "deg",
                       "mean fiber angle to the " + axis + " axis in the model as built (PennationSensor)",
                       [initial] { return initial; }});
  }

 private:
  PennationSensorConfig config_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "PennationSensor";
  d.summary = "fiber angles to the MTC axis (pennation), as quantities";
  d.doc =
      "For each fiber of the model (Model::fibers, built e.g. by BuildFiber), "
      "the angle between its end-to-end direction (first to last element) and "
      "the axis, in degrees in [0, 90] (the direction's sign does not "
      "matter). Publishes <name>.mean_angle, <name>.min_angle, "
      "<name>.max_angle, computed when read (a ForceSensor samples them, "
      "nothing is done per time step), and <name>.initial_mean_angle, the "
      "mean in the model as built (State::x0). A model without fibers is an error.";
  d.phases = myodem::phases_of<PennationSensor>();
  d.params = {
      myodem::string_param("name", "pennation", "prefix of the published quantities"),
      myodem::choice_param("axis", "z", {"x", "y", "z"}, "axis of the muscle-tendon complex"),
  };
  d.create = [](const Params& p) { return std::make_unique<PennationSensor>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(pennationsensor) { registry.add(descriptor()); }
