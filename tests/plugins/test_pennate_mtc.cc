// BuildPennateMTC through the host: a build step and one 1e-6 s time step
// with a BondSpring on every family, at a coarse resolution for 10, 20, 30
// and 40 degrees (the checks of the geometry), at the default resolution
// (400 fibers, 20 degrees: the counts of the README), and with impossible
// parameters (refused, naming the parameter).
//
// Coarse setting: element_radius = 1 mm (spacing 2 mm), 24 fibers,
// aponeurosis_layers = 1, finger_length = 1: 850 to 1470 elements.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "BondSpring/packed_spring_kernel.h"
#include "BuildPennateMTC/pennate_layout.h"
#include "test_support.h"

namespace myodem {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kMuscleLength = 0.134, kMuscleWidth = 0.0121;
constexpr double kTendonLength = 0.0134, kTendonWidth = 0.0067;
// two elements may overlap by at most this fraction of the sum of their radii
constexpr double kMaxOverlap = 1e-6;

const char* const kFamilies[] = {"fiber", "ecm", "ecm_axial", "tendon", "mtj", "epimysium", "tendon_epimysium"};
const char* const kSets[] = {"tendon_bottom", "tendon_top", "tendon", "tendon_bottom_whole", "tendon_top_whole",
                             "fibers", "fiber_ends_bottom", "fiber_ends_top", "epimysium", "mtj"};

// The experiment: the paper's moduli; the epimysium's is not in the paper
// (a placeholder here, the test does not depend on it).
const char* const kExperiment = R"(<?xml version="1.0" encoding="UTF-8"?>
<Experiment format="1" name="pennate_mtc" out_dir="runs">
  <Param name="fibers" value="400"/>
  <Param name="angle" value="20"/>
  <Param name="radius" value="0.3e-3"/>
  <Param name="apo" value="2"/>
  <Param name="finger" value="2"/>
  <Param name="tendon_width" value="0.0067"/>
  <Param name="layers" value="0"/>
  <Step label="build">
    <BuildPennateMTC fibers="${fibers}" pennation_angle="${angle}" element_radius="${radius}"
                     aponeurosis_layers="${apo}" finger_length="${finger}"
                     tendon_width="${tendon_width}" layers="${layers}"/>
  </Step>
  <BondSpring family="fiber" young_modulus="37.44e3" compression_ratio="1e-3"/>
  <BondSpring family="tendon" young_modulus="800e6"/>
  <BondSpring family="mtj" young_modulus="400e6"/>
  <BondSpring family="ecm" young_modulus="0.1e6" compression_ratio="10"/>
  <BondSpring family="ecm_axial" young_modulus="0.1e6"/>
  <BondSpring family="epimysium" young_modulus="0.1e6"/>
  <BondSpring family="tendon_epimysium" young_modulus="800e6"/>
  <Step label="run" duration="1e-6"/>
</Experiment>
)";

std::map<std::string, std::string> coarse(double angle) {
  return {{"fibers", "24"}, {"angle", std::to_string(angle)}, {"radius", "1e-3"}, {"apo", "1"}, {"finger", "1"}};
}

class PennateMTC : public ::testing::Test {
 protected:
  test::TempDir dir{"pennate"};
  std::filesystem::path xml() {
    const auto file = dir / "pennate.xml";
    if (!std::filesystem::exists(file)) test::write_text(file, kExperiment);
    return file;
  }
  test::Run run(const std::map<std::string, std::string>& overrides) {
    return test::run_experiment(xml(), overrides, dir / ("run" + std::to_string(runs_++)));
  }
  // the attribute an impossible configuration is refused for
  std::string refused(const std::map<std::string, std::string>& overrides) {
    try {
      load_experiment(xml(), overrides, test::registry());
    } catch (const InputError& e) {
      EXPECT_EQ(e.element(), "BuildPennateMTC") << e.what();
      return e.attribute();
    }
    ADD_FAILURE() << "not refused";
    return "";
  }

