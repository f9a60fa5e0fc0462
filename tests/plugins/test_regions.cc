// Activation areas: the SDK's Expression, SelectRegion's sets and
// ActiveFiberLaw restricted to a set.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "contacts.h"
#include "myodem/expression.h"
#include "test_support.h"

namespace myodem {
namespace {

TEST(Expression, EvaluatesItsVariablesAndRefusesOtherNames) {
  const Expression e("z < (zmin + zmax) / 2 && x >= 0", {"x", "z", "zmin", "zmax"});
  EXPECT_EQ(e(std::vector<double>{0.0, 0.4, 0.0, 1.0}), 1.0);
  EXPECT_EQ(e(std::vector<double>{0.0, 0.6, 0.0, 1.0}), 0.0);
  EXPECT_EQ(e(std::vector<double>{-1e-9, 0.4, 0.0, 1.0}), 0.0);
  const Expression f("2 * pi * sqrt(x) + max(x, 3)", {"x"});
  EXPECT_DOUBLE_EQ(f(std::vector<double>{4.0}), 4.0 * M_PI + 4.0);
  EXPECT_DOUBLE_EQ(f(std::vector<double>{1.0}), 2.0 * M_PI + 3.0);
  // an Expression moved keeps its variables bound (muparser holds pointers
  // into it): moved into a new one, then assigned over another, and in a
  // vector that grows
  Expression a("x * x + y", {"x", "y"});
  Expression b(std::move(a));
  Expression c("1", {});
  c = std::move(b);
  EXPECT_EQ(c(std::vector<double>{3.0, 1.0}), 10.0);
  EXPECT_EQ(c(std::vector<double>{2.0, 0.5}), 4.5);
  std::vector<Expression> many;
  for (int k = 0; k < 20; ++k) many.emplace_back("x + " + std::to_string(k), std::vector<std::string>{"x"});
  for (int k = 0; k < 20; ++k) EXPECT_EQ(many[k](std::vector<double>{100.0}), 100.0 + k);
  auto message = [](const std::string& text, const std::vector<std::string>& names) {
    try {
      Expression bad(text, names);
    } catch (const Error& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("y > 0", {"x"}).find("its variables: x"), std::string::npos) << message("y > 0", {"x"});
  EXPECT_NE(message("x >", {"x"}).find("bad expression 'x >'"), std::string::npos);
  EXPECT_NE(message("  ", {"x"}).find("empty"), std::string::npos);
  EXPECT_NE(message("1, 2", {}).find("comma"), std::string::npos);
  EXPECT_THROW(f(std::vector<double>{1.0, 2.0}), Error);
}

class Regions : public ::testing::Test {
 protected:
  test::TempDir dir{"regions"};

  // a 10-spring fiber along z between two tendons; `region` is written in
  // the build step after the builder, `law` after the springs
  test::Run run(const std::string& region, const std::string& law, const std::string& name) {
    const std::string xml = R"(<Experiment format="1">
  <Step label="build">
    <BuildFiber fiber_springs="10"/>
    )" + region + R"(
  </Step>
  <BondSpring family="fiber" young_modulus="37.44e3" compression_ratio="1e-3"/>
  <BondSpring family="tendon" young_modulus="800e6"/>
  )" + law + R"(
  <Step label="hold" duration="1e-6"/>
</Experiment>
)";
    const auto file = dir / (name + ".xml");
    test::write_text(file, xml);
    return test::run_experiment(file, {}, dir / name);
  }
};

// Each element by its position as built (State::z0), against an
// independent count; `of` restricts the candidates and the extent the
// expression sees
TEST_F(Regions, SelectRegionSelectsTheElementsWhoseBuiltPositionSatisfiesWhere) {
  auto r = run(R"xml(<SelectRegion name="upper" of="fiber" where="z > zmin + 0.55 * (zmax - zmin)"/>
    <SelectRegion name="all_low" where="z &lt; zmin + 0.01"/>)xml",
               "", "elements");
  ASSERT_EQ(r.record().status, "completed") << r.record().message;
  Model& model = r.model();
  const State& s = model.state();
  const std::vector<Index>& fiber = model.set("fiber");
  double zmin = INFINITY, zmax = -INFINITY;
  for (Index e : fiber) {
    zmin = std::min(zmin, s.z0[e]);
    zmax = std::max(zmax, s.z0[e]);
  }
  std::set<Index> expected;
  for (Index e : fiber)
    if (s.z0[e] > zmin + 0.55 * (zmax - zmin)) expected.insert(e);
  const std::vector<Index>& upper = model.set("upper");
  EXPECT_EQ(std::set<Index>(upper.begin(), upper.end()), expected);
  EXPECT_EQ(upper.size(), 5u);  // of the 11 fiber elements, those at 0.6 .. 1 of the height
  // every element (the tendons too), the extent being the whole model's
  double all_min = INFINITY;
  for (std::size_t e = 0; e < s.size(); ++e) all_min = std::min(all_min, s.z0[e]);
  std::size_t low = 0;
  for (std::size_t e = 0; e < s.size(); ++e) low += s.z0[e] < all_min + 0.01;
  EXPECT_EQ(model.set("all_low").size(), low);
  EXPECT_GT(low, 1u);
}

// select="fibers": every fiber all in or all out, by its centre
TEST_F(Regions, SelectRegionTakesWholeFibersByTheirCentre) {
  // the tests' coarse pennate MTC, the fibers' upper half by their centres
  const std::string xml = R"xml(<Experiment format="1">
  <Step label="build">
    <BuildPennateMTC fibers="24" element_radius="1e-3" aponeurosis_layers="1" finger_length="1"/>
    <SelectRegion name="proximal" of="fibers" select="fibers" where="z > (zmin + zmax) / 2"/>
  </Step>
  <Step label="hold" duration="1e-6" time_step="1e-7"/>
</Experiment>
)xml";
  test::write_text(dir / "whole.xml", xml);
  auto w = test::run_experiment(dir / "whole.xml", {}, dir / "whole");
  ASSERT_EQ(w.record().status, "completed") << w.record().message;
  Model& model = w.model();
  const State& s = model.state();
  double zmin = INFINITY, zmax = -INFINITY;
  for (Index e : model.set("fibers")) {
    zmin = std::min(zmin, s.z0[e]);
    zmax = std::max(zmax, s.z0[e]);
  }
  const std::vector<Index>& proximal = model.set("proximal");
  const std::set<Index> in(proximal.begin(), proximal.end());
  std::size_t fibers_in = 0, expected_elements = 0;
  for (const auto& fiber : model.fibers()) {
    double centre = 0;
    std::size_t count = 0;
    for (Index e : fiber) {
      centre += s.z0[e];
      count += in.count(e);
    }
    centre /= static_cast<double>(fiber.size());
    const bool expected = centre > 0.5 * (zmin + zmax);
    EXPECT_EQ(count, expected ? fiber.size() : 0u) << "a fiber cut by the region";
    fibers_in += expected;
    expected_elements += expected ? fiber.size() : 0;
  }
  EXPECT_EQ(proximal.size(), expected_elements);
  EXPECT_GT(fibers_in, 0u);
  EXPECT_LT(fibers_in, model.fibers().size());
}

