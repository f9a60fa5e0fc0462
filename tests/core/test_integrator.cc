// The host's integrator and force clear (core/src/integrator.h) against the
// plain loop of their documented formula, bit for bit: the vectorised
// loops (AVX2 where the CPU has it, and the baseline x86-64 one, forced
// with integrator_baseline_only) and their threaded split must all give the
// same bits as this scalar loop, for any element count (a remainder after
// the vectors) and any thread count.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "integrator.h"

namespace myodem {
namespace {

State random_state(std::size_t n) {
  State s;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto* a : {&s.px, &s.py, &s.pz, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz, &s.inv_mass}) {
    a->resize(n);
    for (double& x : *a) x = u(rng);
  }
  for (double& m : s.inv_mass) m = 1.0 + std::abs(m);  // 1/kg, positive
  s.prescribed.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.prescribed[i] = i % 7 == 3;  // some held elements
  return s;
}

// v <- keep v + gain f/m (held: v kept), x <- x + dt v, in this order of operations
void reference(State& s, double dt, double damping) {
  const double keep = (1.0 - 0.5 * damping * dt) / (1.0 + 0.5 * damping * dt);
  const double gain = dt / (1.0 + 0.5 * damping * dt);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double a = gain * s.inv_mass[i];
    double* v[3] = {&s.vx[i], &s.vy[i], &s.vz[i]};
    double* x[3] = {&s.px[i], &s.py[i], &s.pz[i]};
    const double f[3] = {s.fx[i], s.fy[i], s.fz[i]};
    for (int c = 0; c < 3; ++c) {
      if (!s.prescribed[i]) *v[c] = keep * *v[c] + a * f[c];
      *x[c] += dt * *v[c];
    }
  }
}

TEST(Integrator, TheSameBitsAsThePlainLoopForAnyCountAndThreads) {
  for (bool baseline : {false, true})
  for (std::size_t n : {1, 3, 8, 15, 1037}) {
    for (int threads : {1, 2, 3}) {
      SCOPED_TRACE(n);
      SCOPED_TRACE(threads);
      SCOPED_TRACE(baseline);
      integrator_baseline_only(baseline);
      State a = random_state(n), b = random_state(n);
      for (int step = 0; step < 3; ++step) {
        integrate_symplectic_euler(a, 1e-3, 200.0, threads);
        reference(b, 1e-3, 200.0);
      }
      EXPECT_EQ(a.px, b.px);
      EXPECT_EQ(a.py, b.py);
      EXPECT_EQ(a.pz, b.pz);
      EXPECT_EQ(a.vx, b.vx);
      EXPECT_EQ(a.vy, b.vy);
      EXPECT_EQ(a.vz, b.vz);
      EXPECT_NE(a.px, random_state(n).px);  // it moved
      clear_forces(a, threads);
      EXPECT_EQ(a.fx, std::vector<double>(n, 0.0));
      EXPECT_EQ(a.fy, std::vector<double>(n, 0.0));
      EXPECT_EQ(a.fz, std::vector<double>(n, 0.0));
    }
  }
  integrator_baseline_only(false);
}

}  // namespace
}  // namespace myodem