 private:
  int runs_ = 0;
};

struct Extent {
  double lo = INFINITY, hi = -INFINITY;
  void add(double v, double r) {
    lo = std::min(lo, v - r);
    hi = std::max(hi, v + r);
  }
  double size() const { return hi - lo; }
};

std::size_t total_bonds(const Model& model) {
  std::size_t n = 0;
  for (const char* f : kFamilies) n += model.find_bond_family(f).size();
  return n;
}

// smallest distance between two element surfaces, relative to the sum of
// their radii (negative: overlap), over all pairs (cell search)
double worst_overlap(const State& s) {
  const std::size_t n = s.size();
  const double h = 2.0 * *std::max_element(s.radius.begin(), s.radius.end());
  std::map<std::array<long, 3>, std::vector<std::size_t>> cells;
  auto cell = [&](std::size_t e) {
    return std::array<long, 3>{std::lround(std::floor(s.x0[e] / h)), std::lround(std::floor(s.y0[e] / h)),
                               std::lround(std::floor(s.z0[e] / h))};
  };
  for (std::size_t e = 0; e < n; ++e) cells[cell(e)].push_back(e);
  double worst = INFINITY;
  for (std::size_t a = 0; a < n; ++a) {
    const auto c = cell(a);
    for (long dz = -1; dz <= 1; ++dz)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
          if (it == cells.end()) continue;
          for (std::size_t b : it->second) {
            if (b <= a) continue;
            const double d = std::hypot(s.x0[b] - s.x0[a], s.y0[b] - s.y0[a], s.z0[b] - s.z0[a]);
            const double sum = s.radius[a] + s.radius[b];
            worst = std::min(worst, (d - sum) / sum);
          }
        }
  }
  return worst;
}

// number of connected parts of the graph of all bonds
std::size_t components(const Model& model) {
  std::vector<std::size_t> parent(model.element_count());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t e) {
    while (parent[e] != e) e = parent[e] = parent[parent[e]];
    return e;
  };
  std::size_t parts = parent.size();
  for (const char* name : kFamilies) {
    const BondFamily& f = model.find_bond_family(name);
    for (std::size_t b = 0; b < f.size(); ++b) {
      const std::size_t u = find(f.first[b]), v = find(f.second[b]);
      if (u != v) {
        parent[u] = v;
        --parts;
      }
    }
  }
  return parts;
}

