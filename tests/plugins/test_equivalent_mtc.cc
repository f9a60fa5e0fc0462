// BuildEquivalentMTC (paper Figure 4, architectures 2-4) through the host, at
// a coarse resolution: 16 fibers for the parallelepipeds (4 x 4), 32 for the
// cylinder (a disk grid of 4 + 8 + 4 + 8 + 8 fibers), element_radius auto.
// Each model is built and run for one 1e-6 s time step with a BondSpring on
// every family; the checks read the model the host holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <ostream>
#include <string>
#include <vector>

#include "test_support.h"

namespace myodem {
namespace {

constexpr double kL = 0.134, kT = 0.0134, kW = 0.0121, kWt = 0.0067;  // m, paper 2.3
const char* kFamilies[] = {"fiber", "ecm", "ecm_axial", "tendon", "mtj", "epimysium", "tendon_epimysium"};

// An experiment: the builder (attributes `builder`), a BondSpring per family
// with the paper's moduli (epimysium: ours, the paper gives none), one time
// step of 1e-6 s.
std::string experiment(const std::string& builder) {
  return R"(<Experiment format="1" name="mtc">
  <Step label="build">
    <BuildEquivalentMTC )" +
         builder + R"(/>
  </Step>
  <BondSpring family="fiber" young_modulus="37.44e3" compression_ratio="1e-3"/>
  <BondSpring family="ecm" young_modulus="0.1e6"/>
  <BondSpring family="ecm_axial" young_modulus="0.1e6"/>
  <BondSpring family="tendon" young_modulus="800e6"/>
  <BondSpring family="mtj" young_modulus="400e6"/>
  <BondSpring family="epimysium" young_modulus="1e6"/>
  <BondSpring family="tendon_epimysium" young_modulus="800e6"/>
  <Step label="step" duration="1e-6" time_step="1e-6"/>
</Experiment>)";
}

