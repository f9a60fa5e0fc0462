// The BondSpring kernel (blocked, vectorised, dispatched at run time)
// against the plain reference loop, on a perturbed lattice with bonds in
// tension and in compression.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "BondSpring/bond_spring_kernel.h"

namespace myodem {
namespace {

TEST(BondSpringKernel, MatchesTheReferenceLoop) {
  // a 12 x 10 x 9 lattice, 18 neighbours, positions jittered by 5% of the
  // spacing so that about half the bonds are stretched
  const int nx = 12, ny = 10, nz = 9;
  const double spacing = 1e-3;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> jitter(-0.05 * spacing, 0.05 * spacing);
  std::vector<double> px, py, pz;
  auto id = [&](int i, int j, int k) { return Index((k * ny + j) * nx + i); };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        px.push_back(i * spacing + jitter(rng));
        py.push_back(j * spacing + jitter(rng));
        pz.push_back(k * spacing + jitter(rng));
      }
  std::vector<Index> first, second;
  std::vector<double> rest, stiffness;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) {
              const int n2 = di * di + dj * dj + dk * dk;
              if (n2 == 0 || n2 == 3) continue;
              const int a = i + di, b = j + dj, c = k + dk;
              if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
              if (id(a, b, c) < id(i, j, k)) continue;
              first.push_back(id(i, j, k));
              second.push_back(id(a, b, c));
              rest.push_back(spacing * std::sqrt(double(n2)));
              stiffness.push_back(100.0 / std::sqrt(double(n2)));
            }
  const std::size_t n = px.size();
  std::vector<double> fx(n), fy(n), fz(n), gx(n), gy(n), gz(n);
  std::size_t stretched = 0;
  for (std::size_t b = 0; b < first.size(); ++b) {
    const double l = std::hypot(px[second[b]] - px[first[b]], py[second[b]] - py[first[b]], pz[second[b]] - pz[first[b]]);
    stretched += l > rest[b];
  }
  ASSERT_GT(stretched, first.size() / 4);
  ASSERT_LT(stretched, 3 * first.size() / 4);
  accumulate_spring_forces(first.size(), first.data(), second.data(), rest.data(), stiffness.data(), 1e-3,
                           px.data(), py.data(), pz.data(), fx.data(), fy.data(), fz.data());
  reference_spring_forces(first.size(), first.data(), second.data(), rest.data(), stiffness.data(), 1e-3,
                          px.data(), py.data(), pz.data(), gx.data(), gy.data(), gz.data());
  double scale = 0;
  for (std::size_t i = 0; i < n; ++i) scale = std::max(scale, std::fabs(gx[i]));
  ASSERT_GT(scale, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(fx[i], gx[i], 1e-12 * scale) << i;
    EXPECT_NEAR(fy[i], gy[i], 1e-12 * scale) << i;
    EXPECT_NEAR(fz[i], gz[i], 1e-12 * scale) << i;
  }
}

}  // namespace
}  // namespace myodem

#include "test_support.h"

namespace myodem {
namespace {

// The benchmark lattice pulled through the host with 1 and 2 threads: the
// threaded BondSpring (bonds split by element ranges, crossing bonds after)
// and integrator give the same answer up to rounding, and 2 threads twice
// give the same bits.
TEST(BondSpringThreads, TwoThreadsMatchOneAndAreDeterministic) {
  test::TempDir dir{"threads"};
  const std::map<std::string, std::string> small = {{"nx", "16"}, {"ny", "16"}, {"nz", "20"}, {"steps", "300"}};
  auto one = test::run_experiment(test::scenario("bench_lattice.xml"), small, dir / "one", 1);
  auto two = test::run_experiment(test::scenario("bench_lattice.xml"), small, dir / "two", 2);
  auto again = test::run_experiment(test::scenario("bench_lattice.xml"), small, dir / "again", 2);
  ASSERT_EQ(one.record().status, "completed");
  ASSERT_EQ(two.record().status, "completed");
  const double f1 = one.final("pull", "hold.reaction"), f2 = two.final("pull", "hold.reaction");
  ASSERT_GT(std::fabs(f1), 0.0);
  EXPECT_NEAR(f2, f1, 1e-9 * std::fabs(f1));
  EXPECT_EQ(test::read_text(dir / "two" / "force.csv"), test::read_text(dir / "again" / "force.csv"));
  const State& a = one.model().state();
  const State& b = two.model().state();
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a.pz[i], b.pz[i], 1e-12);
}

}  // namespace
}  // namespace myodem
