// Symplectic Euler over the SoA arrays.
#include "integrator.h"

#include <algorithm>
#include <cmath>

namespace myodem {

namespace {
// elements below which threads cost more than they save
constexpr std::size_t kParallelMinimum = 4096;
}  // namespace

void clear_forces(State& s, int threads) {
  const long long n = static_cast<long long>(s.size());
  double* __restrict fx = s.fx.data();
  double* __restrict fy = s.fy.data();
  double* __restrict fz = s.fz.data();
  if (threads > 1 && s.size() >= kParallelMinimum) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (long long i = 0; i < n; ++i) fx[i] = fy[i] = fz[i] = 0.0;
    return;
  }
  std::fill(s.fx.begin(), s.fx.end(), 0.0);
  std::fill(s.fy.begin(), s.fy.end(), 0.0);
  std::fill(s.fz.begin(), s.fz.end(), 0.0);
}

void integrate_symplectic_euler(State& s, double dt, double damping,
                                const std::vector<Index>& prescribed, int threads) {
  const std::size_t n = s.size();
  const double keep = (1.0 - 0.5 * damping * dt) / (1.0 + 0.5 * damping * dt);
  const double gain = dt / (1.0 + 0.5 * damping * dt);
  // prescribed elements: remember their state, overwrite after the loop
  // (keeps the main loop branch-free)
  struct Saved {
    Index i;
    double x, y, z, vx, vy, vz;
  };
  // reused from step to step: no allocation on the hot path
  static thread_local std::vector<Saved> saved_buffer;
  if (saved_buffer.size() < prescribed.size()) saved_buffer.resize(prescribed.size());
  Saved* saved = saved_buffer.data();
  for (std::size_t k = 0; k < prescribed.size(); ++k) {
    const Index i = prescribed[k];
    saved[k] = {i, s.px[i], s.py[i], s.pz[i], s.vx[i], s.vy[i], s.vz[i]};
  }
  double* __restrict px = s.px.data();
  double* __restrict py = s.py.data();
  double* __restrict pz = s.pz.data();
  double* __restrict vx = s.vx.data();
  double* __restrict vy = s.vy.data();
  double* __restrict vz = s.vz.data();
  const double* __restrict fx = s.fx.data();
  const double* __restrict fy = s.fy.data();
  const double* __restrict fz = s.fz.data();
  const double* __restrict inv_mass = s.inv_mass.data();
  const long long count = static_cast<long long>(n);
  auto advance = [=](long long i) __attribute__((always_inline)) {
    const double a = gain * inv_mass[i];
    vx[i] = keep * vx[i] + a * fx[i];
    vy[i] = keep * vy[i] + a * fy[i];
    vz[i] = keep * vz[i] + a * fz[i];
    px[i] += dt * vx[i];
    py[i] += dt * vy[i];
    pz[i] += dt * vz[i];
  };
  // the serial loop stays outside OpenMP: even a team of one costs about a
  // microsecond a step, ten times a small model's whole step
  if (threads > 1 && n >= kParallelMinimum) {
#pragma omp parallel for simd num_threads(threads) schedule(static)
    for (long long i = 0; i < count; ++i) advance(i);
  } else {
    for (long long i = 0; i < count; ++i) advance(i);
  }
  for (std::size_t k = 0; k < prescribed.size(); ++k) {
    const Saved& p = saved[k];
    vx[p.i] = p.vx;
    vy[p.i] = p.vy;
    vz[p.i] = p.vz;
    px[p.i] = p.x + dt * p.vx;
    py[p.i] = p.y + dt * p.vy;
    pz[p.i] = p.z + dt * p.vz;
  }
}

double stable_time_step(const State& s, std::span<const double> k, double safety_factor) {
  double omega2 = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.prescribed[i]) continue;
    omega2 = std::max(omega2, 2.0 * k[i] * s.inv_mass[i]);
  }
  if (omega2 <= 0.0) return 0.0;
  return safety_factor * 2.0 / std::sqrt(omega2);
}

}  // namespace myodem
