// BuildPennateMTC: the pennate muscle-tendon complex of Roux et al. (Figure 4
// right, Figures 5, 9, 10): two tendons with aponeuroses and finger-like
// insertions, fibers at the pennation angle, an epimysium sheath. The
// geometry is pennate_layout.h; this file turns it into spheres, bonds, sets
// and fibers of a Model. See README.md.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "myodem/plugin.h"
#include "pennate_layout.h"

namespace {

using myodem::Context;
using myodem::Index;
using myodem::Model;
using myodem::Params;
namespace pennate = myodem::pennate;

struct Densities {
  double muscle = 1060.0, tendon = 1120.0, epimysium = 1120.0;  // kg/m^3
};

int small_int(const Params& p, const std::string& name, long long lo, long long hi) {
  const long long v = p.integer(name);
  if (v < lo || v > hi)
    throw myodem::ParamError(name, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                       "], got " + std::to_string(v));
  return static_cast<int>(v);
}

pennate::Config parse(const Params& p) {
  pennate::Config c;
  c.fibers = p.integer("fibers");
  if (c.fibers < 1 || c.fibers > 1000000)
    throw myodem::ParamError("fibers", "must be in [1, 1000000], got " + std::to_string(c.fibers));
  c.pennation_angle_deg = p.real("pennation_angle");
  c.element_radius = p.positive("element_radius");
  c.muscle_length = p.positive("muscle_length");
  c.muscle_width = p.positive("muscle_width");
  c.tendon_length = p.positive("tendon_length");
  c.tendon_width = p.positive("tendon_width");
  c.layers = small_int(p, "layers", 0, 100000);
  c.aponeurosis_layers = small_int(p, "aponeurosis_layers", 1, 1000);
  c.finger_length = small_int(p, "finger_length", 0, 1000);
  c.ecm_cutoff = p.real("ecm_cutoff");
  c.ecm_axial_cutoff = p.real("ecm_axial_cutoff");
  c.ecm_axial_angle_deg = p.real("ecm_axial_angle");
  c.link_cutoff = p.real("link_cutoff");
  c.structured_numbering = p.text("numbering") == "structured";
  c.numbering_slabs = small_int(p, "numbering_slabs", 1, 4);
  return c;
}

class BuildPennateMTC final : public myodem::Plugin {
 public:
  explicit BuildPennateMTC(const Params& p) : config_(parse(p)) {
    densities_.muscle = p.positive("muscle_density");
    densities_.tendon = p.positive("tendon_density");
    densities_.epimysium = p.positive("epimysium_density");
    // the analytic checks, before anything runs
    try {
      plan_ = pennate::make_plan(config_);
    } catch (const pennate::LayoutError& e) {
      throw myodem::ParamError(e.param(), e.what());
    }
    // the model must not grow past 32-bit indices (a rough upper bound)
    const double per_fiber = plan_.chain_elements * 3.0 + 64.0;
    if (per_fiber * static_cast<double>(config_.fibers) > 2.0e9)
      throw myodem::ParamError("fibers", "the model would not fit 32-bit element indices");
  }

  void declare(myodem::Declarations& d) const override {
    for (const char* set : {"tendon_bottom", "tendon_top", "tendon", "tendon_bottom_whole", "tendon_top_whole",
                            "fibers", "fiber_ends_bottom", "fiber_ends_top", "epimysium", "mtj"})
      d.creates_set(set);
    for (long long k = 0; k < config_.fibers; ++k) d.creates_set("fiber_" + std::to_string(k));
    for (const char* family : pennate::kFamilyNames) d.creates_family(family);
  }

  void build(Context& ctx) override {
    pennate::Layout layout;
    try {
      layout = pennate::make_layout(config_);
    } catch (const pennate::LayoutError& e) {
      throw myodem::ParamError(e.param(), e.what());
    } catch (const std::exception& e) {
      throw myodem::Error(std::string("the layout failed: ") + e.what());
    }
    Model& model = ctx.model;
    const std::uint8_t materials[3] = {model.material("muscle", densities_.muscle),
                                       model.material("tendon", densities_.tendon),
                                       model.material("epimysium", densities_.epimysium)};
    const Index base = static_cast<Index>(model.element_count());
    const std::size_t n = layout.size();
    std::vector<Index> tendon, fibers, epimysium, tendon_side[2];
    for (std::size_t e = 0; e < n; ++e) {
      const Index id = model.add_sphere(layout.x[e], layout.y[e], layout.z[e], config_.element_radius,
                                        materials[layout.role[e]]);
      (layout.role[e] == pennate::kMuscle ? fibers : layout.role[e] == pennate::kTendon ? tendon : epimysium)
          .push_back(id);
      if (layout.role[e] == pennate::kTendon) tendon_side[layout.side[e] == 1 ? 1 : 0].push_back(id);
    }

    std::vector<std::uint8_t> in_mtj(n, 0);
    for (int f = 0; f < pennate::kFamilyCount; ++f) {
      const std::string name = pennate::kFamilyNames[f];
      model.bond_family(name);  // exists even if empty
      const pennate::Family& fam = layout.families[f];
      for (std::size_t b = 0; b < fam.size(); ++b) {
        model.add_bond(name, base + fam.first[b], base + fam.second[b]);
        if (f == pennate::kMtj) in_mtj[fam.first[b]] = in_mtj[fam.second[b]] = 1;
      }
    }
    std::vector<Index> mtj;
    for (std::size_t e = 0; e < n; ++e)
      if (in_mtj[e]) mtj.push_back(base + static_cast<Index>(e));

    auto shifted = [&](const std::vector<std::uint32_t>& v) {
      std::vector<Index> out(v.size());
      for (std::size_t k = 0; k < v.size(); ++k) out[k] = base + v[k];
      return out;
    };
    model.define_set("tendon_bottom", shifted(layout.grip_bottom));
    model.define_set("tendon_top", shifted(layout.grip_top));
    model.define_set("tendon", std::move(tendon));
    model.define_set("tendon_bottom_whole", std::move(tendon_side[0]));
    model.define_set("tendon_top_whole", std::move(tendon_side[1]));
    model.define_set("fibers", std::move(fibers));
    model.define_set("epimysium", std::move(epimysium));
    model.define_set("mtj", std::move(mtj));
    const std::size_t fibers_before = model.fibers().size();
    for (std::size_t k = 0; k < layout.fibers.size(); ++k) {
      std::vector<Index> chain = shifted(layout.fibers[k]);
      model.define_set("fiber_" + std::to_string(k), chain);
      model.add_fiber(std::move(chain));
    }
    myodem::define_fiber_end_sets(model, "fiber_ends_bottom", "fiber_ends_top", fibers_before);
  }