// everything the brief asks of a built model
void check_model(Model& model, double angle_deg, double r, std::size_t fibers) {
  const State& s = model.state();
  const std::size_t n = model.element_count();
  const double spacing = 2.0 * r;

  // fibers, sets, families
  ASSERT_EQ(model.fibers().size(), fibers);
  for (const char* set : kSets) EXPECT_FALSE(model.set(set).empty()) << set;
  for (std::size_t k = 0; k < fibers; ++k) {
    const auto& chain = model.fibers()[k];
    ASSERT_GE(chain.size(), 2u) << k;
    EXPECT_EQ(model.set("fiber_" + std::to_string(k)), chain) << k;
    EXPECT_LT(s.z0[chain.front()], s.z0[chain.back()]) << "fiber " << k << " runs bottom to top";
    EXPECT_EQ(model.set("fiber_ends_bottom")[k], chain.front()) << k;
    EXPECT_EQ(model.set("fiber_ends_top")[k], chain.back()) << k;
  }
  EXPECT_EQ(model.set("fiber_ends_bottom").size(), fibers);
  EXPECT_EQ(model.set("fiber_ends_top").size(), fibers);
  for (const char* name : kFamilies) EXPECT_GT(model.find_bond_family(name).size(), 0u) << name;
  EXPECT_EQ(model.set("fibers").size(),
            std::accumulate(model.fibers().begin(), model.fibers().end(), std::size_t{0},
                            [](std::size_t a, const std::vector<Index>& f) { return a + f.size(); }));
  EXPECT_EQ(model.set("fibers").size() + model.set("tendon").size() + model.set("epimysium").size(), n);
  EXPECT_EQ(model.find_bond_family("fiber").size(), model.set("fibers").size() - fibers);
  // the two whole tendons (free part, aponeurosis, wedge, fingers) split the
  // tendon elements; each holds its grip, and no tendon bond joins them
  {
    std::vector<int> side(n, -1);
    for (int k = 0; k < 2; ++k)
      for (Index e : model.set(k == 0 ? "tendon_bottom_whole" : "tendon_top_whole")) {
        EXPECT_EQ(side[e], -1) << "element " << e << " in both whole tendons";
        side[e] = k;
      }
    std::size_t tendon_elements = 0;
    for (Index e : model.set("tendon")) {
      EXPECT_NE(side[e], -1) << "tendon element " << e << " in neither whole tendon";
      ++tendon_elements;
    }
    EXPECT_EQ(model.set("tendon_bottom_whole").size() + model.set("tendon_top_whole").size(), tendon_elements);
    for (Index e : model.set("tendon_bottom")) EXPECT_EQ(side[e], 0);
    for (Index e : model.set("tendon_top")) EXPECT_EQ(side[e], 1);
    const BondFamily& tendon = model.find_bond_family("tendon");
    for (std::size_t b = 0; b < tendon.size(); ++b)
      EXPECT_EQ(side[tendon.first[b]], side[tendon.second[b]]) << "tendon bond " << b << " joins the two tendons";
  }

  // overall dimensions, within one element size
  Extent all_z, muscle_x, muscle_z, bottom_x, top_x;
  for (std::size_t e = 0; e < n; ++e) {
    all_z.add(s.z0[e], s.radius[e]);
    if (s.z0[e] >= 0.0 && s.z0[e] <= kMuscleLength) {
      muscle_x.add(s.x0[e], s.radius[e]);
      muscle_z.add(s.z0[e], s.radius[e]);
    } else {
      (s.z0[e] < 0.0 ? bottom_x : top_x).add(s.x0[e], s.radius[e]);
    }
  }
  EXPECT_NEAR(all_z.lo, -kTendonLength, spacing);
  EXPECT_NEAR(all_z.hi, kMuscleLength + kTendonLength, spacing);
  EXPECT_NEAR(all_z.size(), kMuscleLength + 2 * kTendonLength, spacing);
  EXPECT_NEAR(muscle_z.size(), kMuscleLength, spacing);
  EXPECT_NEAR(muscle_x.size(), kMuscleWidth, spacing);
  EXPECT_NEAR(bottom_x.size(), kTendonWidth, spacing);  // the free tendons
  EXPECT_NEAR(top_x.size(), kTendonWidth, spacing);
  EXPECT_NEAR(bottom_x.lo, -0.5 * kMuscleWidth, 1e-12);  // on opposite sides
  EXPECT_NEAR(top_x.hi, 0.5 * kMuscleWidth, 1e-12);
  // the grips are the end rows
  for (Index e : model.set("tendon_bottom")) EXPECT_NEAR(s.z0[e] - s.radius[e], all_z.lo, 1e-12);
  for (Index e : model.set("tendon_top")) EXPECT_NEAR(s.z0[e] + s.radius[e], all_z.hi, 1e-12);

  // built fiber angle: end-to-end direction against z; the fibers are
  // straight chains along d, so each is at the nominal angle to rounding
  // (measured at most 8e-14 deg; README: 1e-9 deg)
  double sum = 0.0, worst = 0.0;
  for (const auto& chain : model.fibers()) {
    const double dx = s.x0[chain.back()] - s.x0[chain.front()], dy = s.y0[chain.back()] - s.y0[chain.front()],
                 dz = s.z0[chain.back()] - s.z0[chain.front()];
    const double angle = std::atan2(std::hypot(dx, dy), dz) * 180.0 / kPi;
    sum += angle;
    worst = std::max(worst, std::fabs(angle - angle_deg));
  }
  EXPECT_LE(worst, 1e-9) << "the fiber farthest from " << angle_deg << " deg (mean " << sum / fibers << " deg)";

  // no overlap, one connected graph
  EXPECT_GE(worst_overlap(s), -kMaxOverlap);
  EXPECT_EQ(components(model), 1u);

  // the bonds are what their family says
  const double d[3] = {std::sin(angle_deg * kPi / 180), 0.0, std::cos(angle_deg * kPi / 180)};
  auto cosine = [&](Index a, Index b) {
    const double v[3] = {s.x0[b] - s.x0[a], s.y0[b] - s.y0[a], s.z0[b] - s.z0[a]};
    return std::fabs(v[0] * d[0] + v[1] * d[1] + v[2] * d[2]) / std::hypot(v[0], v[1], v[2]);
  };
  const double cos30 = std::cos(30.0 * kPi / 180);
  std::vector<int> fiber_of(n, -1);
  for (std::size_t k = 0; k < fibers; ++k)
    for (Index e : model.fibers()[k]) fiber_of[e] = static_cast<int>(k);
  const BondFamily& ecm = model.find_bond_family("ecm");
  for (std::size_t b = 0; b < ecm.size(); ++b) {
    EXPECT_LT(cosine(ecm.first[b], ecm.second[b]), cos30);
    EXPECT_NE(fiber_of[ecm.first[b]], fiber_of[ecm.second[b]]);
    EXPECT_GE(fiber_of[ecm.first[b]], 0);
  }
  const BondFamily& axial = model.find_bond_family("ecm_axial");
  for (std::size_t b = 0; b < axial.size(); ++b) {
    EXPECT_GE(cosine(axial.first[b], axial.second[b]), cos30);
    EXPECT_NE(fiber_of[axial.first[b]], fiber_of[axial.second[b]]);
  }
  const BondFamily& tendon = model.find_bond_family("tendon");
  for (std::size_t b = 0; b < tendon.size(); ++b) EXPECT_LE(tendon.rest_length[b], 1.6 * spacing);
  // an mtj bond joins a fiber's end element to a tendon element
  std::vector<char> is_tendon(n, 0), is_end(n, 0);
  for (Index e : model.set("tendon")) is_tendon[e] = 1;
  for (const auto& chain : model.fibers()) is_end[chain.front()] = is_end[chain.back()] = 1;
  const BondFamily& mtj = model.find_bond_family("mtj");
  for (std::size_t b = 0; b < mtj.size(); ++b)
    EXPECT_TRUE((is_end[mtj.first[b]] && is_tendon[mtj.second[b]]) ||
                (is_end[mtj.second[b]] && is_tendon[mtj.first[b]]));
}

