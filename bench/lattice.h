// The BuildLattice lattice in plain arrays, for the kernel benchmarks.
//
// Elements and bonds come from plugins/BuildLattice/lattice_grid.h, the same
// generator BuildLattice uses, so a benchmark runs exactly the lattice a
// <BuildLattice> element builds (same element order, same bond order). What
// BuildLattice gets from the host (mass from ODE's dMassSetSphere, rest length
// from add_bond, stiffness from BondSpring's k = E*A/l0) is computed here the
// same way, without the host.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "BuildLattice/lattice_grid.h"
#include "myodem/model.h"  // myodem::Index

namespace myodem::bench {

struct LatticeOptions {
  int nx = 25, ny = 20, nz = 20;
  bool morton = false;
  double spacing_m = 1e-3;
  double radius_m = 0.5e-3;
  double density = 1000.0;             // kg/m^3
  double face_stiffness = 100.0;       // N/m; BondSpring: k = E*A/l0, so an
                                       // edge bond gets face_stiffness/sqrt(2)
  double compression_ratio = 1.0;      // 1, as LAMMPS's harmonic bond
  double initial_speed = 1e-3;         // m/s, each velocity component uniform in +-
  std::uint64_t seed = 12345;
};

struct Lattice {
  LatticeOptions options;
  // per element (n)
  std::vector<double> px, py, pz;  // m
  std::vector<double> vx, vy, vz;  // m/s
  std::vector<double> fx, fy, fz;  // N
  std::vector<double> inv_mass;    // 1/kg
  double mass = 0.0;               // kg, the same for all
  // per bond (nb)
  std::vector<Index> first, second;
  std::vector<double> rest_length;  // m
  std::vector<double> stiffness;    // N/m

  std::size_t size() const { return px.size(); }
  std::size_t bond_count() const { return first.size(); }
};

inline Lattice make_lattice(const LatticeOptions& o) {
  const lattice::Grid grid = lattice::make_grid(o.nx, o.ny, o.nz, o.morton);
  Lattice L;
  L.options = o;
  const std::size_t n = grid.size();
  L.px.resize(n);
  L.py.resize(n);
  L.pz.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    const std::uint32_t g = grid.order[e];
    L.px[e] = grid.i_of(g) * o.spacing_m;
    L.py[e] = grid.j_of(g) * o.spacing_m;
    L.pz[e] = grid.k_of(g) * o.spacing_m;
  }
  // dMassSetSphere: mass = density * 4/3 pi r^3
  L.mass = o.density * 4.0 / 3.0 * std::numbers::pi * o.radius_m * o.radius_m *
           o.radius_m;
  L.inv_mass.assign(n, 1.0 / L.mass);
  L.fx.assign(n, 0.0);
  L.fy.assign(n, 0.0);
  L.fz.assign(n, 0.0);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> speed(-o.initial_speed, o.initial_speed);
  L.vx.resize(n);
  L.vy.resize(n);
  L.vz.resize(n);
  for (std::size_t e = 0; e < n; ++e) {
    L.vx[e] = speed(rng);
    L.vy[e] = speed(rng);
    L.vz[e] = speed(rng);
  }
  L.first.assign(grid.first.begin(), grid.first.end());
  L.second.assign(grid.second.begin(), grid.second.end());
  const std::size_t nb = L.first.size();
  L.rest_length.resize(nb);
  L.stiffness.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Index i = L.first[b], j = L.second[b];
    const double dx = L.px[j] - L.px[i], dy = L.py[j] - L.py[i],
                 dz = L.pz[j] - L.pz[i];
    L.rest_length[b] = std::sqrt(dx * dx + dy * dy + dz * dz);
    L.stiffness[b] = o.face_stiffness * o.spacing_m / L.rest_length[b];
  }
  return L;
}

// Writes the lattice as a LAMMPS data file (atom_style bond, units si): one
// atom type, bond type 1 = face bonds (r0 = spacing), bond type 2 = edge
// bonds (r0 = sqrt(2)*spacing), atom IDs = element index + 1, with the
// current velocities. LAMMPS's harmonic bond is E = K (r - r0)^2, i.e. a
// force 2K(r - r0): K = stiffness / 2 (see bond_coeff_K()).
inline double bond_coeff_K(const Lattice& L, int type) {
  return 0.5 * L.options.face_stiffness / (type == 1 ? 1.0 : std::sqrt(2.0));
}

inline void write_lammps_data(const Lattice& L, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out.precision(17);
  const LatticeOptions& o = L.options;
  const double s = o.spacing_m;
  out << "LAMMPS data file: myodem BuildLattice " << o.nx << "x" << o.ny << "x"
      << o.nz << (o.morton ? " morton" : " natural") << " order\n\n";
  out << L.size() << " atoms\n" << L.bond_count() << " bonds\n";
  out << "1 atom types\n2 bond types\n\n";
  out << -s << " " << o.nx * s << " xlo xhi\n";
  out << -s << " " << o.ny * s << " ylo yhi\n";
  out << -s << " " << o.nz * s << " zlo zhi\n\n";
  out << "Masses\n\n1 " << L.mass << "\n\n";
  out << "Atoms # bond\n\n";
  for (std::size_t e = 0; e < L.size(); ++e)
    out << e + 1 << " 1 1 " << L.px[e] << " " << L.py[e] << " " << L.pz[e] << "\n";
  out << "\nVelocities\n\n";
  for (std::size_t e = 0; e < L.size(); ++e)
    out << e + 1 << " " << L.vx[e] << " " << L.vy[e] << " " << L.vz[e] << "\n";
  out << "\nBonds\n\n";
  for (std::size_t b = 0; b < L.bond_count(); ++b) {
    const int type = L.rest_length[b] < 1.2 * s ? 1 : 2;
    out << b + 1 << " " << type << " " << L.first[b] + 1 << " " << L.second[b] + 1
        << "\n";
  }
  if (!out) throw std::runtime_error("error writing " + path);
}

}  // namespace myodem::bench
