// BondSpring force kernels: linear axial springs, bilinear in compression.
//
// Header-only so that the plugin and the benchmarks run the same code. One
// tight loop over contiguous bond arrays; the only per-bond choice is the
// tension/compression stiffness, written as a select.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "myodem/model.h"
#include "myodem/plugin.h"

namespace myodem {

// The sum of part(begin, end) over the chunks [c chunk, (c + 1) chunk) of
// [0, n), the chunks computed on up to `threads` threads and their sums
// added in chunk order: the same bits on any number of threads (BondSpring's
// elastic energy). One chunk or less: part(0, n) itself.
template <class Part>
double sum_in_chunks(std::size_t n, std::size_t chunk, int threads, const Part& part) {
  const std::size_t chunks = (n + chunk - 1) / chunk;
  if (chunks <= 1) return part(std::size_t{0}, n);
  std::vector<double> sums(chunks);
  run_tasks(threads, chunks,
            [&](std::size_t c) { sums[c] = part(c * chunk, std::min(n, (c + 1) * chunk)); });
  double total = 0.0;
  for (double x : sums) total += x;
  return total;
}

// The reference loop: adds, for each bond b between i = first[b] and
// j = second[b], the spring force k_eff * dl * u to element i and its
// opposite to element j, with u the unit vector from i to j,
// dl = |x_j - x_i| - rest_length[b] (m) and k_eff = stiffness[b] in tension
// (dl > 0), compression_ratio * stiffness[b] otherwise (N/m). A stretched
// spring pulls its two elements together. Bond lengths must be > 0.
// The tension/compression choice is a choice of factor (k * 1.0 == k): GCC
// 12 turns `dl > 0 ? k : k * r` into a jump, mispredicted about every other
// bond in a moving lattice (bench/README.md).
inline void reference_spring_forces(
    std::size_t nbonds, const Index* __restrict first,
    const Index* __restrict second, const double* __restrict rest_length,
    const double* __restrict stiffness, double compression_ratio,
    const double* __restrict px, const double* __restrict py,
    const double* __restrict pz, double* __restrict fx, double* __restrict fy,
    double* __restrict fz) {
  for (std::size_t b = 0; b < nbonds; ++b) {
    const Index i = first[b];
    const Index j = second[b];
    const double dx = px[j] - px[i];
    const double dy = py[j] - py[i];
    const double dz = pz[j] - pz[i];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double elongation = length - rest_length[b];
    const double factor = elongation > 0.0 ? 1.0 : compression_ratio;
    const double scale = stiffness[b] * factor * elongation / length;
    fx[i] += scale * dx;
    fy[i] += scale * dy;
    fz[i] += scale * dz;
    fx[j] -= scale * dx;
    fy[j] -= scale * dy;
    fz[j] -= scale * dz;
  }
}

namespace detail {
inline constexpr std::size_t kSpringBlock = 256;

// Blocked two-pass kernel: for each block of 256 bonds, pass 1 computes the
// bond forces into stack arrays (no stores into fx/fy/fz, so GCC vectorises
// it: packed sqrt and div), pass 2 adds them to the elements: the j side
// bond by bond, the i side summed over each run of bonds with the same first
// element (bonds are sorted by first element) and added once, which breaks
// the store-to-load chain on fx[i]. Same result as the reference loop up
// to rounding (~1e-13 relative), deterministic.
[[gnu::always_inline]] inline void blocked_spring_forces(
    std::size_t nbonds, const Index* __restrict first,
    const Index* __restrict second, const double* __restrict rest_length,
    const double* __restrict stiffness, double compression_ratio,
    const double* __restrict px, const double* __restrict py,
    const double* __restrict pz, double* __restrict fx, double* __restrict fy,
    double* __restrict fz) {
  alignas(64) double bond_fx[kSpringBlock], bond_fy[kSpringBlock], bond_fz[kSpringBlock];
  for (std::size_t b0 = 0; b0 < nbonds; b0 += kSpringBlock) {
    const std::size_t m = nbonds - b0 < kSpringBlock ? nbonds - b0 : kSpringBlock;
    const Index* __restrict fi = first + b0;
    const Index* __restrict se = second + b0;
    const double* __restrict l0 = rest_length + b0;
    const double* __restrict k = stiffness + b0;
    // pass 1: bond forces (vectorised)
    for (std::size_t c = 0; c < m; ++c) {
      const Index i = fi[c], j = se[c];
      const double dx = px[j] - px[i];
      const double dy = py[j] - py[i];
      const double dz = pz[j] - pz[i];
      const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double elongation = length - l0[c];
      const double factor = elongation > 0.0 ? 1.0 : compression_ratio;
      const double scale = k[c] * factor * elongation / length;
      bond_fx[c] = scale * dx;
      bond_fy[c] = scale * dy;
      bond_fz[c] = scale * dz;
    }
    // pass 2: scatter
    for (std::size_t c = 0; c < m; ++c) {
      const Index j = se[c];
      fx[j] -= bond_fx[c];
      fy[j] -= bond_fy[c];
      fz[j] -= bond_fz[c];
    }
    Index run = fi[0];
    double sum_x = 0.0, sum_y = 0.0, sum_z = 0.0;
    for (std::size_t c = 0; c < m; ++c) {
      const Index i = fi[c];
      if (i != run) {
        fx[run] += sum_x;
        fy[run] += sum_y;
        fz[run] += sum_z;
        sum_x = sum_y = sum_z = 0.0;
        run = i;
      }
      sum_x += bond_fx[c];
      sum_y += bond_fy[c];
      sum_z += bond_fz[c];
    }
    fx[run] += sum_x;
    fy[run] += sum_y;
    fz[run] += sum_z;
  }
}

inline void blocked_spring_forces_baseline(
    std::size_t nbonds, const Index* first, const Index* second, const double* rest_length,
    const double* stiffness, double compression_ratio, const double* px, const double* py,
    const double* pz, double* fx, double* fy, double* fz) {
  blocked_spring_forces(nbonds, first, second, rest_length, stiffness, compression_ratio, px, py, pz, fx, fy,
                        fz);
}

#if defined(__x86_64__) && defined(__GNUC__)
// the same loop for AVX2 (four bonds per vsqrtpd/vdivpd), no FMA: the same
// bits as the baseline build on every machine
__attribute__((target("avx2"))) inline void blocked_spring_forces_avx2(
    std::size_t nbonds, const Index* first, const Index* second, const double* rest_length,
    const double* stiffness, double compression_ratio, const double* px, const double* py,
    const double* pz, double* fx, double* fy, double* fz) {
  blocked_spring_forces(nbonds, first, second, rest_length, stiffness, compression_ratio, px, py, pz, fx, fy,
                        fz);
}
#endif
}  // namespace detail

// The BondSpring kernel: the blocked two-pass loop, compiled for AVX2 and
// chosen at run time where the CPU has it (the default build runs on any
// x86-64). Forces as reference_spring_forces up to rounding.
inline void accumulate_spring_forces(
    std::size_t nbonds, const Index* first, const Index* second, const double* rest_length,
    const double* stiffness, double compression_ratio, const double* px, const double* py,
    const double* pz, double* fx, double* fy, double* fz) {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool has_avx2 = __builtin_cpu_supports("avx2");
  if (has_avx2) {
    detail::blocked_spring_forces_avx2(nbonds, first, second, rest_length, stiffness, compression_ratio, px, py,
                                       pz, fx, fy, fz);
    return;
  }
#endif
  detail::blocked_spring_forces_baseline(nbonds, first, second, rest_length, stiffness, compression_ratio, px,
                                         py, pz, fx, fy, fz);
}

// Same as accumulate_spring_forces plus an axial dashpot per bond:
// damping[b] (N s/m) times the relative velocity of j with respect to i
// along u, added to the spring force (a separating pair is held back).
inline void accumulate_damped_spring_forces(
    std::size_t nbonds, const Index* __restrict first,
    const Index* __restrict second, const double* __restrict rest_length,
    const double* __restrict stiffness, const double* __restrict damping,
    double compression_ratio, const double* __restrict px,
    const double* __restrict py, const double* __restrict pz,
    const double* __restrict vx, const double* __restrict vy,
    const double* __restrict vz, double* __restrict fx, double* __restrict fy,
    double* __restrict fz) {
  for (std::size_t b = 0; b < nbonds; ++b) {
    const Index i = first[b];
    const Index j = second[b];
    const double dx = px[j] - px[i];
    const double dy = py[j] - py[i];
    const double dz = pz[j] - pz[i];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv_length = 1.0 / length;
    const double elongation = length - rest_length[b];
    const double k_eff = stiffness[b] * (elongation > 0.0 ? 1.0 : compression_ratio);
    // relative velocity along the bond, positive when separating
    const double separation_rate =
        ((vx[j] - vx[i]) * dx + (vy[j] - vy[i]) * dy + (vz[j] - vz[i]) * dz) *
        inv_length;
    const double scale =
        (k_eff * elongation + damping[b] * separation_rate) * inv_length;
    const double force_x = scale * dx;
    const double force_y = scale * dy;
    const double force_z = scale * dz;
    fx[i] += force_x;
    fy[i] += force_y;
    fz[i] += force_z;
    fx[j] -= force_x;
    fy[j] -= force_y;
    fz[j] -= force_z;
  }
}

}  // namespace myodem
