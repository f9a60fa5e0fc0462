// The MTC architectures of Figure 4 at a coarse resolution: each scenario
// builds, activates at 0% strain (alpha = 1) quasi-statically, and gives a
// maximal isometric force between 0 and the ideal bound fibers x Fmax; the
// aligned parallelepiped is stronger than the angled one (cos of the angle
// at least). The paper's orderings and values are not reached yet (see
// xml_scenarios/README.md): those are not asserted here.
#include <gtest/gtest.h>

#include "test_support.h"

namespace myodem {
namespace {

constexpr double kFmax = 0.3;

// `at_least`: the fraction of the ideal bound the coarse model reached when
// measured (xml_scenarios/README.md) less a margin, so a regression shows
double max_isometric(const std::string& scenario, std::map<std::string, std::string> overrides, int fibers,
                     double at_least, const test::TempDir& dir) {
  overrides["strain"] = "0";
  overrides["stretch_duration"] = "0.01";
  overrides["settle"] = "0.02";
  overrides["ramp_duration"] = "0.1";
  overrides["max_quasi_static"] = "1e-3";
  auto run = test::run_experiment(test::scenario(scenario), overrides, dir / scenario);
  EXPECT_EQ(run.record().status, "completed") << scenario << ": " << run.record().message;
  const double force = run.final("activate", "hold.reaction");
  EXPECT_GT(force, at_least * fibers * kFmax) << scenario;
  EXPECT_LE(force, fibers * kFmax * (1 + 1e-9)) << scenario;
  // the fibers contracted: the passive force at 0% strain is nil
  EXPECT_NEAR(run.final("stretch", "hold.reaction"), 0.0, 1e-9) << scenario;
  return force;
}

TEST(Architectures, ParallelepipedsAlignedStrongerThanAngled) {
  test::TempDir dir{"arch"};
  const double aligned = max_isometric("mtc_parallelepiped_aligned.xml", {{"fibers", "16"}}, 16, 0.9, dir);
  const double angled = max_isometric("mtc_parallelepiped_angled.xml", {{"fibers", "16"}}, 16, 0.85, dir);
  EXPECT_GT(aligned, angled);
}

TEST(Architectures, CylinderBuildsAndActivates) {
  test::TempDir dir{"cylinder"};
  max_isometric("mtc_cylinder_angled.xml", {{"fibers", "32"}}, 32, 0.85, dir);
}

TEST(Architectures, PennateMtcBuildsAndActivates) {
  test::TempDir dir{"pennate"};
  max_isometric("pennate_mtc.xml",
                {{"fibers", "24"}, {"element_radius", "1e-3"}, {"aponeurosis_layers", "1"}, {"finger_length", "1"}},
                24, 0.65, dir);
}

}  // namespace
}  // namespace myodem
