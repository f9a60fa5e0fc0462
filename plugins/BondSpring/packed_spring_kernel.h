// BondSpring's packed kernel: the springs of one family in a kernel-private
// layout, rebuilt once at init.
//
// - Stencil spans first: bonds e -- e + off (either end first) of one task
//   for runs of consecutive model elements e, the lanes between them holes
//   of stiffness 0 (at most kStencilGap - 1 in a row; a span needs
//   kStencilMinBonds bonds). A lattice numbered along its rows (BuildLattice
//   in natural order) is all spans, one per neighbour offset and z-plane or
//   task, but its crossing bonds; an unstructured family has few or none.
//   They run on the host's SoA arrays directly, 8 bonds a chunk (AVX-512
//   where the CPU has it, else two AVX2 vectors, else the scalar loop: the
//   same bits), the positions and forces of 8 consecutive elements at each
//   end read and written as vectors: no gather, no pack, no unpack. Run
//   in blocks of kStencilBlock model elements, every offset's piece of a
//   block after the other, so that a block and its neighbours stay in the
//   cache. 1.6-1.7x the whole step's bond updates per second of the
//   packed layout on the bench lattices (bench/README.md). Every other
//   bond takes the packed layout:
// - Elements: positions and forces as padded xyzw records (32 bytes, one
//   aligned load or store per element access), packed from the host's SoA
//   State at the start of each force call and added back at its end. Only
//   the elements the family's bonds touch are packed (in model order), so
//   a family of a few bonds in a large model costs a few bonds. A task whose
//   elements are consecutive model elements (a whole lattice, a family of
//   consecutively numbered elements) packs and adds back with vector loads
//   and stores and 4x4 transposes instead of element by element (same
//   bits; 4% of the whole step on the bench lattices, bench/README.md).
// - Bonds: groups of 4 (the 4 first indices, the 4 second indices, the 4
//   rest lengths, the 4 stiffnesses: 96 contiguous bytes), in an order where
//   no element is written by two bonds closer than kSpringWindow bonds apart,
//   so that the read-modify-write of a force never waits for the previous
//   one (the bonds of one element would otherwise form a chain of
//   store-to-load forwards). The order is chosen greedily from the bonds
//   sorted by first element, which keeps the locality of the sort.
// - Arithmetic: 4 bonds per AVX2 vector (vsqrtpd, vdivpd), written with
//   intrinsics on the xyzw records (4 loads and a 4x3 transpose instead of
//   24 scalar loads), in two passes over blocks of 32 groups (the scales,
//   then the forces: spring_groups_avx2). No FMA: the operations of the
//   scalar fallback in its order, so both give the same bits. A task of at
//   most kScalarGroups groups (a small model's family) runs the scalar
//   loop, over its real bonds only. (A float reciprocal square root with
//   three Newton steps in double was measured slower than vsqrtpd + vdivpd
//   on the Zen 5 machine of bench/README.md.)
// - Threads: the family's elements are split into `threads` ranges of
//   model elements (cut_); task t owns range t and computes its stencil
//   spans (both ends in it) and the packed bonds with both ends in it, plus
//   one-sided copies of the bonds that cross into another range (it adds
//   only its own end's force; the other range's task adds the other end).
//   No task writes another's elements (a hole lane adds +-0 to elements
//   of its own range only), no serial remainder, and the result is the
//   same bits for a given thread count.
//
// Forces equal reference_spring_forces (bond_spring_kernel.h) up to
// rounding (the summation order differs). Bond lengths must be > 0.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define MYODEM_PACKED_SPRING_X86 1
#endif

#include "myodem/model.h"

