// The quasi-static options against the plain dynamic run (performance
// issue, part 2): mass scaling, time-scaled ramps guarded by the
// quasi-static indicator, and the static solvers (dynamic relaxation,
// Newton). F_passive and F_global at global strains -10%, 0 and +10% must
// agree with the dynamic reference within 1% (plus 1e-9 N, for the forces
// that are zero: F_passive at 0%), for the single fiber and for a coarse
// pennate MTC (24 fibers, 1,028 elements; Newton does not converge on it,
// see README.md, so mass scaling, time-scaled ramps and dynamic relaxation
// are checked there; at -10%, where that MTC is slack, within 1% + 10 mN).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "state_file.h"
#include "test_support.h"

namespace myodem {
namespace {

struct Forces {
  double passive, global;
};

Forces run_point(const test::TempDir& dir, const std::string& tag, double strain,
                 std::map<std::string, std::string> overrides,
                 const std::string& scenario = "single_fiber_isometric.xml") {
  overrides["strain"] = std::to_string(strain);
  auto run = test::run_experiment(test::scenario(scenario), overrides, dir / (tag + std::to_string(strain)));
  EXPECT_EQ(run.record().status, "completed") << tag << ": " << run.record().message;
  return {run.final("stretch", "hold.reaction"), run.final("activate", "hold.reaction")};
}

// the dynamic reference: physical masses, 0.2 s stretch, 0.1 s settle,
// 0.5 s ramp (about 2e6 steps), computed once per strain
const std::map<std::string, std::string> kReference = {
    {"stretch_duration", "0.2"}, {"settle", "0.1"}, {"ramp_duration", "0.5"}};

Forces reference_at(double strain) {
  static std::map<double, Forces> cache;
  static test::TempDir dir{"qsref"};
  auto it = cache.find(strain);
  if (it != cache.end()) return it->second;
  return cache[strain] = run_point(dir, "ref", strain, kReference);
}

// within 1% plus `floor` (N), for forces that are (near) zero
void expect_close(const Forces& reference, const Forces& other, const std::string& what, double floor = 1e-9) {
  // the values, for the comments below (ctest -V shows them)
  std::printf("%s: F_passive %.6g N (reference %.6g), F_global %.6g N (reference %.6g)\n", what.c_str(),
              other.passive, reference.passive, other.global, reference.global);
  EXPECT_NEAR(other.passive, reference.passive, 0.01 * std::fabs(reference.passive) + floor) << what << " F_passive";
  EXPECT_NEAR(other.global, reference.global, 0.01 * std::fabs(reference.global) + floor) << what << " F_global";
}

class QuasiStatic : public ::testing::TestWithParam<double> {
 protected:
  test::TempDir dir{"qs"};
};

TEST_P(QuasiStatic, MassScalingMatchesTheDynamicRun) {
  const double strain = GetParam();
  const Forces reference = reference_at(strain);
  auto scaled = kReference;
  scaled["mass_scaling"] = "1e-5";  // 25 times the physical stable step
  expect_close(reference, run_point(dir, "mass", strain, scaled), "mass scaling");
}

TEST_P(QuasiStatic, TimeScaledRampsGuardedByTheIndicatorMatchTheDynamicRun) {
  const double strain = GetParam();
  const Forces reference = reference_at(strain);
  const std::map<std::string, std::string> fast = {{"stretch_duration", "0.02"}, {"settle", "0.01"},
                                                   {"ramp_duration", "0.03"}, {"max_quasi_static", "1e-6"}};
  expect_close(reference, run_point(dir, "fast", strain, fast), "time-scaled");
}

TEST_P(QuasiStatic, RelaxationMatchesTheDynamicRun) {
  const double strain = GetParam();
  const Forces reference = reference_at(strain);
  auto relax = kReference;
  relax["solver"] = "relax";
  relax["load_levels"] = "4";
  expect_close(reference, run_point(dir, "relax", strain, relax), "relaxation");
}

TEST_P(QuasiStatic, NewtonMatchesTheDynamicRun) {
  const double strain = GetParam();
  const Forces reference = reference_at(strain);
  auto newton = kReference;
  newton["solver"] = "newton";
  newton["load_levels"] = "4";
  expect_close(reference, run_point(dir, "newton", strain, newton), "newton");
}

INSTANTIATE_TEST_SUITE_P(SingleFiber, QuasiStatic, ::testing::Values(-0.1, 0.0, 0.1));

// The coarse pennate MTC (20 degrees), damping 200 1/s (its default).
// Reference: physical masses, 50 ms stretch, 100 ms settles, 100 ms ramp
// (about 840,000 steps of 0.42 us, ~20 s a point). At 0 and +10% the
// forces (5.4 N, 29 N) must agree within 1%. At -10% the MTC is slack and
// both forces are near zero and depend on the path: F_global -0.34 mN in
// the reference, 0.69 / 1.20 / 1.55 mN with mass scaling / the time-scaled
// ramp / relaxation (measured 2026-12-24; 3.6 and 0.6 / 2.1 / 1.2 mN on
// 2026-12-23), 1.9 mN at most from the reference; F_passive below 2 mN in
// all. There the tolerance is 1% plus 10 mN, about three times the largest
// difference seen (0.14% of the force scale, 24 fibers x 0.3 N). With 50 ms
// settles instead of 100 the time-scaled ramp ended at 46.8 mN on
// 2026-12-23 (-0.07 mN on 2026-12-24), its residual-force guard (10 mN on
// each element, not on the hold's reaction) passing: so the ramp here
// settles 100 ms. The model has several equilibria near each other
// (F_passive at +10% lands between 28.43 and 28.89 N
// depending on the path, each with residual forces below 1e-4 N; see
// xml_scenarios/README.md), so the faster protocols below are chosen to
// follow the reference's path, and this test also guards that.
const std::map<std::string, std::string> kCoarsePennate = {
    {"fibers", "24"}, {"element_radius", "1e-3"}, {"aponeurosis_layers", "1"}, {"finger_length", "1"}};
// the absolute part of the tolerance: 10 mN where the MTC is slack (-10%),
// none elsewhere
double pennate_floor(double strain) { return strain < -0.05 ? 1e-2 : 1e-9; }  // N

std::map<std::string, std::string> coarse_pennate(std::map<std::string, std::string> protocol) {
  protocol.insert(kCoarsePennate.begin(), kCoarsePennate.end());
  return protocol;
}

const std::map<std::string, std::string> kPennateReference = {
    {"stretch_duration", "0.05"}, {"settle", "0.1"}, {"ramp_duration", "0.1"}};

class QuasiStaticPennate : public ::testing::TestWithParam<double> {
 protected:
  test::TempDir dir{"qsp"};
};

// one test per strain, the reference and the three fast protocols in it
// (ctest runs each test in its own process: the reference is computed once)
TEST_P(QuasiStaticPennate, MassScalingTimeScaledRampsAndRelaxationMatchTheDynamicRun) {
  const double strain = GetParam();
  const Forces reference = run_point(dir, "ref", strain, coarse_pennate(kPennateReference), "pennate_mtc.xml");
  auto scaled = kPennateReference;
  scaled["mass_scaling"] = "3e-6";  // 7 times the physical stable step
  // the heavier elements settle slower: with 0.1 s the slack point (-10%)
  // ends at 11.6 mN, since the masses bound the ECM's stiffer compressive
  // branch (0.15 s: 7.5 mN, the same forces within 0.5 mN)
  scaled["settle"] = "0.15";
  scaled["max_residual_force"] = "1e-2";
  expect_close(reference, run_point(dir, "mass", strain, coarse_pennate(scaled), "pennate_mtc.xml"),
               "mass scaling", pennate_floor(strain));
  // masses scaled to 1e-5 s (25 times the physical stable step), as the
  // paper-resolution curve of bench/README.md ("The 51-point curve, dynamic")
  scaled["mass_scaling"] = "1e-5";
  expect_close(reference, run_point(dir, "mass10", strain, coarse_pennate(scaled), "pennate_mtc.xml"),
               "mass scaling to 1e-5 s", pennate_floor(strain));
  // the guard is the residual force (0.14% of the force scale): the
  // energy ratio means little for a slack MTC (-10%), whose elastic energy
  // is near zero
  const std::map<std::string, std::string> fast = {{"stretch_duration", "0.02"}, {"settle", "0.1"},
                                                   {"ramp_duration", "0.05"}, {"max_residual_force", "1e-2"}};
  expect_close(reference, run_point(dir, "fast", strain, coarse_pennate(fast), "pennate_mtc.xml"), "time-scaled",
               pennate_floor(strain));
  // dynamic relaxation, 4 load levels a step, each to net forces below
  // 0.1 mN (1.4e-5 of the force scale)
  auto relax = kPennateReference;
  relax["solver"] = "relax";
  relax["load_levels"] = "4";
  relax["force_tolerance"] = "1e-4";
  expect_close(reference, run_point(dir, "relax", strain, coarse_pennate(relax), "pennate_mtc.xml"), "relaxation",
               pennate_floor(strain));
}

// A relaxation that meets a NaN force fails the run, naming the step, the
// level and the element, instead of counting it converged (std::max drops
// NaN from the largest residual): a state with one free fiber element at a
// NaN position, relaxed.
TEST(QuasiStaticGuard, ARelaxationThatMeetsANaNForceFails) {
  test::TempDir dir{"relaxnan"};
  const std::map<std::string, std::string> relax = {{"solver", "relax"}, {"strain", "0.1"}};
  auto first = test::run_experiment(test::scenario("single_fiber_isometric.xml"), relax, dir / "first");
  ASSERT_EQ(first.record().status, "completed") << first.record().message;
  Model& model = first.model();
  const Index free_fiber_element = model.fibers().at(0).at(1);
  model.state().px[free_fiber_element] = std::nan("");
  write_state_file(dir / "nan.bin", model, "stretch", "test");
  std::string out;
  EXPECT_EQ(test::run_myodem("run '" + test::scenario("single_fiber_isometric.xml").string() +
                                 "' --quiet --set solver=relax --set strain=0.1 --initial-state '" +
                                 (dir / "nan.bin").string() + "' --out '" + (dir / "second").string() + "'",
                             &out),
            1)
      << out;
  EXPECT_NE(out.find("relaxation diverged in step 'stretch' at load level 1/"), std::string::npos) << out;
  EXPECT_NE(out.find("NaN or infinite force on element "), std::string::npos) << out;
  EXPECT_NE(test::read_text(dir / "second" / "run.json").find("\"status\": \"failed\""), std::string::npos);
}

TEST(QuasiStaticGuard, ACreepingModelFailsTheResidualForceGuard) {
  // overdamped (2000 1/s) and sampled 20 ms after the stretch: the energy
  // ratio is small but the model is still far from equilibrium
  test::TempDir dir{"creep"};
  auto run = test::run_experiment(test::scenario("pennate_mtc.xml"),
                                  coarse_pennate({{"strain", "0.1"}, {"damping", "2000"}, {"mass_scaling", "1e-5"},
                                                  {"stretch_duration", "0.01"}, {"settle", "0.02"},
                                                  {"ramp_duration", "0.01"}, {"max_residual_force", "1e-3"}}),
                                  dir / "run");
  EXPECT_EQ(run.record().status, "failed");
  EXPECT_NE(run.record().message.find("not in equilibrium"), std::string::npos) << run.record().message;
}

INSTANTIATE_TEST_SUITE_P(CoarsePennate, QuasiStaticPennate, ::testing::Values(-0.1, 0.0, 0.1));

// A curve continued point to point (myodem sweep --continuation stretch:
// each point starts from its neighbour's passive state, the stretch in one
// load level) against an independent relaxed point at +10%, reached through
// 0 and +5%; within 1%, as above (the independent relaxation is
// itself checked against the dynamic run there). The tension side only:
// on the compressed side the continued stretch of this coarse model from
// -5% to -10% does not converge in 1e6 iterations (max |f| 3.3e-4 N), and
// at 100 fibers the continued -10% point lands on another equilibrium
// (bench/README.md, "A continued curve").
TEST(ContinuedCurve, CoarsePennateFollowsTheIndependentRelaxedPoints) {
  test::TempDir dir{"qscont"};
  auto relax = coarse_pennate(kPennateReference);
  relax["solver"] = "relax";
  relax["load_levels"] = "4";
  relax["force_tolerance"] = "1e-4";
  std::string sets;
  for (const auto& [name, value] : relax) sets += " --set " + name + "=" + value;
  std::string out;
  ASSERT_EQ(test::run_myodem("sweep '" + test::scenario("pennate_mtc.xml").string() +
                                 "' --vary strain=0:0.1:0.05 --continuation stretch --set stretch_levels=1" + sets +
                                 " -j 2 --out '" + (dir / "curve").string() + "'",
                             &out),
            0)
      << out;
  const auto table = test::read_sweep_table(dir / "curve" / "table.csv");
  std::map<std::string, Forces> continued;
  for (const auto& [strain, row] : table) {
    ASSERT_TRUE(row.value.count("F_passive") && row.value.count("F_global")) << "table.csv columns";
    continued[strain] = {row.value.at("F_passive"), row.value.at("F_global")};
  }
  ASSERT_EQ(continued.size(), 3u);
  const Forces independent = run_point(dir, "relax", 0.1, relax, "pennate_mtc.xml");
  expect_close(independent, continued["0.1"], "continued to +10%", pennate_floor(0.1));
}

TEST(QuasiStaticGuard, TooFastARampFailsTheRun) {
  test::TempDir dir{"guard"};
  // full activation in 2 microseconds, sampled 1 microsecond later,
  // undamped: the fiber elements still ring on their tendon springs
  auto run = test::run_experiment(test::scenario("single_fiber_isometric.xml"),
                                  {{"strain", "0.2"}, {"stretch_duration", "0.01"}, {"settle", "1e-6"},
                                   {"ramp_duration", "2e-6"}, {"damping", "0"}, {"max_quasi_static", "1e-6"}},
                                  dir / "run");
  EXPECT_EQ(run.record().status, "failed");
  EXPECT_NE(run.record().message.find("not quasi-static"), std::string::npos) << run.record().message;
}

}  // namespace
}  // namespace myodem