// A region that selects nothing fails at the build, saying what it saw
TEST_F(Regions, AnEmptyRegionIsRefusedWithTheCandidatesExtent) {
  auto r = run(R"(<SelectRegion name="none" of="fiber" where="z > zmax"/>)", "", "empty");
  EXPECT_EQ(r.record().status, "failed");
  EXPECT_NE(r.record().message.find("selects no element of the 11 candidates (set 'fiber', x "), std::string::npos)
      << r.record().message;
}

// ActiveFiberLaw with set: equation 1 on the family's springs with both
// ends in the set, none on the others; its quantities under its own prefix
TEST_F(Regions, ActiveFiberLawWithASetActivatesOnlyThatRegion) {
  auto r = run(R"xml(<SelectRegion name="upper" of="fiber" where="z > zmin + 0.55 * (zmax - zmin)"/>)xml",
               R"(<ActiveFiberLaw family="fiber" set="upper" alpha="0.5"/>)", "law");
  ASSERT_EQ(r.record().status, "completed") << r.record().message;
  Model& model = r.model();
  State& s = model.state();
  const BondFamily& fiber = model.find_bond_family("fiber");
  ASSERT_EQ(fiber.size(), 10u);
  const std::vector<Index>& upper_list = model.set("upper");
  const std::set<Index> upper(upper_list.begin(), upper_list.end());
  // stretch every fiber spring by 10% along z (the fiber is along z), so
  // that each carries 0.5 x 0.3 x (1 - (0.1/0.56)^2) if it is active
  const Index bottom = fiber.first[0];
  const double l0 = fiber.rest_length[0];
  for (std::size_t b = 0; b < fiber.size(); ++b) s.pz[fiber.second[b]] = s.pz[bottom] + (b + 1) * 1.1 * l0;
  std::fill(s.fx.begin(), s.fx.end(), 0.0);
  std::fill(s.fy.begin(), s.fy.end(), 0.0);
  std::fill(s.fz.begin(), s.fz.end(), 0.0);
  OdeContacts contacts;
  Context ctx{model, contacts};
  r.instance("ActiveFiberLaw")->plugin->force(ctx);
  const double F = 0.5 * 0.3 * (1.0 - (0.1 / 0.56) * (0.1 / 0.56));
  std::vector<double> expected(s.size(), 0.0);
  std::size_t active = 0;
  for (std::size_t b = 0; b < fiber.size(); ++b) {
    if (!upper.count(fiber.first[b]) || !upper.count(fiber.second[b])) continue;
    ++active;
    expected[fiber.first[b]] += F;  // pulls the lower end up
    expected[fiber.second[b]] -= F;
  }
  EXPECT_EQ(active, 4u);  // 5 elements at 0.6 .. 1 of the height: 4 springs between them
  for (std::size_t e = 0; e < s.size(); ++e) {
    EXPECT_NEAR(s.fz[e], expected[e], 1e-12) << "element " << e;
    EXPECT_NEAR(s.fx[e], 0.0, 1e-12);
  }
  EXPECT_NEAR(model.quantity("active.fiber.upper.force").value(), F, 1e-12);
  EXPECT_FALSE(model.has_quantity("active.fiber.force"));
}