namespace myodem {

struct alignas(32) Vec4 {
  double x, y, z, w;
};

// 4 bonds: a[c] -- b[c], c = 0..3
struct alignas(32) SpringGroup {
  Index a[4];
  Index b[4];
  double rest_length[4];  // m
  double stiffness[4];    // N/m, tension
};
static_assert(sizeof(SpringGroup) == 96);

inline constexpr std::size_t kSpringWindow = 16;  // bonds between two writes of one element
inline constexpr std::size_t kSpringLookahead = 64;
// at most this many groups in a task: the scalar loop instead of AVX2
inline constexpr std::size_t kScalarGroups = 4;
// stencil spans (bonds e -- e + off for runs of consecutive elements e): at
// most this many elements from one bond's lower end to the next (the
// elements between are holes), at least this many bonds, and run in blocks
// of this many model elements
inline constexpr std::size_t kStencilGap = 8;
inline constexpr std::size_t kStencilMinBonds = 16;
inline constexpr std::size_t kStencilBlock = 256;
inline constexpr std::size_t kStencilChunk = 8;  // lanes whose forces are added together

namespace detail {

// Greedy order of bonds (given sorted by first element): at each position
// the earliest remaining bond among the next kSpringLookahead whose written
// elements were not written in the last kSpringWindow positions, else the
// earliest remaining one. `one_sided`: only `first` is written.
inline std::vector<std::size_t> spread_writes(const std::vector<Index>& first,
                                              const std::vector<Index>& second,
                                              std::size_t elements, bool one_sided) {
  const std::size_t nb = first.size();
  std::vector<std::size_t> order;
  order.reserve(nb);
  std::vector<long long> last(elements, -1000000);
  std::vector<char> done(nb, 0);
  std::size_t head = 0;
  for (long long pos = 0; pos < static_cast<long long>(nb); ++pos) {
    while (done[head]) ++head;
    std::size_t chosen = head;
    std::size_t seen = 0;
    for (std::size_t c = head; c < nb && seen < kSpringLookahead; ++c) {
      if (done[c]) continue;
      ++seen;
      const bool free_a = last[first[c]] + static_cast<long long>(kSpringWindow) <= pos;
      const bool free_b = one_sided || last[second[c]] + static_cast<long long>(kSpringWindow) <= pos;
      if (free_a && free_b) {
        chosen = c;
        break;
      }
    }
    done[chosen] = 1;
    order.push_back(chosen);
    last[first[chosen]] = pos;
    if (!one_sided) last[second[chosen]] = pos;
  }
  return order;
}

// bonds (in the given order) as groups of 4, padded with bonds between two
// dummy slots (stiffness 0: no force, written only to the dummies)
inline std::vector<SpringGroup> make_groups(const std::vector<std::size_t>& order,
                                            const std::vector<Index>& first,
                                            const std::vector<Index>& second,
                                            const std::vector<double>& rest_length,
                                            const std::vector<double>& stiffness, Index dummy) {
  std::vector<SpringGroup> groups((order.size() + 3) / 4);
  for (std::size_t q = 0; q < groups.size(); ++q)
    for (std::size_t c = 0; c < 4; ++c) {
      const std::size_t k = 4 * q + c;
      SpringGroup& g = groups[q];
      if (k < order.size()) {
        const std::size_t b = order[k];
        g.a[c] = first[b];
        g.b[c] = second[b];
        g.rest_length[c] = rest_length[b];
        g.stiffness[c] = stiffness[b];
      } else {
        g.a[c] = dummy;
        g.b[c] = dummy + 1;
        g.rest_length[c] = 1.0;
        g.stiffness[c] = 0.0;
      }
    }
  return groups;
}

// a spring's force scale (force on the first end = scale x (p2 - p1)): the
// scalar loops' operations in the order the vector ones follow
inline double spring_scale(double length, double rest_length, double stiffness, double compression_ratio) {
  const double elongation = length - rest_length;
  const double factor = elongation > 0.0 ? 1.0 : compression_ratio;
  return stiffness * factor * elongation / length;
}

// scalar version (CPUs without AVX2, and tasks of a few groups): the same
// operations, bond by bond, over the first `nbonds` bond slots (the padding
// after them writes only the dummy slots, so it is skipped)
template <bool kBothSides>
inline void spring_groups_scalar(const SpringGroup* __restrict g, std::size_t nbonds,
                                 double compression_ratio, const Vec4* __restrict p,
                                 Vec4* __restrict f) {
  for (std::size_t k = 0; k < nbonds; ++k) {
    const std::size_t q = k / 4, c = k % 4;
    const Index i = g[q].a[c], j = g[q].b[c];
    const double dx = p[j].x - p[i].x, dy = p[j].y - p[i].y, dz = p[j].z - p[i].z;
    const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double scale = spring_scale(length, g[q].rest_length[c], g[q].stiffness[c], compression_ratio);
    f[i].x += scale * dx;
    f[i].y += scale * dy;
    f[i].z += scale * dz;
    if (kBothSides) {
      f[j].x -= scale * dx;
      f[j].y -= scale * dy;
      f[j].z -= scale * dz;
    }
  }
}

#ifdef MYODEM_PACKED_SPRING_X86
// Two passes over blocks of kBlockGroups groups: first the bond vectors and
// the force scales of the block's groups (independent of each other, so the
// sqrt and div of several groups overlap), then the forces. In one pass the
// chain of a group (loads, sqrt, div, the force stores: ~80 cycles) has to
// fit in the core's reorder window with the next groups' work; AMD Zen 1,
// where a 256-bit operation is two micro-ops, holds fewer than two groups
// and waited on each (bench/README.md, "3. On an AMD Zen 1 machine": 1.4x
// faster in two passes there). Each force is added in the same order as in one pass
// and the scalar loop: the same bits.
inline constexpr std::size_t kBlockGroups = 32;

// a group's 4 indices (a or b) as 4 byte offsets of xyzw records, read with
// two 64-bit loads: Zen 1 makes two memory operations a cycle, and the
// kernel is bound by them (bench/README.md)
inline void record_offsets(const Index* idx, std::size_t out[4]) {
  static_assert(sizeof(Index) == 4);
  std::uint64_t lo, hi;
  std::memcpy(&lo, idx, 8);
  std::memcpy(&hi, idx + 2, 8);
  out[0] = 4 * static_cast<std::size_t>(static_cast<std::uint32_t>(lo));
  out[1] = 4 * static_cast<std::size_t>(lo >> 32);
  out[2] = 4 * static_cast<std::size_t>(static_cast<std::uint32_t>(hi));
  out[3] = 4 * static_cast<std::size_t>(hi >> 32);
}

template <bool kBothSides>
__attribute__((target("avx2"))) inline void spring_groups_avx2(
    const SpringGroup* __restrict g, std::size_t ngroups, double compression_ratio,
    const Vec4* __restrict p, Vec4* __restrict f) {
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d ratio = _mm256_set1_pd(compression_ratio);
  const __m256d zero = _mm256_setzero_pd();
  double* fd = &f[0].x;
  const double* pd = &p[0].x;
  alignas(32) double d[16 * kBlockGroups];     // the block's bond vectors (xyzw)
  alignas(32) double scale[4 * kBlockGroups];  // and their force scales
  for (std::size_t q0 = 0; q0 < ngroups; q0 += kBlockGroups) {
    const std::size_t nq = std::min(ngroups - q0, kBlockGroups);
    for (std::size_t q = 0; q < nq; ++q) {
      const SpringGroup& G = g[q0 + q];
      std::size_t ia[4], ib[4];
      record_offsets(G.a, ia);
      record_offsets(G.b, ib);
      __m256d v[4];
      for (std::size_t c = 0; c < 4; ++c) {
        v[c] = _mm256_sub_pd(_mm256_load_pd(pd + ib[c]), _mm256_load_pd(pd + ia[c]));
        _mm256_store_pd(d + 16 * q + 4 * c, v[c]);
      }
      // transpose: dx, dy, dz of the 4 bonds (128-bit inserts and
      // extracts: one micro-op each on Zen 1, where vperm2f128 is 8)
      const __m256d t0 = _mm256_unpacklo_pd(v[0], v[1]);  // x0 x1 z0 z1
      const __m256d t1 = _mm256_unpackhi_pd(v[0], v[1]);  // y0 y1 w0 w1
      const __m256d t2 = _mm256_unpacklo_pd(v[2], v[3]);  // x2 x3 z2 z3
      const __m256d t3 = _mm256_unpackhi_pd(v[2], v[3]);  // y2 y3 w2 w3
      const __m256d dx = _mm256_insertf128_pd(t0, _mm256_castpd256_pd128(t2), 1);
      const __m256d dy = _mm256_insertf128_pd(t1, _mm256_castpd256_pd128(t3), 1);
      const __m256d dz = _mm256_insertf128_pd(t2, _mm256_extractf128_pd(t0, 1), 0);
      // the scalar loop's operations in its order (no FMA): the same bits
      const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                       _mm256_mul_pd(dz, dz));
      const __m256d length = _mm256_sqrt_pd(r2);
      const __m256d elongation = _mm256_sub_pd(length, _mm256_load_pd(G.rest_length));
      const __m256d factor =
          _mm256_blendv_pd(ratio, one, _mm256_cmp_pd(elongation, zero, _CMP_GT_OQ));
      _mm256_store_pd(scale + 4 * q,
                      _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_load_pd(G.stiffness), factor),
                                                  elongation),
                                    length));
    }
    for (std::size_t q = 0; q < nq; ++q) {
      const SpringGroup& G = g[q0 + q];
      // the offsets again (4 loads) rather than kept from pass 1 (a store
      // and a load each)
      std::size_t ia[4], ib[4];
      record_offsets(G.a, ia);
      record_offsets(G.b, ib);
      // the 4 scales: one load and 4 lane broadcasts (not 4 loads)
      const __m256d s4 = _mm256_load_pd(scale + 4 * q);
      const __m256d sc[4] = {_mm256_permute4x64_pd(s4, 0x00), _mm256_permute4x64_pd(s4, 0x55),
                             _mm256_permute4x64_pd(s4, 0xaa), _mm256_permute4x64_pd(s4, 0xff)};
      for (std::size_t c = 0; c < 4; ++c) {
        const std::size_t i = ia[c], j = ib[c];
        const __m256d fc = _mm256_mul_pd(sc[c], _mm256_load_pd(d + 16 * q + 4 * c));
        _mm256_store_pd(fd + i, _mm256_add_pd(_mm256_load_pd(fd + i), fc));
        if (kBothSides) _mm256_store_pd(fd + j, _mm256_sub_pd(_mm256_load_pd(fd + j), fc));
      }
    }
  }
}

