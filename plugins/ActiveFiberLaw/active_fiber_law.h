// ActiveFiberLaw: the active force/length law of a muscle fiber spring
// (Roux et al., equation 1), and the kernel that applies it to a family.
#pragma once

#include <cmath>
#include <cstddef>

#include "myodem/model.h"

namespace myodem {

// Active (contractile) force of one fiber spring, N:
//   alpha * fmax * (1 - (dl/lc)^2)   if -lc <= dl <= lc,   0 otherwise
// alpha activation (1), fmax peak force (N), dl = l - l0 (m), lc > 0 (m).
inline double active_force(double alpha, double fmax, double dl, double lc) {
  const double x = dl / lc;
  const double parabola = alpha * fmax * (1.0 - x * x);
  return (x >= -1.0 && x <= 1.0) ? parabola : 0.0;
}

// Adds the active force of every spring b between i = first[b] and
// j = second[b]: F * u on i and -F * u on j, u the unit vector from i to j,
// so the law pulls the two elements together. critical_elongation[b] = lc.
// Returns the sum of the forces (N).
inline double accumulate_active_forces(
    std::size_t nbonds, const Index* __restrict first,
    const Index* __restrict second, const double* __restrict rest_length,
    const double* __restrict critical_elongation, double alpha, double fmax,
    const double* __restrict px, const double* __restrict py,
    const double* __restrict pz, double* __restrict fx, double* __restrict fy,
    double* __restrict fz) {
  double total = 0.0;
  for (std::size_t b = 0; b < nbonds; ++b) {
    const Index i = first[b];
    const Index j = second[b];
    const double dx = px[j] - px[i];
    const double dy = py[j] - py[i];
    const double dz = pz[j] - pz[i];
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double force = active_force(alpha, fmax, length - rest_length[b],
                                      critical_elongation[b]);
    total += force;
    const double scale = force / length;
    fx[i] += scale * dx;
    fy[i] += scale * dy;
    fz[i] += scale * dz;
    fx[j] -= scale * dx;
    fy[j] -= scale * dy;
    fz[j] -= scale * dz;
  }
  return total;
}

}  // namespace myodem