class PennateMTCAngle : public PennateMTC, public ::testing::WithParamInterface<double> {};

TEST_P(PennateMTCAngle, CoarseModelHasTheGeometryAndTheBondsOfThePaper) {
  const double angle = GetParam();
  auto r = run(coarse(angle));
  ASSERT_EQ(r.record().status, "completed") << r.record().message;
  check_model(r.model(), angle, 1e-3, 24);
  EXPECT_GT(r.model().element_count(), 300u);
  EXPECT_LT(r.model().element_count(), 2000u);
}

INSTANTIATE_TEST_SUITE_P(Angles, PennateMTCAngle, ::testing::Values(10.0, 20.0, 30.0, 40.0),
                         [](const auto& angle) { return std::to_string(static_cast<int>(angle.param)) + "deg"; });

// fibers per layer, by increasing y: a layer is the fibers whose elements
// share one y (layers at y = (l - (n_y - 1)/2) s, so keyed by y in half
// spacings); every element of a fiber must be at its first element's y
std::vector<std::size_t> fibers_per_layer(const Model& model, double spacing) {
  const State& s = model.state();
  std::map<long, std::size_t> layers;
  for (const auto& chain : model.fibers()) {
    for (Index e : chain) EXPECT_NEAR(s.y0[e], s.y0[chain.front()], 1e-12) << "a fiber leaves its layer";
    ++layers[std::lround(2.0 * s.y0[chain.front()] / spacing)];
  }
  std::vector<std::size_t> counts;
  long previous = 0;
  for (const auto& [key, count] : layers) {
    if (!counts.empty()) EXPECT_EQ(key - previous, 2) << "layers one spacing apart";
    previous = key;
    counts.push_back(count);
  }
  return counts;
}