// Pack and unpack of a contiguous run of elements (packed slot e is model
// element base + e): 4 elements at a time, the SoA arrays read and written
// as vectors and transposed to and from the xyzw records (the gather loop
// makes 12 scalar loads and 4 record stores for 4 elements). The same
// values and the same additions, in the same order per element: the same
// bits as the element-by-element loops.
__attribute__((target("avx2"))) inline void pack_run_avx2(const double* __restrict px,
                                                          const double* __restrict py,
                                                          const double* __restrict pz, std::size_t count,
                                                          Vec4* __restrict p, Vec4* __restrict f) {
  const __m256d zero = _mm256_setzero_pd();
  std::size_t e = 0;
  for (; e + 4 <= count; e += 4) {
    const __m256d x = _mm256_loadu_pd(px + e), y = _mm256_loadu_pd(py + e), z = _mm256_loadu_pd(pz + e);
    const __m256d t0 = _mm256_unpacklo_pd(x, y);     // x0 y0 x2 y2
    const __m256d t1 = _mm256_unpackhi_pd(x, y);     // x1 y1 x3 y3
    const __m256d t2 = _mm256_unpacklo_pd(z, zero);  // z0 0 z2 0
    const __m256d t3 = _mm256_unpackhi_pd(z, zero);  // z1 0 z3 0
    _mm256_store_pd(&p[e].x, _mm256_permute2f128_pd(t0, t2, 0x20));
    _mm256_store_pd(&p[e + 1].x, _mm256_permute2f128_pd(t1, t3, 0x20));
    _mm256_store_pd(&p[e + 2].x, _mm256_permute2f128_pd(t0, t2, 0x31));
    _mm256_store_pd(&p[e + 3].x, _mm256_permute2f128_pd(t1, t3, 0x31));
    for (std::size_t k = 0; k < 4; ++k) _mm256_store_pd(&f[e + k].x, zero);
  }
  for (; e < count; ++e) {
    p[e] = Vec4{px[e], py[e], pz[e], 0.0};
    f[e] = Vec4{0.0, 0.0, 0.0, 0.0};
  }
}

__attribute__((target("avx2"))) inline void unpack_run_avx2(const Vec4* __restrict f, std::size_t count,
                                                            double* __restrict fx, double* __restrict fy,
                                                            double* __restrict fz) {
  std::size_t e = 0;
  for (; e + 4 <= count; e += 4) {
    const __m256d r0 = _mm256_load_pd(&f[e].x), r1 = _mm256_load_pd(&f[e + 1].x);
    const __m256d r2 = _mm256_load_pd(&f[e + 2].x), r3 = _mm256_load_pd(&f[e + 3].x);
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1);  // x0 x1 z0 z1
    const __m256d t1 = _mm256_unpackhi_pd(r0, r1);  // y0 y1 w0 w1
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3);  // x2 x3 z2 z3
    const __m256d t3 = _mm256_unpackhi_pd(r2, r3);  // y2 y3 w2 w3
    _mm256_storeu_pd(fx + e, _mm256_add_pd(_mm256_loadu_pd(fx + e), _mm256_permute2f128_pd(t0, t2, 0x20)));
    _mm256_storeu_pd(fy + e, _mm256_add_pd(_mm256_loadu_pd(fy + e), _mm256_permute2f128_pd(t1, t3, 0x20)));
    _mm256_storeu_pd(fz + e, _mm256_add_pd(_mm256_loadu_pd(fz + e), _mm256_permute2f128_pd(t0, t2, 0x31)));
  }
  for (; e < count; ++e) {
    fx[e] += f[e].x;
    fy[e] += f[e].y;
    fz[e] += f[e].z;
  }
}

#endif  // MYODEM_PACKED_SPRING_X86

// smallest length of a stencil lane: a hole (no bond, stiffness 0) between
// two elements at the same place adds 0, not NaN; a bond is never this short
inline constexpr double kStencilMinLength = 1e-300;