// Two fiber types on one family: each law with its set and its fmax, their
// quantities apart (active.fiber.<set>.*); a spring with an end in each set
// gets neither
TEST_F(Regions, TwoLawsOnOneFamilyEachActOnTheirOwnSet) {
  auto r = run(R"xml(<SelectRegion name="upper" of="fiber" where="z > zmin + 0.55 * (zmax - zmin)"/>
    <SelectRegion name="lower" of="fiber" where="z &lt; zmin + 0.45 * (zmax - zmin)"/>)xml",
               R"xml(<ActiveFiberLaw family="fiber" set="upper" fmax="0.3"/>
  <ActiveFiberLaw family="fiber" set="lower" fmax="0.1"/>)xml",
               "types");
  ASSERT_EQ(r.record().status, "completed") << r.record().message;
  Model& model = r.model();
  State& s = model.state();
  const BondFamily& fiber = model.find_bond_family("fiber");
  const std::set<Index> upper(model.set("upper").begin(), model.set("upper").end());
  const std::set<Index> lower(model.set("lower").begin(), model.set("lower").end());
  // back at the built positions (the run moved them a little): dl = 0
  s.px = s.x0;
  s.py = s.y0;
  s.pz = s.z0;
  std::fill(s.fz.begin(), s.fz.end(), 0.0);
  OdeContacts contacts;
  Context ctx{model, contacts};
  for (const auto& instance : r.experiment->instances)
    if (instance->descriptor && instance->descriptor->name == "ActiveFiberLaw") instance->plugin->force(ctx);
  // at the built lengths (dl = 0) every active spring carries its fmax
  std::vector<double> expected(s.size(), 0.0);
  std::size_t in_upper = 0, in_lower = 0;
  for (std::size_t b = 0; b < fiber.size(); ++b) {
    const Index i = fiber.first[b], j = fiber.second[b];
    const double F = upper.count(i) && upper.count(j) ? 0.3 : lower.count(i) && lower.count(j) ? 0.1 : 0.0;
    in_upper += F == 0.3;
    in_lower += F == 0.1;
    expected[i] += F;
    expected[j] -= F;
  }
  EXPECT_EQ(in_upper, 4u);
  EXPECT_EQ(in_lower, 4u);
  for (std::size_t e = 0; e < s.size(); ++e) EXPECT_NEAR(s.fz[e], expected[e], 1e-12) << "element " << e;
  EXPECT_NEAR(model.quantity("active.fiber.upper.force").value(), 0.3, 1e-12);
  EXPECT_NEAR(model.quantity("active.fiber.lower.force").value(), 0.1, 1e-12);
}

