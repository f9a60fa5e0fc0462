// BondSpring force kernels: linear axial springs, bilinear in compression.
//
// Header-only so that the plugin and the benchmarks run the same code. One
// tight loop over contiguous bond arrays; the only per-bond choice is the
// tension/compression stiffness, written as a select.
#pragma once

#include <cmath>
#include <cstddef>

#include "myodem/model.h"

namespace myodem {

// Adds, for each bond b between i = first[b] and j = second[b], the spring
// force k_eff * dl * u to element i and its opposite to element j, with
// u the unit vector from i to j, dl = |x_j - x_i| - rest_length[b] (m) and
// k_eff = stiffness[b] in tension (dl > 0), compression_ratio * stiffness[b]
// otherwise (N/m). A stretched spring pulls its two elements together.
// Bond lengths must be > 0 (rest lengths are; two elements never coincide).
inline void accumulate_spring_forces(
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
    const double k = stiffness[b];
    const double k_eff = elongation > 0.0 ? k : k * compression_ratio;
    // k_eff * dl * u, with u = d / length
    const double scale = k_eff * elongation / length;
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
    const double k = stiffness[b];
    const double k_eff = elongation > 0.0 ? k : k * compression_ratio;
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