// A stencil span: the bonds e -- e + off for the `count` model elements e
// from `start` (lane m: e = start + m), with their own rest lengths and
// stiffnesses (0 for the lanes without a bond: a hole, which adds +-0).
// The positions are read from, and the forces added to, the host's SoA
// arrays directly: 4 consecutive bonds are 4 consecutive elements at each
// end, so vector loads and stores replace the gathers, the pack and the
// unpack. Forces are added in chunks of kStencilChunk lanes, first ends
// then second ends: the scalar loop below, the AVX2 and the AVX-512 ones
// add the same values in the same order (the same bits).
// kSides: 3 adds both ends' forces, 1 only the first end's (e), 2 only the
// second end's (e + off): the bonds that cross into another task's range
template <int kSides>
inline void stencil_span_scalar(std::size_t start, std::size_t count, std::size_t off,
                                const double* __restrict l0, const double* __restrict k,
                                double compression_ratio, const double* px, const double* py,
                                const double* pz, double* fx, double* fy, double* fz,
                                std::size_t from = 0) {
  for (std::size_t m0 = from; m0 < count; m0 += kStencilChunk) {
    const std::size_t lanes = std::min(kStencilChunk, count - m0);
    double sx[kStencilChunk], sy[kStencilChunk], sz[kStencilChunk];
    for (std::size_t c = 0; c < lanes; ++c) {
      const std::size_t m = m0 + c, i = start + m, j = i + off;
      const double dx = px[j] - px[i], dy = py[j] - py[i], dz = pz[j] - pz[i];
      const double length = std::max(std::sqrt(dx * dx + dy * dy + dz * dz), kStencilMinLength);
      const double scale = spring_scale(length, l0[m], k[m], compression_ratio);
      sx[c] = scale * dx;
      sy[c] = scale * dy;
      sz[c] = scale * dz;
    }
    for (std::size_t c = 0; kSides & 1 && c < lanes; ++c) {
      const std::size_t i = start + m0 + c;
      fx[i] += sx[c];
      fy[i] += sy[c];
      fz[i] += sz[c];
    }
    for (std::size_t c = 0; kSides & 2 && c < lanes; ++c) {
      const std::size_t j = start + m0 + c + off;
      fx[j] -= sx[c];
      fy[j] -= sy[c];
      fz[j] -= sz[c];
    }
  }
}

// the first ends' (a, g) and second ends' (b, h) rows of a span's lanes
struct SpanRows {
  const double *ax, *ay, *az, *bx, *by, *bz;
  double *gx, *gy, *gz, *hx, *hy, *hz;
  SpanRows(std::size_t start, std::size_t off, const double* px, const double* py, const double* pz, double* fx,
           double* fy, double* fz)
      : ax(px + start), ay(py + start), az(pz + start), bx(ax + off), by(ay + off), bz(az + off),
        gx(fx + start), gy(fy + start), gz(fz + start), hx(gx + off), hy(gy + off), hz(gz + off) {}
};

#ifdef MYODEM_PACKED_SPRING_X86
template <int kSides>
__attribute__((target("avx2"))) inline void stencil_span_avx2(
    std::size_t start, std::size_t count, std::size_t off, const double* __restrict l0,
    const double* __restrict k, double compression_ratio, const double* px, const double* py,
    const double* pz, double* fx, double* fy, double* fz) {
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d ratio = _mm256_set1_pd(compression_ratio);
  const __m256d zero = _mm256_setzero_pd();
  const __m256d min_length = _mm256_set1_pd(kStencilMinLength);
  const auto [ax, ay, az, bx, by, bz, gx, gy, gz, hx, hy, hz] = SpanRows(start, off, px, py, pz, fx, fy, fz);
  static_assert(kStencilChunk == 8);
  std::size_t m = 0;
  for (; m + 8 <= count; m += 8) {
    __m256d sx[2], sy[2], sz[2];
    for (std::size_t h = 0; h < 2; ++h) {
      const std::size_t q = m + 4 * h;
      const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(bx + q), _mm256_loadu_pd(ax + q));
      const __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(by + q), _mm256_loadu_pd(ay + q));
      const __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(bz + q), _mm256_loadu_pd(az + q));
      const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                                       _mm256_mul_pd(dz, dz));
      const __m256d length = _mm256_max_pd(_mm256_sqrt_pd(r2), min_length);
      const __m256d elongation = _mm256_sub_pd(length, _mm256_loadu_pd(l0 + q));
      const __m256d factor =
          _mm256_blendv_pd(ratio, one, _mm256_cmp_pd(elongation, zero, _CMP_GT_OQ));
      const __m256d scale = _mm256_div_pd(
          _mm256_mul_pd(_mm256_mul_pd(_mm256_loadu_pd(k + q), factor), elongation), length);
      sx[h] = _mm256_mul_pd(scale, dx);
      sy[h] = _mm256_mul_pd(scale, dy);
      sz[h] = _mm256_mul_pd(scale, dz);
    }
    for (std::size_t h = 0; kSides & 1 && h < 2; ++h) {
      const std::size_t q = m + 4 * h;
      _mm256_storeu_pd(gx + q, _mm256_add_pd(_mm256_loadu_pd(gx + q), sx[h]));
      _mm256_storeu_pd(gy + q, _mm256_add_pd(_mm256_loadu_pd(gy + q), sy[h]));
      _mm256_storeu_pd(gz + q, _mm256_add_pd(_mm256_loadu_pd(gz + q), sz[h]));
    }
    for (std::size_t h = 0; kSides & 2 && h < 2; ++h) {
      const std::size_t q = m + 4 * h;
      _mm256_storeu_pd(hx + q, _mm256_sub_pd(_mm256_loadu_pd(hx + q), sx[h]));
      _mm256_storeu_pd(hy + q, _mm256_sub_pd(_mm256_loadu_pd(hy + q), sy[h]));
      _mm256_storeu_pd(hz + q, _mm256_sub_pd(_mm256_loadu_pd(hz + q), sz[h]));
    }
  }
  if (m < count)
    stencil_span_scalar<kSides>(start, count, off, l0, k, compression_ratio, px, py, pz, fx, fy, fz, m);
}