// With threads, ActiveFiberLaw splits its set's springs by element ranges
// as it does a whole family's (3 threads cut the coarse pennate MTC's
// fibers): with its proximal half active, a run on 3 threads repeats its
// bits, and gives the one-thread reactions within 1e-9 (the other force
// plugins sum in another order on threads: README, "Threads")
TEST_F(Regions, AnActivationAreaOnThreadsRepeatsItsBitsAndGivesTheOneThreadForce) {
  std::vector<double> reaction, fixed;
  int run_index = 0;
  for (int threads : {1, 3, 3}) {
    auto r = test::run_experiment(
        test::scenario("pennate_mtc.xml"),
        {{"fibers", "24"}, {"element_radius", "1e-3"}, {"aponeurosis_layers", "1"}, {"finger_length", "1"},
         {"strain", "0"}, {"stretch_duration", "2e-4"}, {"settle", "0"}, {"ramp_duration", "1.5e-3"},
         {"mass_scaling", "3e-6"}, {"pictures", "0"}, {"active_region", "z > (zmin + zmax) / 2"}},
        dir / ("run" + std::to_string(run_index++)), threads);
    ASSERT_EQ(r.record().status, "completed") << r.record().message;
    reaction.push_back(r.final("activate", "hold.reaction"));
    fixed.push_back(r.final("activate", "hold.reaction_fixed"));
  }
  EXPECT_GT(reaction[0], 0.1);  // the area pulls
  EXPECT_EQ(reaction[2], reaction[1]);
  EXPECT_EQ(fixed[2], fixed[1]);
  EXPECT_NEAR(reaction[1], reaction[0], 1e-9 * reaction[0]);
  EXPECT_NEAR(fixed[1], fixed[0], 1e-9 * std::fabs(fixed[0]));
}

// A set with no spring of the family in it is refused, naming both
TEST_F(Regions, ActiveFiberLawRefusesASetWithNoSpringOfItsFamily) {
  auto r = run(R"(<SelectRegion name="top_end" of="fiber" where="z == zmax"/>)",
               R"(<ActiveFiberLaw family="fiber" set="top_end"/>)", "nospring");
  EXPECT_EQ(r.record().status, "failed");
  EXPECT_NE(r.record().message.find("no spring of family 'fiber' has both ends in set 'top_end' (1 element)"),
            std::string::npos)
      << r.record().message;
}

}  // namespace
}  // namespace myodem
