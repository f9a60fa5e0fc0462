// Symplectic Euler over the SoA arrays.
#include "integrator.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "myodem/plugin.h"

namespace myodem {

namespace {
// all bits set if flag != 0: the mask of select_bits
inline std::uint64_t all_ones_if(std::uint8_t flag) { return -static_cast<std::uint64_t>(flag != 0); }
// `when_set` where mask is all ones, `otherwise` where it is zero, bit for
// bit: GCC 12 vectorises this blend, not a ?: on doubles in the loop
inline double select_bits(std::uint64_t mask, double when_set, double otherwise) {
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(when_set) & mask) |
                               (std::bit_cast<std::uint64_t>(otherwise) & ~mask));
}
// fn(begin, end) for thread t's elements [t n / T, (t + 1) n / T) on T
// threads: the one split of the force clear and the integration, so that
// each thread clears the force lines its core read in the last integration
// (run_tasks: thread t runs task t, the same at every call)
template <class Fn>
void for_each_thread_range(int threads, long long n, const Fn& fn) {
  const auto T = static_cast<std::size_t>(threads), count = static_cast<std::size_t>(n);
  run_tasks(threads, T, [&](std::size_t t) {
    fn(static_cast<long long>(thread_range_start(t, T, count)), static_cast<long long>(thread_range_start(t + 1, T, count)));
  });
}
}  // namespace

void clear_forces(State& s, int threads) {
  const long long n = static_cast<long long>(s.size());
  double* __restrict fx = s.fx.data();
  double* __restrict fy = s.fy.data();
  double* __restrict fz = s.fz.data();
  if (threads > 1) {  // the caller decides (Context::threads_for)
    for_each_thread_range(threads, n, [&](long long begin, long long end) {
      for (long long i = begin; i < end; ++i) fx[i] = fy[i] = fz[i] = 0.0;
    });
    return;
  }
  std::fill(s.fx.begin(), s.fx.end(), 0.0);
  std::fill(s.fy.begin(), s.fy.end(), 0.0);
  std::fill(s.fz.begin(), s.fz.end(), 0.0);
}

namespace {
// Symplectic Euler over elements [begin, end), with __restrict parameters
// so that GCC vectorises it: written as a lambda capturing the pointers
// (until 2026-12-23) the loop stayed scalar, 2.7 ns an element at any model
// size (bench/README.md, "Threads inside a run"). Inlined into a baseline
// and an AVX2 function (chosen at run time); -ffp-contract=off (the kernel
// flags) keeps the same operations in both, so the same bits
// (tests/core/test_integrator.cc runs both). A prescribed element keeps the
// velocity its constraint set: a select, not a branch, and not a serial
// save and restore around the loop (with threads, a serial pass over
// prescribed elements scattered through the arrays, e.g. a Morton-numbered
// layer, moves their cache lines from core to core every step).
#define MYODEM_ADVANCE_PARAMS                                                                                     \
  long long begin, long long end, double keep, double gain, double dt, double *__restrict px,                      \
      double *__restrict py, double *__restrict pz, double *__restrict vx, double *__restrict vy,                  \
      double *__restrict vz, const double *__restrict fx, const double *__restrict fy,                             \
      const double *__restrict fz, const double *__restrict inv_mass, const std::uint8_t *__restrict prescribed
#define MYODEM_ADVANCE_ARGS begin, end, keep, gain, dt, px, py, pz, vx, vy, vz, fx, fy, fz, inv_mass, prescribed

[[gnu::always_inline]] inline void advance_body(MYODEM_ADVANCE_PARAMS) {
  for (long long i = begin; i < end; ++i) {
    const double a = gain * inv_mass[i];
    const std::uint64_t fixed = all_ones_if(prescribed[i]);
    const double wx = select_bits(fixed, vx[i], keep * vx[i] + a * fx[i]);
    const double wy = select_bits(fixed, vy[i], keep * vy[i] + a * fy[i]);
    const double wz = select_bits(fixed, vz[i], keep * vz[i] + a * fz[i]);
    vx[i] = wx;
    vy[i] = wy;
    vz[i] = wz;
    px[i] += dt * wx;
    py[i] += dt * wy;
    pz[i] += dt * wz;
  }
}

void advance_baseline(MYODEM_ADVANCE_PARAMS) { advance_body(MYODEM_ADVANCE_ARGS); }

#if defined(__x86_64__) && defined(__GNUC__)
#define MYODEM_INTEGRATOR_AVX2 1
__attribute__((target("avx2"))) void advance_avx2(MYODEM_ADVANCE_PARAMS) { advance_body(MYODEM_ADVANCE_ARGS); }
#endif

bool baseline_only = false;  // integrator_baseline_only()

void advance_range(MYODEM_ADVANCE_PARAMS) {
#ifdef MYODEM_INTEGRATOR_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2 && !baseline_only) {
    advance_avx2(MYODEM_ADVANCE_ARGS);
    return;
  }
#endif
  advance_baseline(MYODEM_ADVANCE_ARGS);
}
#undef MYODEM_ADVANCE_PARAMS
#undef MYODEM_ADVANCE_ARGS
}  // namespace

void integrator_baseline_only(bool yes) { baseline_only = yes; }

void integrate_symplectic_euler(State& s, double dt, double damping, int threads) {
  const long long n = static_cast<long long>(s.size());
  const double keep = (1.0 - 0.5 * damping * dt) / (1.0 + 0.5 * damping * dt);
  const double gain = dt / (1.0 + 0.5 * damping * dt);
  auto range = [&](long long begin, long long end) {
    advance_range(begin, end, keep, gain, dt, s.px.data(), s.py.data(), s.pz.data(), s.vx.data(), s.vy.data(),
                  s.vz.data(), s.fx.data(), s.fy.data(), s.fz.data(), s.inv_mass.data(), s.prescribed.data());
  };
  // one thread: run_tasks calls the range in place (no pool, no indirect
  // call); the caller decides the threads (Context::threads_for)
  for_each_thread_range(std::max(1, threads), n, range);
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