// the same with 8 lanes a vector, the last chunk masked. The arithmetic is
// written with the _round_ intrinsics (round to nearest, as the others):
// GCC contracts the plain ones' a * b + c into an FMA where the target has
// FMA, as AVX-512 does, which would round differently from the scalar loop.
template <int kSides>
__attribute__((target("avx512f"))) inline void stencil_span_avx512(
    std::size_t start, std::size_t count, std::size_t off, const double* __restrict l0,
    const double* __restrict k, double compression_ratio, const double* px, const double* py,
    const double* pz, double* fx, double* fy, double* fz) {
  static_assert(kStencilChunk == 8);
  constexpr int kRound = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
  const __m512d one = _mm512_set1_pd(1.0);
  const __m512d ratio = _mm512_set1_pd(compression_ratio);
  const __m512d zero = _mm512_setzero_pd();
  const __m512d min_length = _mm512_set1_pd(kStencilMinLength);
  const auto [ax, ay, az, bx, by, bz, gx, gy, gz, hx, hy, hz] = SpanRows(start, off, px, py, pz, fx, fy, fz);
  for (std::size_t m = 0; m < count; m += 8) {
    const __mmask8 w = count - m >= 8 ? 0xff : static_cast<__mmask8>((1u << (count - m)) - 1);
    const __m512d dx = _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, bx + m), _mm512_maskz_loadu_pd(w, ax + m), kRound);
    const __m512d dy = _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, by + m), _mm512_maskz_loadu_pd(w, ay + m), kRound);
    const __m512d dz = _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, bz + m), _mm512_maskz_loadu_pd(w, az + m), kRound);
    const __m512d r2 = _mm512_add_round_pd(_mm512_add_round_pd(_mm512_mul_round_pd(dx, dx, kRound), _mm512_mul_round_pd(dy, dy, kRound), kRound),
                                     _mm512_mul_round_pd(dz, dz, kRound), kRound);
    const __m512d length = _mm512_max_pd(_mm512_sqrt_round_pd(r2, kRound), min_length);
    const __m512d elongation = _mm512_sub_round_pd(length, _mm512_maskz_loadu_pd(w, l0 + m), kRound);
    const __m512d factor =
        _mm512_mask_blend_pd(_mm512_cmp_pd_mask(elongation, zero, _CMP_GT_OQ), ratio, one);
    const __m512d scale = _mm512_div_round_pd(
        _mm512_mul_round_pd(_mm512_mul_round_pd(_mm512_maskz_loadu_pd(w, k + m), factor, kRound), elongation, kRound), length, kRound);
    const __m512d sx = _mm512_mul_round_pd(scale, dx, kRound), sy = _mm512_mul_round_pd(scale, dy, kRound),
                  sz = _mm512_mul_round_pd(scale, dz, kRound);
    if (kSides & 1) {
      _mm512_mask_storeu_pd(gx + m, w, _mm512_add_round_pd(_mm512_maskz_loadu_pd(w, gx + m), sx, kRound));
    _mm512_mask_storeu_pd(gy + m, w, _mm512_add_round_pd(_mm512_maskz_loadu_pd(w, gy + m), sy, kRound));
    _mm512_mask_storeu_pd(gz + m, w, _mm512_add_round_pd(_mm512_maskz_loadu_pd(w, gz + m), sz, kRound));
    }
    if (kSides & 2) {
      _mm512_mask_storeu_pd(hx + m, w, _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, hx + m), sx, kRound));
    _mm512_mask_storeu_pd(hy + m, w, _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, hy + m), sy, kRound));
    _mm512_mask_storeu_pd(hz + m, w, _mm512_sub_round_pd(_mm512_maskz_loadu_pd(w, hz + m), sz, kRound));
    }
  }
}

inline bool packed_springs_use_avx512() {
  static const bool yes = __builtin_cpu_supports("avx512f");
  return yes;
}

inline bool packed_springs_use_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes;
}
#endif

}  // namespace detail

// The springs of one family in the packed layout, for `threads` tasks.
class PackedSprings {
 public:
  PackedSprings() = default;