TEST_F(PennateMTC, UnequalLayersAndAnExplicitLayerCount) {
  // 23 fibers (a prime) at 20 degrees: 2 layers of 12 and 11, the first
  // (lowest y) with the one fiber more
  auto a = run({{"fibers", "23"}, {"angle", "20"}, {"radius", "1e-3"}, {"apo", "1"}, {"finger", "1"}});
  ASSERT_EQ(a.record().status, "completed") << a.record().message;
  check_model(a.model(), 20, 1e-3, 23);
  EXPECT_EQ(fibers_per_layer(a.model(), 2e-3), (std::vector<std::size_t>{12, 11}));
  // the same 24 fibers of the coarse model in 3 layers of 8 (with layers
  // ignored: the auto 2 x 12 of the README's coarse table)
  auto b = run({{"fibers", "24"}, {"angle", "30"}, {"radius", "1e-3"}, {"apo", "1"}, {"finger", "1"}, {"layers", "3"}});
  ASSERT_EQ(b.record().status, "completed") << b.record().message;
  check_model(b.model(), 30, 1e-3, 24);
  EXPECT_EQ(fibers_per_layer(b.model(), 2e-3), (std::vector<std::size_t>{8, 8, 8}));
}

TEST_F(PennateMTC, DefaultModelHas400FibersAtTwentyDegrees) {
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run({});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.record().status, "completed") << r.record().message;
  Model& model = r.model();
  EXPECT_LT(seconds, 10.0);
  // the counts of README.md (8 layers of 50 fibers)
  EXPECT_EQ(model.fibers().size(), 400u);
  EXPECT_EQ(model.element_count(), 35672u);
  EXPECT_EQ(model.set("fibers").size(), 17200u);
  EXPECT_EQ(model.set("tendon").size(), 11792u);
  EXPECT_EQ(model.set("epimysium").size(), 6680u);
  EXPECT_EQ(model.set("tendon_bottom").size(), 88u);
  EXPECT_EQ(model.find_bond_family("fiber").size(), 16800u);
  EXPECT_EQ(model.find_bond_family("tendon").size(), 75602u);
  EXPECT_EQ(model.find_bond_family("mtj").size(), 3198u);
  EXPECT_EQ(model.find_bond_family("ecm").size(), 128212u);
  EXPECT_EQ(model.find_bond_family("ecm_axial").size(), 28700u);
  EXPECT_EQ(model.find_bond_family("epimysium").size(), 33678u);
  EXPECT_EQ(model.find_bond_family("tendon_epimysium").size(), 7968u);
  EXPECT_EQ(total_bonds(model), 294158u);
  // fibers of 41 (fingers at both ends) or 45 elements
  for (const auto& chain : model.fibers()) EXPECT_TRUE(chain.size() == 41 || chain.size() == 45) << chain.size();
  EXPECT_EQ(components(model), 1u);
}