struct Case {
  std::string name, shape;
  double angle;
  int fibers;
  std::string construction = "oblique";
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class EquivalentMTC : public ::testing::TestWithParam<Case> {};

double extent(const std::vector<double>& v, const std::vector<Index>& ids, double* lo = nullptr) {
  double a = INFINITY, b = -INFINITY;
  for (Index i : ids) {
    a = std::min(a, v[i]);
    b = std::max(b, v[i]);
  }
  if (lo) *lo = a;
  return b - a;
}

Index find_root(std::vector<Index>& parent, Index i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

TEST_P(EquivalentMTC, BuildsTheNominalGeometry) {
  const Case& c = GetParam();
  test::TempDir dir{"mtc_" + c.name};
  const auto file = dir / "mtc.xml";
  test::write_text(file, experiment("shape=\"" + c.shape + "\" fiber_angle=\"" + std::to_string(c.angle) +
                                    "\" fibers=\"" + std::to_string(c.fibers) + "\" construction=\"" +
                                    c.construction + "\""));
  auto run = test::run_experiment(file, {}, dir / "run");
  ASSERT_EQ(run.record().status, "completed") << run.record().message;
  const Model& model = run.model();
  const State& s = model.state();
  const std::size_t n = model.element_count();
  ASSERT_GT(n, 0u);
  const double r = s.radius[0];
  const bool cylinder = c.shape == "cylinder";
  const double theta = c.angle * M_PI / 180.0;
  const bool upright = c.construction == "upright";
  const double z_mid = kT + 0.5 * kL;

  // fiber count: the fibers that cross the muscle's mid-height (upright: the
  // others are shorter lines of the tilted lattice), within one spring (the
  // outermost columns of the z-section end there)
  std::size_t crossing = 0;
  for (const auto& f : model.fibers()) {
    const double spring = std::fabs(s.z0[f[1]] - s.z0[f[0]]);
    crossing += s.z0[f.front()] < z_mid + spring && s.z0[f.back()] > z_mid - spring;
  }
  EXPECT_EQ(crossing, static_cast<std::size_t>(c.fibers));
  if (!upright) ASSERT_EQ(model.fibers().size(), static_cast<std::size_t>(c.fibers));
  const int lines = static_cast<int>(model.fibers().size());

  // named sets, all non-empty; fiber_<k> is fiber k
  for (const char* name : {"tendon_bottom", "tendon_top", "tendon", "tendon_bottom_whole", "tendon_top_whole",
                           "fibers", "fiber_ends_bottom", "fiber_ends_top", "epimysium", "mtj"}) {
    ASSERT_TRUE(model.has_set(name)) << name;
    EXPECT_FALSE(model.set(name).empty()) << name;
  }
  for (int k = 0; k < lines; ++k) {
    const std::string name = "fiber_" + std::to_string(k);
    ASSERT_TRUE(model.has_set(name)) << name;
    EXPECT_EQ(model.set(name), model.fibers()[k]) << name;
    EXPECT_GE(model.fibers()[k].size(), 2u);
    EXPECT_EQ(model.set("fiber_ends_bottom")[k], model.fibers()[k].front()) << k;
    EXPECT_EQ(model.set("fiber_ends_top")[k], model.fibers()[k].back()) << k;
  }
  EXPECT_EQ(model.set("fiber_ends_bottom").size(), model.fibers().size());
  // the whole tendons split the tendon elements, each holds its grip, and
  // no tendon bond joins them
  {
    std::vector<int> side(n, -1);
    for (int t = 0; t < 2; ++t)
      for (Index i : model.set(t == 0 ? "tendon_bottom_whole" : "tendon_top_whole")) {
        EXPECT_EQ(side[i], -1) << "element " << i << " in both whole tendons";
        side[i] = t;
      }
    for (Index i : model.set("tendon")) EXPECT_NE(side[i], -1) << "tendon element " << i << " in neither";
    EXPECT_EQ(model.set("tendon_bottom_whole").size() + model.set("tendon_top_whole").size(),
              model.set("tendon").size());
    for (Index i : model.set("tendon_bottom")) EXPECT_EQ(side[i], 0);
    for (Index i : model.set("tendon_top")) EXPECT_EQ(side[i], 1);
    const BondFamily& tendon = model.find_bond_family("tendon");
    for (std::size_t b = 0; b < tendon.size(); ++b)
      EXPECT_EQ(side[tendon.first[b]], side[tendon.second[b]]) << "tendon bond " << b << " joins the two tendons";
  }
  for (const char* f : kFamilies) {
    ASSERT_TRUE(model.has_bond_family(f)) << f;
    EXPECT_GT(model.find_bond_family(f).size(), 0u) << f;
  }
  // mtj: the fiber ends bonded to a tendon; oblique: both ends of every
  // fiber; upright: the ends on the tendon planes, the others end on the
  // sides and are bonded to the epimysium there
  {
    const BondFamily& mtj = model.find_bond_family("mtj");
    std::vector<char> in_mtj(n, 0), tendon_element(n, 0), epi(n, 0), end(n, 0);
    for (Index i : model.set("tendon")) tendon_element[i] = 1;
    for (Index i : model.set("epimysium")) epi[i] = 1;
    for (std::size_t b = 0; b < mtj.size(); ++b) {
      ASSERT_NE(tendon_element[mtj.first[b]], tendon_element[mtj.second[b]]) << "mtj bond " << b;
      in_mtj[tendon_element[mtj.first[b]] ? mtj.second[b] : mtj.first[b]] = 1;
    }
    for (const auto& f : model.fibers()) end[f.front()] = end[f.back()] = 1;
    std::size_t ends_bonded = 0;
    for (Index i : model.set("mtj")) {
      EXPECT_TRUE(end[i] && in_mtj[i]) << "mtj element " << i;
      ends_bonded += in_mtj[i];
    }
    EXPECT_EQ(ends_bonded, model.set("mtj").size());
    if (!upright) {
      EXPECT_EQ(model.set("mtj").size(), 2u * c.fibers);
    } else {
      std::vector<char> to_epi(n, 0);
      const BondFamily& e = model.find_bond_family("epimysium");
      for (std::size_t b = 0; b < e.size(); ++b) {
        if (epi[e.first[b]]) to_epi[e.second[b]] = 1;
        if (epi[e.second[b]]) to_epi[e.first[b]] = 1;
      }
      std::size_t on_sides = 0;
      for (const auto& f : model.fibers())
        for (Index i : {f.front(), f.back()})
          if (!in_mtj[i]) {
            ++on_sides;
            EXPECT_TRUE(to_epi[i]) << "fiber end " << i << " is bonded neither to a tendon nor to the epimysium";
          }
      // at 20 deg most fiber ends are on the sides; at 0 none
      if (c.angle > 0)
        EXPECT_GT(on_sides, model.set("mtj").size());
      else
        EXPECT_EQ(on_sides, 0u);
    }
  }

  // overall dimensions, within one element size (2r), from element surfaces
  std::vector<Index> all(n);
  std::iota(all.begin(), all.end(), Index{0});
  const auto& fibers = model.set("fibers");
  const auto& tendon = model.set("tendon");
  double z_lo = 0.0;
  EXPECT_NEAR(extent(s.z0, all, &z_lo) + 2 * r, kL + 2 * kT, 2 * r);  // global length
  EXPECT_NEAR(z_lo - r, 0.0, 2 * r);                                  // starts at z = 0
  double fz_lo = 0.0;
  EXPECT_NEAR(extent(s.z0, fibers, &fz_lo) + 2 * r, kL, 2 * r);       // muscle length
  EXPECT_NEAR(fz_lo - r, kT, 2 * r);                                  // after the bottom tendon
  // widths along y (unaffected by the angle): square side, or the diameter
  // of equal area (cylinder: the bundle's perpendicular section is
  // W^2 cos(a), so that the z-section keeps W^2)
  const double section = upright ? 1.0 : std::cos(theta);  // cylinder: the fiber grid's section / W^2
  const double muscle_y = cylinder ? 2 * kW * std::sqrt(section / M_PI) : kW;
  const double tendon_y = cylinder ? 2 * kWt / std::sqrt(M_PI) : kWt;
  EXPECT_NEAR(extent(s.y0, fibers) + 2 * r, muscle_y, 2 * r);
  EXPECT_NEAR(extent(s.y0, tendon) + 2 * r, tendon_y, 2 * r);
  // the central z-section along x: W (prism) or the ellipse's axis
  {
    std::vector<Index> slab;
    for (Index i : fibers)
      if (std::fabs(s.z0[i] - z_mid) <= 1.5 * r) slab.push_back(i);
    ASSERT_FALSE(slab.empty());
    const double muscle_x = cylinder ? muscle_y / section : kW;
    EXPECT_NEAR(extent(s.x0, slab) + 2 * r, muscle_x, 2 * r + 3 * r * std::tan(theta));
  }
  // the grips are the end layers
  for (Index i : model.set("tendon_bottom")) EXPECT_NEAR(s.z0[i], z_lo, 1e-12);
  for (Index i : model.set("tendon_top")) EXPECT_NEAR(s.z0[i], z_lo + extent(s.z0, all), 1e-12);
  EXPECT_NEAR(run.final("build", "mtc.length"), extent(s.z0, all), 1e-12);

  // built fiber angle (end to end against z): every fiber, the upright
  // and the clipped ones included, is a straight line of elements along t,
  // so each is at the nominal angle to rounding (measured at most 5e-14 deg;
  // README "Guarantees": 1e-9 deg)
  double sum = 0.0, worst = 0.0, shortest = INFINITY, longest = 0.0;
  for (const auto& f : model.fibers()) {
    const double dx = s.x0[f.back()] - s.x0[f.front()], dy = s.y0[f.back()] - s.y0[f.front()],
                 dz = s.z0[f.back()] - s.z0[f.front()];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double angle = std::atan2(std::hypot(dx, dy), dz) * 180.0 / M_PI;
    sum += angle;
    worst = std::max(worst, std::fabs(angle - c.angle));
    shortest = std::min(shortest, length);
    longest = std::max(longest, length);
  }
  EXPECT_LE(worst, 1e-9) << "the fiber farthest from " << c.angle << " deg (mean " << sum / lines << " deg)";
  if ((cylinder || upright) && c.angle > 0) {
    EXPECT_LT(shortest, longest - r);  // shorter fibers at the external surface
  } else {
    EXPECT_NEAR(shortest, longest, 1e-12);  // every fiber spans the muscle
  }

  // no two elements overlap: centres at least 2r apart (no tolerance but
  // rounding), all pairs
  double closest = INFINITY;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = s.x0[j] - s.x0[i], dy = s.y0[j] - s.y0[i], dz = s.z0[j] - s.z0[i];
      closest = std::min(closest, dx * dx + dy * dy + dz * dz);
    }
  EXPECT_GE(std::sqrt(closest), 2 * r * (1 - 1e-9));

  // every element bonded, and the bond graph connected through all families
  std::vector<Index> parent(n);
  std::iota(parent.begin(), parent.end(), Index{0});
  std::vector<int> degree(n, 0);
  for (const char* name : kFamilies) {
    const BondFamily& f = model.find_bond_family(name);
    for (std::size_t b = 0; b < f.size(); ++b) {
      ++degree[f.first[b]];
      ++degree[f.second[b]];
      parent[find_root(parent, f.first[b])] = find_root(parent, f.second[b]);
    }
  }
  EXPECT_EQ(std::count(degree.begin(), degree.end(), 0), 0) << "unbonded elements";
  const Index root = find_root(parent, 0);
  std::size_t apart = 0;
  for (Index i = 0; i < n; ++i) apart += find_root(parent, i) != root;
  EXPECT_EQ(apart, 0u) << "elements not connected to element 0";

  // ecm_axial are within 30 degrees of the fibers, ecm beyond, both between
  // fiber elements of different fibers (two elements of one fiber are
  // joined by its fiber springs only)
  std::vector<int> fiber_of(n, -1);
  for (int k = 0; k < lines; ++k)
    for (Index i : model.fibers()[k]) fiber_of[i] = k;
  const double t[3] = {std::sin(theta), 0.0, std::cos(theta)};
  for (const char* name : {"ecm", "ecm_axial"}) {
    const BondFamily& f = model.find_bond_family(name);
    const bool axial = std::string(name) == "ecm_axial";
    for (std::size_t b = 0; b < f.size(); ++b) {
      const Index i = f.first[b], j = f.second[b];
      const double d[3] = {s.x0[j] - s.x0[i], s.y0[j] - s.y0[i], s.z0[j] - s.z0[i]};
      const double cosine = std::fabs(d[0] * t[0] + d[2] * t[2]) / f.rest_length[b];
      ASSERT_EQ(cosine > std::cos(M_PI / 6), axial) << name << " bond " << b;
      ASSERT_GE(fiber_of[i], 0) << name << " bond " << b << " on a non-fiber element";
      ASSERT_GE(fiber_of[j], 0) << name << " bond " << b << " on a non-fiber element";
      ASSERT_NE(fiber_of[i], fiber_of[j]) << name << " bond " << b << " within fiber " << fiber_of[i];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, EquivalentMTC,
                         ::testing::Values(Case{"parallelepiped_0", "parallelepiped", 0.0, 16},
                                           Case{"parallelepiped_20", "parallelepiped", 20.0, 16},
                                           Case{"cylinder_20", "cylinder", 20.0, 32},
                                           Case{"parallelepiped_20_upright", "parallelepiped", 20.0, 16, "upright"},
                                           Case{"cylinder_20_upright", "cylinder", 20.0, 32, "upright"},
                                           Case{"parallelepiped_0_upright", "parallelepiped", 0.0, 16, "upright"}),
                         [](const auto& info) { return info.param.name; });

// The paper's resolution: 400 fibers (a 20 x 20 grid), built in < 5 s (with
// one time step without forces: the host needs one).
// The SDK's define_fiber_end_sets, which both MTC builders call: the ends
// of the fibers from the given one on, in order (a second builder's sets
// leave the first builder's fibers out)
TEST(FiberEndSets, AreTheEndsOfTheFibersFromTheGivenOne) {
  Model model;
  const std::uint8_t m = model.material("muscle", 1000.0);
  for (int i = 0; i < 7; ++i) model.add_sphere(0.0, 0.0, 0.001 * i, 1e-4, m);
  model.add_fiber({0, 1});
  model.add_fiber({2, 3, 4});
  model.add_fiber({5, 6});
  define_fiber_end_sets(model, "all_bottom", "all_top");
  EXPECT_EQ(model.set("all_bottom"), (std::vector<Index>{0, 2, 5}));
  EXPECT_EQ(model.set("all_top"), (std::vector<Index>{1, 4, 6}));
  define_fiber_end_sets(model, "later_bottom", "later_top", 1);
  EXPECT_EQ(model.set("later_bottom"), (std::vector<Index>{2, 5}));
  EXPECT_EQ(model.set("later_top"), (std::vector<Index>{4, 6}));
}

TEST(EquivalentMTCDefault, Builds400FibersQuickly) {
  test::TempDir dir{"mtc_default"};
  const auto file = dir / "mtc.xml";
  test::write_text(file, R"(<Experiment format="1" name="mtc">
  <Step label="build"><BuildEquivalentMTC/></Step>
  <Step label="step" duration="1e-6" time_step="1e-6"/>
</Experiment>)");
  const auto t0 = std::chrono::steady_clock::now();
  auto run = test::run_experiment(file, {}, dir / "run");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(run.record().status, "completed") << run.record().message;
  EXPECT_EQ(run.model().fibers().size(), 400u);
  EXPECT_LT(seconds, 5.0);
}

// Impossible parameters are refused before anything runs, naming the parameter.
TEST(EquivalentMTCErrors, RefusesImpossibleParametersNamingThem) {
  struct Bad {
    std::string attributes, param, says;
  };
  const Bad cases[] = {
      {"tendon_width=\"0.013\"", "tendon_width", "wider than the muscle"},
      {"fibers=\"399\"", "fibers", "perfect square"},
      {"shape=\"cylinder\" fibers=\"399\"", "fibers", "not realisable"},
      {"fiber_angle=\"90\"", "fiber_angle", "[0, 90)"},
      {"shape=\"cylinder\" fiber_angle=\"-5\"", "fiber_angle", "[0, 90)"},
      {"fiber_angle=\"89.99\"", "fiber_angle", "limit 3e7"},
      {"element_radius=\"0.5e-3\"", "element_radius", "overlap"},
      {"shape=\"cylinder\" element_radius=\"0.5e-3\"", "element_radius", "overlap"},
      {"construction=\"upright\" fiber_angle=\"20\" element_radius=\"0.3e-3\"", "element_radius", "tilted"},
      {"construction=\"sideways\"", "construction", "upright"},
  };
  test::TempDir dir{"mtc_errors"};
  for (const Bad& bad : cases) {
    SCOPED_TRACE(bad.attributes);
    const auto file = dir / "bad.xml";
    test::write_text(file, experiment(bad.attributes));
    try {
      load_experiment(file, {}, test::registry());
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(e.element(), "BuildEquivalentMTC") << e.what();
      EXPECT_EQ(e.attribute(), bad.param) << e.what();
      EXPECT_NE(std::string(e.what()).find(bad.says), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace myodem