  // bonds first[b] -- second[b] among `elements` elements; the arrays are
  // not kept. `threads` >= 1 tasks: the family's n elements (in model
  // order) split into ranges of n / T (cut_); `stencils` false: every bond
  // in the packed layout (for the tests).
  void build(std::size_t elements, const std::vector<Index>& first_global,
             const std::vector<Index>& second_global, const std::vector<double>& rest_length,
             const std::vector<double>& stiffness, double compression_ratio, int threads,
             bool stencils = true) {
    tasks_ = static_cast<std::size_t>(std::max(1, threads));
    ratio_ = compression_ratio;
    // Which task owns which element: the family's elements (in model
    // order) split into `tasks_` equal ranges; cut_[t] is the first model
    // element of range t, so task t owns the model elements
    // [cut_[t], cut_[t + 1]) and only ever writes their forces.
    std::vector<char> touched(elements, 0);
    for (Index e : first_global) touched[e] = 1;
    for (Index e : second_global) touched[e] = 1;
    std::vector<Index> family;
    for (std::size_t e = 0; e < elements; ++e)
      if (touched[e]) family.push_back(static_cast<Index>(e));
    cut_.assign(tasks_ + 1, static_cast<Index>(elements));
    for (std::size_t t = tasks_; t-- > 0;) {
      const std::size_t b = t * family.size() / tasks_, e = (t + 1) * family.size() / tasks_;
      cut_[t] = b < e ? family[b] : cut_[t + 1];  // an empty range owns nothing
    }
    cut_[0] = 0;
    auto owner = [&](Index e) {
      return static_cast<std::size_t>(std::upper_bound(cut_.begin(), cut_.end() - 1, e) - cut_.begin()) - 1;
    };
    // The stencil spans: bonds e -- e + off of one task for runs of
    // consecutive e (a lattice numbered along its rows, a fiber's chain)
    // take the SoA arrays directly; the rest, the "packed" bonds, the
    // packed layout below.
    std::vector<char> stencil(first_global.size(), 0);
    build_stencils(first_global, second_global, rest_length, stiffness, owner, stencils, stencil);
    // only the elements the packed bonds touch are packed, in their order:
    // a small family (the MTJ, the tendon-epimysium links) of a large model
    // does not pay for packing the whole model every step
    std::vector<Index> local(elements, static_cast<Index>(-1));
    for (std::size_t b = 0; b < first_global.size(); ++b)
      if (!stencil[b]) local[first_global[b]] = local[second_global[b]] = 0;
    global_.clear();
    for (std::size_t e = 0; e < elements; ++e)
      if (local[e] == 0) {
        local[e] = static_cast<Index>(global_.size());
        global_.push_back(static_cast<Index>(e));
      }
    n_ = global_.size();
    range_begin_.resize(tasks_ + 1);
    for (std::size_t t = 0; t <= tasks_; ++t)
      range_begin_[t] = static_cast<std::size_t>(
          std::lower_bound(global_.begin(), global_.end(), cut_[t]) - global_.begin());
    range_begin_[tasks_] = n_;
    std::vector<std::size_t> slot_owner(n_);
    for (std::size_t t = 0; t < tasks_; ++t)
      for (std::size_t e = range_begin_[t]; e < range_begin_[t + 1]; ++e) slot_owner[e] = t;
    auto range_of = [&](Index e) { return slot_owner[e]; };
    std::vector<Index> first, second;
    std::vector<double> packed_rest, packed_stiffness;
    for (std::size_t b = 0; b < first_global.size(); ++b)
      if (!stencil[b]) {
        first.push_back(local[first_global[b]]);
        second.push_back(local[second_global[b]]);
        packed_rest.push_back(rest_length[b]);
        packed_stiffness.push_back(stiffness[b]);
      }
    if (tasks_ > 1) gather_halos(first, second, range_of);
    // bonds of each task, sorted by first element (own end first)
    struct List {
      std::vector<Index> first, second;
      std::vector<double> rest_length, stiffness;
      void add(Index a, Index b, double l0, double k) {
        first.push_back(a);
        second.push_back(b);
        rest_length.push_back(l0);
        stiffness.push_back(k);
      }
    };
    std::vector<List> both(tasks_), one(tasks_);
    for (std::size_t b = 0; b < first.size(); ++b) {
      const Index i = first[b], j = second[b];
      const std::size_t ri = range_of(i), rj = range_of(j);
      if (ri == rj) {
        both[ri].add(i, j, packed_rest[b], packed_stiffness[b]);
      } else {
        one[ri].add(i, j, packed_rest[b], packed_stiffness[b]);
        one[rj].add(j, i, packed_rest[b], packed_stiffness[b]);
      }
    }
    both_.assign(tasks_, {});
    one_.assign(tasks_, {});
    both_bonds_.assign(tasks_, 0);
    one_bonds_.assign(tasks_, 0);
    for (std::size_t t = 0; t < tasks_; ++t) {
      const Index dummy = static_cast<Index>(n_ + 2 * t);
      for (List* l : {&both[t], &one[t]}) {
        std::vector<std::size_t> by_first(l->first.size());
        for (std::size_t k = 0; k < by_first.size(); ++k) by_first[k] = k;
        std::stable_sort(by_first.begin(), by_first.end(), [&](std::size_t x, std::size_t y) {
          return l->first[x] != l->first[y] ? l->first[x] < l->first[y] : l->second[x] < l->second[y];
        });
        List sorted;
        for (std::size_t k : by_first)
          sorted.add(l->first[k], l->second[k], l->rest_length[k], l->stiffness[k]);
        const bool one_sided = l == &one[t];
        const std::vector<std::size_t> order =
            detail::spread_writes(sorted.first, sorted.second, n_ + 2 * tasks_, one_sided);
        (one_sided ? one_bonds_ : both_bonds_)[t] = order.size();
        (one_sided ? one_ : both_)[t] = detail::make_groups(order, sorted.first, sorted.second,
                                                            sorted.rest_length, sorted.stiffness, dummy);
      }
    }
    const std::size_t slots = n_ + 2 * tasks_;
    pos_.assign(slots, Vec4{0, 0, 0, 0});
    source_.assign(tasks_, Source{});
    force_.assign(slots, Vec4{0, 0, 0, 0});
    for (std::size_t t = 0; t < tasks_; ++t) pos_[n_ + 2 * t + 1].x = 1.0;  // dummy bond length 1
    // a task whose range is a contiguous run of model elements (the whole
    // lattice, a family of consecutive elements) packs and unpacks it with
    // vector loads and stores
    run_.assign(tasks_, 0);
    for (std::size_t t = 0; t < tasks_; ++t) {
      bool run = range_begin_[t + 1] > range_begin_[t];
      for (std::size_t e = range_begin_[t] + 1; run && e < range_begin_[t + 1]; ++e)
        run = global_[e] == global_[e - 1] + 1;
      run_[t] = run;
    }
  }

  std::size_t tasks() const { return tasks_; }
  // bonds taken by stencil spans, and their lanes (bonds + holes)
  std::size_t stencil_bonds() const { return stencil_bonds_; }
  std::size_t stencil_lanes() const { return stencil_rest_.size(); }
  // crossing bonds one of whose one-sided copies was in a span and the
  // other not (that lane made a hole, the bond given to the packed layout)
  std::size_t split_bonds() const { return split_bonds_; }
  // stencil pieces that add one end's forces only (crossing bonds)
  std::size_t one_sided_pieces() const {
    std::size_t n = 0;
    for (const auto& pieces : pieces_)
      for (const StencilPiece& p : pieces) n += p.sides != 3;
    return n;
  }
  // every lane of every piece of task t, holes included, writes only
  // elements task t owns (a check for the tests: a hole's +-0 cannot be
  // seen in the forces)
  bool pieces_write_own_elements() const {
    for (std::size_t t = 0; t < tasks_; ++t)
      for (const StencilPiece& p : pieces_[t]) {
        const std::size_t lo = cut_[t], hi = cut_[t + 1], a = p.start, b = std::size_t{p.start} + p.count;
        if (p.sides & 1 && (a < lo || b > hi)) return false;
        if (p.sides & 2 && (a + p.off < lo || b + p.off > hi)) return false;
      }
    return true;
  }
  // false: the stencil spans run AVX2 even where AVX-512 is there (the
  // tests compare both with the scalar loop; the same bits)
  void allow_avx512(bool yes) { allow_avx512_ = yes; }

 private:
  // A stencil piece: lanes [start, start + count) of the bonds e -- e + off
  // (model elements), their parameters from `param` on.
  struct StencilPiece {
    Index start, count, off;
    int sides;  // 3 both ends, 1 the first (e) only, 2 the second (e + off) only
    std::size_t param;
  };

