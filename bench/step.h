// One time step of the lattice as the host runs it for BondSpring alone:
// clear forces, BondSpring kernel, symplectic Euler.
#pragma once

#include <algorithm>
#include <cstddef>

#include "BondSpring/bond_spring_kernel.h"
#include "BondSpring/packed_spring_kernel.h"
#include "lattice.h"

namespace myodem::bench {

// the signature of accumulate_spring_forces
using SpringKernel = void (*)(std::size_t, const Index*, const Index*,
                              const double*, const double*, double,
                              const double*, const double*, const double*,
                              double*, double*, double*);

// the shipped kernel (plugins/BondSpring: PackedSprings, the packed layout
// and AVX2 arithmetic; its pack of the positions and unpack of the forces
// are inside the call, as in the plugin), as a kernel of this signature
inline void packed_kernel(std::size_t, const Index*, const Index*, const double*, const double*,
                          double, const double* px, const double* py, const double* pz,
                          double* fx, double* fy, double* fz);

// the shipped kernel, the previous blocked two-pass kernel (AVX2 chosen at
// run time), the same loop for baseline x86-64 only, and the plain
// reference loop, by name
struct NamedKernel {
  const char* name;
  SpringKernel kernel;
};
inline constexpr NamedKernel kKernels[] = {
    {"shipped", &packed_kernel},
    {"blocked", &accumulate_spring_forces},
    {"baseline", &detail::blocked_spring_forces_baseline},
    {"reference", &reference_spring_forces},
};

// the packed layout of the lattice being timed (one at a time)
inline PackedSprings& packed_springs() {
  static PackedSprings packed;
  return packed;
}
inline void prepare_packed(const Lattice& L, int threads = 1) {
  packed_springs().build(L.size(), L.first, L.second, L.rest_length, L.stiffness,
                         L.options.compression_ratio, threads);
}
inline void packed_kernel(std::size_t, const Index*, const Index*, const double*, const double*,
                          double, const double* px, const double* py, const double* pz,
                          double* fx, double* fy, double* fz) {
  packed_springs().accumulate(px, py, pz, fx, fy, fz);
}

inline void clear_forces(Lattice& L) {
  std::fill(L.fx.begin(), L.fx.end(), 0.0);
  std::fill(L.fy.begin(), L.fy.end(), 0.0);
  std::fill(L.fz.begin(), L.fz.end(), 0.0);
}

template <SpringKernel Kernel = &accumulate_spring_forces>
inline void spring_forces(Lattice& L) {
  Kernel(L.bond_count(), L.first.data(), L.second.data(),
                           L.rest_length.data(), L.stiffness.data(),
                           L.options.compression_ratio, L.px.data(), L.py.data(),
                           L.pz.data(), L.fx.data(), L.fy.data(), L.fz.data());
}

// symplectic (semi-implicit) Euler: v += f/m dt, then x += v dt
inline void integrate(Lattice& L, double dt) {
  const std::size_t n = L.size();
  double* __restrict px = L.px.data();
  double* __restrict py = L.py.data();
  double* __restrict pz = L.pz.data();
  double* __restrict vx = L.vx.data();
  double* __restrict vy = L.vy.data();
  double* __restrict vz = L.vz.data();
  const double* __restrict fx = L.fx.data();
  const double* __restrict fy = L.fy.data();
  const double* __restrict fz = L.fz.data();
  const double* __restrict inv_mass = L.inv_mass.data();
  for (std::size_t i = 0; i < n; ++i) {
    const double a = dt * inv_mass[i];
    vx[i] += a * fx[i];
    vy[i] += a * fy[i];
    vz[i] += a * fz[i];
    px[i] += dt * vx[i];
    py[i] += dt * vy[i];
    pz[i] += dt * vz[i];
  }
}

template <SpringKernel Kernel = &accumulate_spring_forces>
inline void step(Lattice& L, double dt) {
  clear_forces(L);
  spring_forces<Kernel>(L);
  integrate(L, dt);
}

}  // namespace myodem::bench