// The structured numbering: the Morton-numbered model's elements (the same
// coordinates, roles, sides, fingers, fibers element by element, grips) and
// bonds (each family's pairs) in another
// order, each fiber's elements consecutive bottom to top, and, at 100 fibers
// (r = 0.5 mm), most springs of each family but the MTJ in BondSpring's
// stencil spans (measured at 10 / 20 / 40 degrees: fiber, ECM and ECM-axial
// 99.6-100%, tendon 94.5-98.0%; with the Morton numbering 0-16% for these
// families, 0-38% for all).
TEST(PennateLayout, StructuredNumberingIsTheSameModelInStencilOrder) {
  for (double angle : {10.0, 20.0, 40.0})
  for (int slabs : {1, 2, 3}) {
    SCOPED_TRACE(angle);
    SCOPED_TRACE(slabs);
    pennate::Config c;
    c.fibers = 100;
    c.element_radius = 0.5e-3;
    c.pennation_angle_deg = angle;
    const pennate::Layout m = pennate::make_layout(c);
    if (slabs > m.plan.layers) continue;  // refused (the next test): 2 layers at 40 degrees
    c.structured_numbering = true;
    c.numbering_slabs = slabs;
    const pennate::Layout s = pennate::make_layout(c);
    ASSERT_EQ(s.size(), m.size());
    std::map<std::array<double, 3>, std::uint32_t> at;
    for (std::uint32_t e = 0; e < m.size(); ++e) at[{m.x[e], m.y[e], m.z[e]}] = e;
    ASSERT_EQ(at.size(), m.size());
    std::vector<std::uint32_t> to_m(s.size());
    for (std::uint32_t e = 0; e < s.size(); ++e) {
      const auto it = at.find({s.x[e], s.y[e], s.z[e]});
      ASSERT_NE(it, at.end()) << e;
      to_m[e] = it->second;
      EXPECT_EQ(s.role[e], m.role[to_m[e]]);
      EXPECT_EQ(s.fiber[e], m.fiber[to_m[e]]);
      EXPECT_EQ(s.side[e], m.side[to_m[e]]);
      EXPECT_EQ(s.finger[e], m.finger[to_m[e]]);
    }
    // the fibers element by element, and the grips (the held end rows)
    ASSERT_EQ(s.fibers.size(), m.fibers.size());
    for (std::size_t f = 0; f < s.fibers.size(); ++f) {
      ASSERT_EQ(s.fibers[f].size(), m.fibers[f].size());
      for (std::size_t k = 0; k < s.fibers[f].size(); ++k) EXPECT_EQ(to_m[s.fibers[f][k]], m.fibers[f][k]);
    }
    for (auto grips : {&pennate::Layout::grip_bottom, &pennate::Layout::grip_top}) {
      std::vector<std::uint32_t> mapped;
      for (std::uint32_t e : s.*grips) mapped.push_back(to_m[e]);
      std::sort(mapped.begin(), mapped.end());
      EXPECT_EQ(mapped, m.*grips);
    }
    for (int f = 0; f < pennate::kFamilyCount; ++f) {
      SCOPED_TRACE(pennate::kFamilyNames[f]);
      std::vector<std::pair<std::uint32_t, std::uint32_t>> ps, pm;
      for (std::size_t b = 0; b < s.families[f].size(); ++b) {
        const std::uint32_t a = to_m[s.families[f].first[b]], z = to_m[s.families[f].second[b]];
        ps.push_back({std::min(a, z), std::max(a, z)});
      }
      for (std::size_t b = 0; b < m.families[f].size(); ++b)
        pm.push_back({m.families[f].first[b], m.families[f].second[b]});
      std::sort(ps.begin(), ps.end());
      std::sort(pm.begin(), pm.end());
      EXPECT_EQ(ps, pm);
      PackedSprings spans, morton_spans;
      const std::vector<double> ones(s.families[f].size(), 1.0);
      spans.build(s.size(), s.families[f].first, s.families[f].second, ones, ones, 1.0, 1);
      morton_spans.build(m.size(), m.families[f].first, m.families[f].second, ones, ones, 1.0, 1);
      const double share = double(spans.stencil_bonds()) / s.families[f].size();
      const double morton_share = double(morton_spans.stencil_bonds()) / m.families[f].size();
      if (f == pennate::kFiber || f == pennate::kEcm || f == pennate::kEcmAxial) EXPECT_GT(share, 0.99);
      if (f == pennate::kTendonFamily) EXPECT_GT(share, 0.9);
      if (s.families[f].size() > 10000) EXPECT_LT(morton_share, 0.5);
    }
    for (const auto& fiber : s.fibers)
      for (std::size_t k = 1; k < fiber.size(); ++k) EXPECT_EQ(fiber[k], fiber[k - 1] + 1);
    // the slabs: the layers (the distinct y of the fiber elements) cut into
    // `slabs` runs of consecutive layers, layer l in slab l slabs / layers;
    // every element of a slab (the epimysium sheets with the layer next to
    // them) numbered before every element of the next
    std::vector<double> ys;
    for (std::uint32_t e = 0; e < s.size(); ++e)
      if (s.fiber[e] >= 0) ys.push_back(s.y[e]);
    std::sort(ys.begin(), ys.end());
    ys.erase(std::unique(ys.begin(), ys.end(), [](double a, double b) { return std::fabs(a - b) < 1e-9; }), ys.end());
    const long long layers = static_cast<long long>(ys.size());
    ASSERT_EQ(layers, s.plan.layers);
    auto slab_at = [&](double y) {
      const auto l = std::lower_bound(ys.begin(), ys.end(), y - 1e-9) - ys.begin();  // sheets: -1 -> 0, layers -> last
      return std::min<long long>(slabs - 1, std::min<long long>(l, layers - 1) * slabs / layers);
    };
    long long slab_before = 0;
    std::vector<std::size_t> count(slabs, 0);
    for (std::uint32_t e = 0; e < s.size(); ++e) {
      const long long k = slab_at(s.y[e]);
      EXPECT_GE(k, slab_before) << "element " << e;
      slab_before = std::max(slab_before, k);
      ++count[k];
    }
    for (int k = 0; k < slabs; ++k) EXPECT_GT(count[k], s.size() / (2 * slabs)) << "slab " << k;
  }
}