  // Bonds of one task with the same offset off = hi - lo (ends in either
  // order) whose lower ends follow each other at most kStencilGap apart
  // form a span (the gaps are holes: stiffness 0); spans of at least
  // kStencilMinBonds bonds are kept, cut into pieces at multiples of
  // kStencilBlock model elements and run block by block, so that a block's
  // elements and their neighbours stay in the cache while every offset
  // touches them. Marks the bonds taken.
  template <class Owner>
  void build_stencils(const std::vector<Index>& a, const std::vector<Index>& b,
                      const std::vector<double>& rest_length, const std::vector<double>& stiffness,
                      const Owner& owner, bool enabled, std::vector<char>& taken) {
    pieces_.assign(tasks_, {});
    stencil_rest_.clear();
    stencil_stiffness_.clear();
    stencil_bonds_ = 0;
    split_bonds_ = 0;
    if (!enabled) return;
    // a bond whose ends two tasks own is a candidate of each, one-sided
    struct Candidate {
      std::size_t task;
      int sides;
      Index off, lo;
      std::size_t bond;
    };
    std::vector<Candidate> c;
    for (std::size_t q = 0; q < a.size(); ++q) {
      const Index lo = std::min(a[q], b[q]), hi = std::max(a[q], b[q]);
      if (lo == hi) continue;
      const std::size_t t = owner(lo), u = owner(hi);
      const Index off = static_cast<Index>(hi - lo);
      if (u == t) {
        c.push_back({t, 3, off, lo, q});
      } else {
        c.push_back({t, 1, off, lo, q});
        c.push_back({u, 2, off, lo, q});
      }
    }
    std::sort(c.begin(), c.end(), [](const Candidate& x, const Candidate& y) {
      if (x.task != y.task) return x.task < y.task;
      if (x.sides != y.sides) return x.sides > y.sides;
      if (x.off != y.off) return x.off < y.off;
      return x.lo != y.lo ? x.lo < y.lo : x.bond < y.bond;
    });
    std::vector<std::vector<StencilPiece>> spans(tasks_);  // whole spans, cut into pieces below
    // a crossing bond is taken only if both of its one-sided copies are
    std::vector<std::uint8_t> copies(a.size(), 0);
    constexpr std::size_t kNoLane = static_cast<std::size_t>(-1);
    std::vector<std::size_t> lane_of(c.size(), kNoLane);
    for (std::size_t s = 0; s < c.size();) {
      std::size_t e = s + 1;
      while (e < c.size() && c[e].task == c[s].task && c[e].sides == c[s].sides && c[e].off == c[s].off &&
             c[e].lo > c[e - 1].lo && c[e].lo - c[e - 1].lo <= kStencilGap)
        ++e;
      if (e - s >= kStencilMinBonds) {
        const StencilPiece span{c[s].lo, static_cast<Index>(c[e - 1].lo - c[s].lo + 1), c[s].off, c[s].sides,
                        stencil_rest_.size()};
        stencil_rest_.resize(span.param + span.count, 1.0);
        stencil_stiffness_.resize(span.param + span.count, 0.0);
        for (std::size_t q = s; q < e; ++q) {
          const std::size_t lane = span.param + (c[q].lo - c[s].lo);
          stencil_rest_[lane] = rest_length[c[q].bond];
          stencil_stiffness_[lane] = stiffness[c[q].bond];
          copies[c[q].bond] += c[q].sides == 3 ? 2 : 1;
          lane_of[q] = lane;
        }
        spans[c[s].task].push_back(span);
      }
      s = e;
    }
    // a crossing bond with one copy in a span and the other not: that
    // lane becomes a hole, and the packed layout takes the bond
    for (std::size_t q = 0; q < c.size(); ++q)
      if (lane_of[q] != kNoLane && copies[c[q].bond] == 1) {
        stencil_stiffness_[lane_of[q]] = 0.0;
        ++split_bonds_;
      }
    for (std::size_t q = 0; q < a.size(); ++q)
      if (copies[q] == 2) {
        taken[q] = 1;
        ++stencil_bonds_;
      }
    // pieces, block by block (within a block, in the spans' order)
    for (std::size_t t = 0; t < tasks_; ++t) {
      std::vector<StencilPiece> pieces;
      for (const StencilPiece& sp : spans[t])
        for (std::size_t lo = sp.start; lo < std::size_t{sp.start} + sp.count;) {
          const std::size_t end =
              std::min<std::size_t>(sp.start + sp.count, (lo / kStencilBlock + 1) * kStencilBlock);
          pieces.push_back({static_cast<Index>(lo), static_cast<Index>(end - lo), sp.off, sp.sides,
                            sp.param + (lo - sp.start)});
          lo = end;
        }
      std::stable_sort(pieces.begin(), pieces.end(), [](const StencilPiece& x, const StencilPiece& y) {
        return x.start / kStencilBlock < y.start / kStencilBlock;
      });
      pieces_[t] = std::move(pieces);
    }
  }

  void stencil_forces(std::size_t t, double* fx, double* fy, double* fz, bool simd) const {
    for (const StencilPiece& p : pieces_[t]) switch (p.sides) {
        case 3: stencil_piece<3>(t, p, fx, fy, fz, simd); break;
        case 1: stencil_piece<1>(t, p, fx, fy, fz, simd); break;
        default: stencil_piece<2>(t, p, fx, fy, fz, simd); break;
      }
  }

  template <int kSides>
  void stencil_piece(std::size_t t, const StencilPiece& p, double* fx, double* fy, double* fz,
                     bool simd) const {
    const Source& src = source_[t];
    const double* l0 = stencil_rest_.data() + p.param;
    const double* k = stencil_stiffness_.data() + p.param;
#ifdef MYODEM_PACKED_SPRING_X86
    if (simd && allow_avx512_ && detail::packed_springs_use_avx512()) {
      detail::stencil_span_avx512<kSides>(p.start, p.count, p.off, l0, k, ratio_, src.x, src.y, src.z, fx,
                                          fy, fz);
      return;
    }
    if (simd && detail::packed_springs_use_avx2()) {
      detail::stencil_span_avx2<kSides>(p.start, p.count, p.off, l0, k, ratio_, src.x, src.y, src.z, fx, fy,
                                        fz);
      return;
    }
#endif
    detail::stencil_span_scalar<kSides>(p.start, p.count, p.off, l0, k, ratio_, src.x, src.y, src.z, fx, fy,
                                        fz);
  }

 public:
  // task t's elements are consecutive model elements (packed and unpacked
  // with vector loads and stores)
  bool packs_a_run(std::size_t t) const { return run_[t] != 0; }