 private:
  pennate::Config config_;
  pennate::Plan plan_;
  Densities densities_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "BuildPennateMTC";
  d.summary = "pennate muscle-tendon complex: tendons with aponeuroses and finger-like MTJ, "
              "fibers at the pennation angle, epimysium (Figure 4 right)";
  d.doc =
      "Builds the pennate MTC of Roux et al. along z: a bottom tendon whose free part "
      "(tendon_length x tendon_width) continues as an aponeurosis up the -x side of the muscle "
      "and as a wedge under the first fibers, the same top tendon turned by 180 degrees, and "
      "'fibers' straight fibers (chains of spheres 2*element_radius apart) at pennation_angle "
      "to z between the two aponeuroses, in layers along y. In a checkerboard of the fiber "
      "cross-section the chain ends are tendon fingers (finger_length elements) between which "
      "the other fibers end. An epimysium sheet covers both y faces and a row of elements both "
      "oblique faces. Bond families: fiber, tendon (lattice and fingers, within sqrt(2) "
      "spacing; also the paper's tendon fiber-fiber links), mtj, ecm, ecm_axial (ECM pairs "
      "within ecm_axial_angle of the fiber direction), epimysium, tendon_epimysium. Sets: "
      "tendon_bottom, tendon_top (the end rows, grips), tendon, fibers, epimysium, mtj, "
      "fiber_<k>; each fiber is registered bottom to top. Refuses an angle that leaves no "
      "fiber, a count that does not fit, a tendon wider than the muscle, too large elements.";
  d.phases = myodem::phases_of<BuildPennateMTC>();
  d.params = {
      myodem::int_param("fibers", "400", "number of muscle fibers, realised exactly (or refused)"),
      myodem::real_param("pennation_angle", "20", "deg", "angle of the fibers to the MTC axis z, in (0, 90)"),
      myodem::real_param("element_radius", "0.3e-3", "m", "radius of every sphere; elements are 2*element_radius apart"),
      myodem::real_param("muscle_length", "0.134", "m", "length of the muscle belly along z"),
      myodem::real_param("muscle_width", "0.0121", "m", "width of the muscle belly along x"),
      myodem::real_param("tendon_length", "0.0134", "m", "length of the free part of each tendon, outside the muscle"),
      myodem::real_param("tendon_width", "0.0067", "m", "width of the tendons along x (<= muscle_width)"),
      myodem::int_param("layers", "0",
                        "fiber layers along y; 0 = auto: the fewest that hold the fibers (at least 2), made equal when "
                        "that keeps 3/4 of the fibers per layer"),
      myodem::int_param("aponeurosis_layers", "2", "thickness of each aponeurosis, in lattice columns (>= 1)"),
      myodem::int_param("finger_length", "2",
                        "tendon elements of each finger-like insertion (checkerboard of the fibers); 0 = none"),
      myodem::real_param("ecm_cutoff", "1.75", "1",
                         "ECM pairs of elements of different fibers closer than this x 2*element_radius, in [1, 3]"),
      myodem::real_param("ecm_axial_cutoff", "2.25", "1",
                         "reach of the ECM pairs within ecm_axial_angle of the fiber direction, x 2*element_radius, in [1, 4]"),
      myodem::real_param("ecm_axial_angle", "30", "deg",
                         "ECM pairs closer than this to the fiber direction go to family ecm_axial"),
      myodem::real_param("link_cutoff", "1.5", "1",
                         "reach of the mtj, epimysium and tendon_epimysium links, x 2*element_radius, in [1.2, 3]"),
      myodem::choice_param("numbering", "morton", {"morton", "structured"},
                           "element order: morton (a Morton curve of the cells) or structured (each layer's "
                           "chains one after the other, each bottom to top, then the tendon lattices row by "
                           "row, then the epimysium: most springs join e to e + a constant, which BondSpring "
                           "runs as stencil spans, a step about 1.7x faster at the paper's resolution)"),
      myodem::int_param("numbering_slabs", "1",
                        "with numbering=\"structured\": the layers in this many slabs of consecutive layers (1-4), "
                        "numbered one after the other; as many as --threads, so that each thread's element range "
                        "holds its share of every spring family"),
      myodem::real_param("muscle_density", "1060", "kg/m^3", "density of material 'muscle' (fiber elements)"),
      myodem::real_param("tendon_density", "1120", "kg/m^3", "density of material 'tendon' (tendons, fingers)"),
      myodem::real_param("epimysium_density", "1120", "kg/m^3", "density of material 'epimysium'"),
  };
  d.create = [](const Params& p) { return std::make_unique<BuildPennateMTC>(p); };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(build_pennate_mtc) { registry.add(descriptor()); }
