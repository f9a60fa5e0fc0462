// The quasi-static options against the plain dynamic run (performance
// issue, part 2): mass scaling, time-scaled ramps guarded by the
// quasi-static indicator, and relaxation (FIRE). F_passive and F_global at
// global strains -10%, 0 and +10% must agree with the dynamic reference
// within 1% (plus 1e-9 N, for the forces that are zero: F_passive at 0%).
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.h"

namespace myodem {
namespace {

struct Forces {
  double passive, global;
};

Forces run_point(const test::TempDir& dir, const std::string& tag, double strain,
                 std::map<std::string, std::string> overrides) {
  overrides["strain"] = std::to_string(strain);
  auto run = test::run_experiment(test::scenario("single_fiber_isometric.xml"), overrides,
                                  dir / (tag + std::to_string(strain)));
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

void expect_close(const Forces& reference, const Forces& other, const std::string& what) {
  EXPECT_NEAR(other.passive, reference.passive, 0.01 * std::fabs(reference.passive) + 1e-9) << what << " F_passive";
  EXPECT_NEAR(other.global, reference.global, 0.01 * std::fabs(reference.global) + 1e-9) << what << " F_global";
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

INSTANTIATE_TEST_SUITE_P(SingleFiber, QuasiStatic, ::testing::Values(-0.1, 0.0, 0.1));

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
