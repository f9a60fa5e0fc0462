// BuildLattice: a cubic lattice of spheres bonded to their face and edge
// neighbours. See README.md.
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "lattice_grid.h"
#include "myodem/plugin.h"

namespace {

using myodem::Index;

struct LatticeConfig {
  int nx = 25, ny = 20, nz = 20;  // elements along x, y, z
  double spacing_m = 1e-3;        // distance between lattice points (m)
  double radius_m = 0.5e-3;       // sphere radius (m)
  double density = 1000.0;        // kg/m^3
  std::string family = "lattice";
  bool morton = false;            // number elements along a Z-order curve
};

int read_count(const myodem::Params& p, const std::string& name) {
  const long long v = p.integer(name);
  if (v < 1 || v >= (1LL << 21))
    throw myodem::ParamError(name, "must be in [1, 2097151], got " +
                                       std::to_string(v));
  return static_cast<int>(v);
}

LatticeConfig parse(const myodem::Params& p) {
  LatticeConfig c;
  c.nx = read_count(p, "nx");
  c.ny = read_count(p, "ny");
  c.nz = read_count(p, "nz");
  const long long n = 1LL * c.nx * c.ny * c.nz;
  if (n > 0xffffffffLL)
    throw myodem::ParamError("nx", "nx*ny*nz = " + std::to_string(n) +
                                       " elements does not fit 32-bit indices");
  c.spacing_m = p.positive("spacing");
  const double r = p.non_negative("element_radius");
  c.radius_m = r > 0.0 ? r : 0.5 * c.spacing_m;
  c.density = p.positive("density");
  c.family = p.text("family");
  if (c.family.empty()) throw myodem::ParamError("family", "must not be empty");
  c.morton = p.text("renumber") == "morton";
  return c;
}

class BuildLattice final : public myodem::Plugin {
 public:
  explicit BuildLattice(const myodem::Params& p) : config_(parse(p)) {}

  void declare(myodem::Declarations& d) const override {
    d.creates_set("bottom");
    d.creates_set("top");
    d.creates_set("all");
    d.creates_family(config_.family);
  }

  void build(myodem::Context& ctx) override {
    const LatticeConfig& c = config_;
    myodem::Model& model = ctx.model;
    const myodem::lattice::Grid grid =
        myodem::lattice::make_grid(c.nx, c.ny, c.nz, c.morton);
    const std::uint8_t material = model.material("lattice", c.density);

    // elements, in the chosen order; their indices start at `base`
    const Index base = static_cast<Index>(model.element_count());
    std::vector<Index> bottom, top, all;
    all.reserve(grid.size());
    for (std::size_t e = 0; e < grid.size(); ++e) {
      const std::uint32_t g = grid.order[e];
      const int i = grid.i_of(g), j = grid.j_of(g), k = grid.k_of(g);
      const Index id = model.add_sphere(i * c.spacing_m, j * c.spacing_m,
                                        k * c.spacing_m, c.radius_m, material);
      all.push_back(id);
      if (k == 0) bottom.push_back(id);
      if (k == c.nz - 1) top.push_back(id);
    }

    // bonds, sorted by first element
    model.bond_family(c.family);  // exists even for a 1x1x1 lattice
    for (std::size_t b = 0; b < grid.first.size(); ++b)
      model.add_bond(c.family, base + grid.first[b], base + grid.second[b]);

    model.define_set("bottom", std::move(bottom));
    model.define_set("top", std::move(top));
    model.define_set("all", std::move(all));
  }

 private:
  LatticeConfig config_;
};

myodem::PluginDescriptor descriptor() {
  myodem::PluginDescriptor d;
  d.name = "BuildLattice";
  d.summary = "Cubic lattice of spheres bonded to their 6 face and 12 edge neighbours";
  d.doc =
      "Builds nx*ny*nz spheres of material 'lattice' at the points (i, j, k)*spacing "
      "and one bond (rest length = distance when built) from each element to each "
      "neighbour within sqrt(2)*spacing: 6 face neighbours at spacing and 12 edge "
      "neighbours at sqrt(2)*spacing, each bond once, in the bond family `family`. "
      "The default 25x20x20 lattice has 10,000 elements and 83,130 bonds. "
      "renumber=\"morton\" numbers the elements along a Morton (Z-order) curve "
      "for memory locality; bonds are always sorted by their first element. "
      "Defines the sets 'bottom' (k = 0), 'top' (k = nz-1) and 'all'.";
  d.phases = myodem::phases_of<BuildLattice>();
  d.params = {
      myodem::int_param("nx", "25", "number of elements along x"),
      myodem::int_param("ny", "20", "number of elements along y"),
      myodem::int_param("nz", "20", "number of elements along z"),
      myodem::real_param("spacing", "1e-3", "m", "distance between neighbouring lattice points"),
      myodem::real_param("element_radius", "0", "m",
                         "sphere radius; 0 means 0.5*spacing (touching spheres)"),
      myodem::real_param("density", "1000", "kg/m^3", "density of material 'lattice'"),
      myodem::string_param("family", "lattice", "bond family the springs are added to"),
      myodem::choice_param("renumber", "none", {"none", "morton"},
                           "element numbering: natural (x fastest, then y, z) "
                           "or along a Morton Z-order curve"),
  };
  d.create = [](const myodem::Params& p) -> std::unique_ptr<myodem::Plugin> {
    return std::make_unique<BuildLattice>(p);
  };
  return d;
}

}  // namespace

MYODEM_PLUGIN_LIBRARY(build_lattice) { registry.add(descriptor()); }
