// A run is deterministic: the same experiment twice gives the same bytes.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "test_support.h"

namespace myodem {
namespace {

TEST(Determinism, SingleFiberTwiceGivesByteIdenticalForceCsv) {
  const auto file = test::scenario("single_fiber_isometric.xml");
  const std::map<std::string, std::string> overrides = {{"ramp_duration", "0.05"}, {"strain", "0.2"}};
  test::TempDir a("det-a"), b("det-b");
  auto first = test::run_experiment(file, overrides, a.path());
  ASSERT_EQ(first.record().status, "completed") << first.record().message;
  auto second = test::run_experiment(file, overrides, b.path());
  ASSERT_EQ(second.record().status, "completed") << second.record().message;

  const std::string csv_a = test::read_text(a / "force.csv");
  const std::string csv_b = test::read_text(b / "force.csv");
  ASSERT_GT(csv_a.size(), 1000u);
  EXPECT_GT(std::count(csv_a.begin(), csv_a.end(), '\n'), 100);
  EXPECT_TRUE(csv_a == csv_b) << "force.csv differs between two identical runs";
  EXPECT_EQ(first.record().total_steps, second.record().total_steps);
  EXPECT_EQ(first.final("activate", "hold.reaction"), second.final("activate", "hold.reaction"));
  EXPECT_EQ(test::read_text(a / "experiment.xml"), test::read_text(b / "experiment.xml"));
}

}  // namespace
}  // namespace myodem