TEST(PennateLayout, SlabsNeedTheStructuredNumberingAndEnoughLayers) {
  pennate::Config c;
  c.fibers = 24;
  c.element_radius = 1e-3;
  c.aponeurosis_layers = 1;
  c.finger_length = 1;
  c.numbering_slabs = 2;
  auto param_of = [&] {
    try {
      pennate::make_layout(c);
    } catch (const pennate::LayoutError& e) {
      return e.param() + ": " + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_NE(param_of().find("numbering_slabs: applies to numbering=\"structured\" only"), std::string::npos)
      << param_of();
  c.structured_numbering = true;
  EXPECT_EQ(param_of(), "accepted");
  c.numbering_slabs = 5;
  EXPECT_NE(param_of().find("numbering_slabs: must be in [1, 4]"), std::string::npos) << param_of();
  c.numbering_slabs = 4;
  c.layers = 3;
  EXPECT_NE(param_of().find("numbering_slabs: 4 slabs for 3 layers"), std::string::npos) << param_of();
}

TEST_F(PennateMTC, RefusesImpossibleParametersNamingThem) {
  EXPECT_EQ(refused({{"angle", "3"}}), "pennation_angle");  // the fibers would rise more than the muscle is long
  EXPECT_EQ(refused({{"angle", "0"}}), "pennation_angle");
  EXPECT_EQ(refused({{"angle", "90"}}), "pennation_angle");
  EXPECT_EQ(refused({{"fibers", "5000"}}), "fibers");  // at most 63 per layer x 20 layers at 20 deg
  EXPECT_EQ(refused({{"fibers", "0"}}), "fibers");
  EXPECT_EQ(refused({{"tendon_width", "0.013"}}), "tendon_width");  // wider than the muscle
  EXPECT_EQ(refused({{"radius", "4e-3"}}), "element_radius");       // wider than the tendon
  EXPECT_EQ(refused({{"radius", "2.5e-3"}}), "element_radius");     // no fiber between the aponeuroses
  EXPECT_EQ(refused({{"radius", "-1e-3"}}), "element_radius");
  EXPECT_EQ(refused({{"finger", "30"}}), "finger_length");          // 2 x 30 > the 45 elements of a chain
  EXPECT_EQ(refused({{"layers", "3"}}), "layers");                  // 134 per layer > 63
}

}  // namespace
}  // namespace myodem