 private:
  // Within each task's range, the halo elements (those a bond of another
  // range reads) are moved after the others, keeping their order: the
  // other task's reads then touch few cache lines of this range (2 records
  // a line), each of which moves between the cores twice a step (this
  // task's pack writes it, the other's bonds read it). The 40,000-element
  // Morton-numbered lattice on 2 tasks: 4,408 halo elements on 2,856 lines
  // as numbered, 2,204 once gathered (the natural order: 1,640 either way;
  // bench/README.md, "Threads inside a run").
  template <class RangeOf>
  void gather_halos(std::vector<Index>& first, std::vector<Index>& second, const RangeOf& range_of) {
    std::vector<std::uint8_t> halo(n_, 0);
    for (std::size_t b = 0; b < first.size(); ++b)
      if (range_of(first[b]) != range_of(second[b])) halo[first[b]] = halo[second[b]] = 1;
    std::vector<Index> slot(n_);
    std::vector<Index> order;  // new slot -> old slot
    order.reserve(n_);
    for (std::size_t t = 0; t < tasks_; ++t)
      for (int pass = 0; pass < 2; ++pass)
        for (std::size_t e = range_begin_[t]; e < range_begin_[t + 1]; ++e)
          if (halo[e] == pass) order.push_back(static_cast<Index>(e));
    std::vector<Index> global(n_);
    for (std::size_t k = 0; k < n_; ++k) {
      slot[order[k]] = static_cast<Index>(k);
      global[k] = global_[order[k]];
    }
    global_ = std::move(global);
    for (std::size_t b = 0; b < first.size(); ++b) {
      first[b] = slot[first[b]];
      second[b] = slot[second[b]];
    }
  }

 public:
  std::size_t bond_slots() const {
    std::size_t s = 0;
    for (std::size_t t = 0; t < tasks_; ++t) s += 4 * (both_[t].size() + one_[t].size());
    return s;
  }

  // Task t, first half: packs the positions of its element range and
  // clears their forces. All tasks must finish this before any runs forces().
  void pack(std::size_t t, const double* px, const double* py, const double* pz) {
    source_[t] = Source{px, py, pz};
    Vec4* __restrict p = pos_.data();
    Vec4* __restrict f = force_.data();
    const Index* __restrict g = global_.data();
#ifdef MYODEM_PACKED_SPRING_X86
    if (run_[t] && detail::packed_springs_use_avx2()) {
      const std::size_t b = range_begin_[t], base = g[b];
      detail::pack_run_avx2(px + base, py + base, pz + base, range_begin_[t + 1] - b, p + b, f + b);
      return;
    }
#endif
    for (std::size_t e = range_begin_[t]; e < range_begin_[t + 1]; ++e) {
      const Index i = g[e];
      p[e] = Vec4{px[i], py[i], pz[i], 0.0};
      f[e] = Vec4{0.0, 0.0, 0.0, 0.0};
    }
  }

  // Task t, second half: its bonds, then adds the forces of its element
  // range to fx, fy, fz. `simd` false: the scalar loop (for the tests).
  void forces(std::size_t t, double* fx, double* fy, double* fz, bool simd = true) {
    stencil_forces(t, fx, fy, fz, simd);
    const Vec4* p = pos_.data();
    Vec4* f = force_.data();
#ifdef MYODEM_PACKED_SPRING_X86
    // a task of a few groups (the single fiber's families: one each) runs
    // the scalar loop: the same bits, without the AVX2 loop's set-up
    // (bench/README.md, "Small models")
    const bool few = both_[t].size() + one_[t].size() <= kScalarGroups;
    if (simd && !few && detail::packed_springs_use_avx2()) {
      detail::spring_groups_avx2<true>(both_[t].data(), both_[t].size(), ratio_, p, f);
      detail::spring_groups_avx2<false>(one_[t].data(), one_[t].size(), ratio_, p, f);
    } else
#endif
    {
      detail::spring_groups_scalar<true>(both_[t].data(), both_bonds_[t], ratio_, p, f);
      detail::spring_groups_scalar<false>(one_[t].data(), one_bonds_[t], ratio_, p, f);
    }
    const Index* g = global_.data();
#ifdef MYODEM_PACKED_SPRING_X86
    if (simd && run_[t] && detail::packed_springs_use_avx2()) {
      const std::size_t b = range_begin_[t], base = g[b];
      detail::unpack_run_avx2(f + b, range_begin_[t + 1] - b, fx + base, fy + base, fz + base);
      return;
    }
#endif
    for (std::size_t e = range_begin_[t]; e < range_begin_[t + 1]; ++e) {
      const Index i = g[e];
      fx[i] += f[e].x;
      fy[i] += f[e].y;
      fz[i] += f[e].z;
    }
  }

  // false when every bond is in a stencil span: forces() with the positions
  // then replaces pack() and forces() (no pack, one pass over the tasks)
  bool packs() const { return n_ > 0; }
  void forces(std::size_t t, const double* px, const double* py, const double* pz, double* fx, double* fy,
              double* fz, bool simd = true) {
    pack(t, px, py, pz);  // nothing to pack: keeps the positions for the spans
    forces(t, fx, fy, fz, simd);
  }

  // serial convenience: every task in turn
  void accumulate(const double* px, const double* py, const double* pz, double* fx, double* fy,
                  double* fz, bool simd = true) {
    for (std::size_t t = 0; t < tasks_; ++t) pack(t, px, py, pz);
    for (std::size_t t = 0; t < tasks_; ++t) forces(t, fx, fy, fz, simd);
  }

 private:
  std::size_t n_ = 0, tasks_ = 1;
  double ratio_ = 1.0;
  std::vector<std::size_t> range_begin_;
  std::vector<std::vector<SpringGroup>> both_, one_;
  std::vector<std::size_t> both_bonds_, one_bonds_;  // real bonds of each task (the rest is padding)
  std::vector<Vec4> pos_, force_;  // n elements, then 2 dummy slots per task
  std::vector<Index> global_;      // packed slot -> element of the model
  std::vector<char> run_;          // 1 if task t's range is model elements global_[begin] + 0, 1, 2, ...
  std::vector<Index> cut_;         // task t owns model elements [cut_[t], cut_[t + 1])
  struct Source {
    const double *x = nullptr, *y = nullptr, *z = nullptr;
  };
  std::vector<Source> source_;  // the positions pack(t) was given
  std::vector<std::vector<StencilPiece>> pieces_;  // each task's stencil pieces, in run order
  std::vector<double> stencil_rest_, stencil_stiffness_;  // per lane (holes: 1 m, 0 N/m)
  std::size_t stencil_bonds_ = 0;
  std::size_t split_bonds_ = 0;
  bool allow_avx512_ = true;
};

}  // namespace myodem
