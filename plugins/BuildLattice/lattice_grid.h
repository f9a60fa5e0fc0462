// The cubic lattice of BuildLattice, as plain index arrays.
//
// Header-only and free of the SDK, so that BuildLattice (which turns it into
// spheres and bonds of a Model) and the kernel benchmarks in bench/ (which use
// plain arrays) build exactly the same elements in the same order and the
// same bonds in the same order.
//
// Grid point (i, j, k), 0 <= i < nx, 0 <= j < ny, 0 <= k < nz, has the natural
// id g = i + nx*(j + ny*k) and sits at (i, j, k) * spacing. Each grid point is
// bonded to every neighbour within sqrt(2)*spacing: the 6 face neighbours
// (offset of squared norm 1) and the 12 edge neighbours (squared norm 2), each
// bond once. With `morton` the elements are numbered along a Morton (Z-order)
// curve of (i, j, k) instead of the natural order.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace myodem::lattice {

// the 9 "forward" neighbour offsets (dz, dy, dx lexicographically > 0) of
// squared norm 1 or 2; with their opposites they are the 18 neighbours
struct Offset {
  int dx, dy, dz;
};
inline constexpr Offset kForwardOffsets[9] = {
    {1, 0, 0},                                // face x
    {-1, 1, 0}, {0, 1, 0}, {1, 1, 0},         // face y, edges in xy
    {0, -1, 1}, {-1, 0, 1}, {0, 0, 1},        // edges in yz, xz, face z
    {1, 0, 1}, {0, 1, 1},                     // edges in xz, yz
};

// Number of bonds of an nx*ny*nz lattice (face + edge neighbours).
inline std::size_t bond_count(long long nx, long long ny, long long nz) {
  const long long face =
      (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1);
  const long long edge = 2 * ((nx - 1) * (ny - 1) * nz + (nx - 1) * ny * (nz - 1) +
                              nx * (ny - 1) * (nz - 1));
  return static_cast<std::size_t>(face + edge);
}

// spreads the low 21 bits of v so that bit b lands on bit 3b
inline std::uint64_t spread_bits_3(std::uint64_t v) {
  v &= 0x1fffffULL;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}

// Morton (Z-order) code of a grid point, coordinates < 2^21
inline std::uint64_t morton_code(std::uint32_t i, std::uint32_t j,
                                 std::uint32_t k) {
  return spread_bits_3(i) | spread_bits_3(j) << 1 | spread_bits_3(k) << 2;
}

struct Grid {
  int nx = 0, ny = 0, nz = 0;
  // order[e] = natural id of element e (n); rank[g] = element of natural id g
  std::vector<std::uint32_t> order, rank;
  // bonds (nb): first < second, sorted by (first, second)
  std::vector<std::uint32_t> first, second;

  std::size_t size() const { return order.size(); }
  int i_of(std::uint32_t g) const { return static_cast<int>(g % nx); }
  int j_of(std::uint32_t g) const { return static_cast<int>((g / nx) % ny); }
  int k_of(std::uint32_t g) const {
    return static_cast<int>(g / (static_cast<std::uint32_t>(nx) * ny));
  }
};

// Builds the element order and the bond list of an nx*ny*nz lattice.
// Throws std::invalid_argument for sizes that do not fit 32-bit indices.
inline Grid make_grid(int nx, int ny, int nz, bool morton) {
  if (nx < 1 || ny < 1 || nz < 1)
    throw std::invalid_argument("lattice dimensions must be >= 1");
  constexpr long long kMaxSide = 1 << 21;  // Morton code: 21 bits per axis
  if (nx >= kMaxSide || ny >= kMaxSide || nz >= kMaxSide)
    throw std::invalid_argument("lattice side longer than 2^21 - 1 elements");
  const long long n = 1LL * nx * ny * nz;
  if (n > 0xffffffffLL || bond_count(nx, ny, nz) > 0xffffffffULL)
    throw std::invalid_argument("lattice of " + std::to_string(n) +
                                " elements does not fit 32-bit indices");
  Grid grid;
  grid.nx = nx;
  grid.ny = ny;
  grid.nz = nz;
  grid.order.resize(n);
  std::iota(grid.order.begin(), grid.order.end(), 0u);
  if (morton) {
    std::vector<std::uint64_t> code(n);
    for (long long g = 0; g < n; ++g) {
      const auto gg = static_cast<std::uint32_t>(g);
      code[g] = morton_code(grid.i_of(gg), grid.j_of(gg), grid.k_of(gg));
    }
    std::sort(grid.order.begin(), grid.order.end(),
              [&](std::uint32_t a, std::uint32_t b) { return code[a] < code[b]; });
  }
  grid.rank.resize(n);
  for (std::uint32_t e = 0; e < n; ++e) grid.rank[grid.order[e]] = e;

  // bonds: every forward offset of every grid point, as element pairs
  const std::size_t nb = bond_count(nx, ny, nz);
  std::vector<std::uint64_t> pairs;  // first << 32 | second, for one sort
  pairs.reserve(nb);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::uint32_t a = grid.rank[i + nx * (j + ny * k)];
        for (const Offset& o : kForwardOffsets) {
          const int i2 = i + o.dx, j2 = j + o.dy, k2 = k + o.dz;
          if (i2 < 0 || i2 >= nx || j2 < 0 || j2 >= ny || k2 >= nz) continue;
          const std::uint32_t b = grid.rank[i2 + nx * (j2 + ny * k2)];
          const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
          pairs.push_back(lo << 32 | hi);
        }
      }
  std::sort(pairs.begin(), pairs.end());
  grid.first.resize(pairs.size());
  grid.second.resize(pairs.size());
  for (std::size_t b = 0; b < pairs.size(); ++b) {
    grid.first[b] = static_cast<std::uint32_t>(pairs[b] >> 32);
    grid.second[b] = static_cast<std::uint32_t>(pairs[b] & 0xffffffffu);
  }
  return grid;
}

}  // namespace myodem::lattice
