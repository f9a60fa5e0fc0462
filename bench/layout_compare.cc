// layout_compare: the shipped BondSpring kernel (PackedSprings) against a
// layout that writes each element's force once (CSR): pass 1 computes each
// bond's force scale in bond order (the shipped kernel's AVX2 arithmetic),
// pass 2 sums, for each element, s_b (x_other - x_e) over its bonds and adds
// it to the host's force arrays (no force records, no read-modify-write of
// a bond's two ends). "csr2": pass 1 also scatters each scale to the two
// adjacency slots of its bond, so pass 2 reads them in order. Each variant
// timed as the whole step of myodem_bench_step (clear, forces, symplectic
// Euler), ns a bond, 3 rounds alternating; "p1" / "p2": one pass only
// (wrong forces: the cost of each), "base": the pack, clear and
// integration alone. Not a kernel of the host: bench/README.md, section 2.
//
//   taskset -c 1 build/bin/layout_compare 25 20 20 2000   (nx ny nz steps)
#include <immintrin.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "lattice.h"
#include "step.h"
using namespace myodem;
using namespace myodem::bench;

// ---- variant G: pass 1 bond scales in bond order, pass 2 per element gather (CSR) ----
struct Csr {
  std::size_t n = 0, nb = 0;
  std::vector<Vec4> pos;                      // n + 1 dummy
  std::vector<SpringGroup> groups;            // bonds sorted by first, padded with dummy bonds
  std::vector<double> scale;                  // per bond slot
  std::vector<std::uint32_t> start;           // n+1
  std::vector<std::uint64_t> adj;             // (other slot) | (bond slot << 32)
  std::vector<std::uint32_t> adj_j;           // other slot
  std::vector<double> cs;                     // scale in adjacency order
  std::vector<std::uint32_t> slot_a, slot_b;  // per bond slot: its two adjacency positions
  double ratio = 1;
  void build(const Lattice& L) {
    n = L.size();
    nb = L.bond_count();
    ratio = L.options.compression_ratio;
    std::vector<std::size_t> ord(nb);
    for (std::size_t b = 0; b < nb; ++b) ord[b] = b;
    std::stable_sort(ord.begin(), ord.end(), [&](auto x, auto y) {
      return L.first[x] != L.first[y] ? L.first[x] < L.first[y] : L.second[x] < L.second[y];
    });
    groups = detail::make_groups(ord, L.first, L.second, L.rest_length, L.stiffness, (Index)n);
    // dummy: a = n, b = n+1 -> positions
    pos.assign(n + 2, Vec4{0, 0, 0, 0});
    pos[n + 1].x = 1.0;
    scale.assign(groups.size() * 4, 0.0);
    std::vector<std::vector<std::uint64_t>> a(n);
    for (std::size_t k = 0; k < nb; ++k) {
      const std::size_t b = ord[k];
      a[L.first[b]].push_back(L.second[b] | (std::uint64_t(k) << 32));
      a[L.second[b]].push_back(L.first[b] | (std::uint64_t(k) << 32));
    }
    start.assign(n + 1, 0);
    adj.clear();
    for (std::size_t e = 0; e < n; ++e) {
      start[e] = adj.size();
      for (auto v : a[e]) adj.push_back(v);
    }
    start[n] = adj.size();
    adj_j.resize(adj.size());
    cs.assign(adj.size() + 8, 0.0);
    slot_a.assign(groups.size() * 4, adj.size());
    slot_b.assign(groups.size() * 4, adj.size() + 1);
    for (std::size_t k = 0; k < adj.size(); ++k) {
      adj_j[k] = (std::uint32_t)adj[k];
      std::size_t b = adj[k] >> 32;
      const std::size_t q = b / 4, c = b % 4;
      const std::uint32_t other = (std::uint32_t)adj[k];
      if (groups[q].b[c] == other)
        slot_a[b] = k;
      else
        slot_b[b] = k;
    }
  }
  __attribute__((target("avx2"))) void run2(const double* px, const double* py, const double* pz, double* fx,
                                            double* fy, double* fz) {
    run<true, false>(px, py, pz, fx, fy, fz);
    const double* s = scale.data();
    double* c = cs.data();
    const std::size_t ns = groups.size() * 4;
    for (std::size_t b = 0; b < ns; ++b) {
      c[slot_a[b]] = s[b];
      c[slot_b[b]] = s[b];
    }
    const double* pd = &pos[0].x;
    const std::uint32_t* J = adj_j.data();
    for (std::size_t e = 0; e < n; ++e) {
      const __m256d pe = _mm256_load_pd(pd + 4 * e);
      __m256d acc0 = _mm256_setzero_pd(), acc1 = _mm256_setzero_pd();
      std::uint32_t k = start[e], end = start[e + 1];
      for (; k + 1 < end; k += 2) {
        acc0 = _mm256_add_pd(acc0, _mm256_mul_pd(_mm256_broadcast_sd(c + k),
                                                 _mm256_sub_pd(_mm256_load_pd(pd + 4 * J[k]), pe)));
        acc1 = _mm256_add_pd(acc1, _mm256_mul_pd(_mm256_broadcast_sd(c + k + 1),
                                                 _mm256_sub_pd(_mm256_load_pd(pd + 4 * J[k + 1]), pe)));
      }
      if (k < end)
        acc0 = _mm256_add_pd(acc0, _mm256_mul_pd(_mm256_broadcast_sd(c + k),
                                                 _mm256_sub_pd(_mm256_load_pd(pd + 4 * J[k]), pe)));
      alignas(32) double o[4];
      _mm256_store_pd(o, _mm256_add_pd(acc0, acc1));
      fx[e] += o[0];
      fy[e] += o[1];
      fz[e] += o[2];
    }
  }
  template <bool kPass1, bool kPass2>
  __attribute__((target("avx2"))) void run(const double* px, const double* py, const double* pz, double* fx,
                                           double* fy, double* fz) {
    Vec4* p = pos.data();
    for (std::size_t e = 0; e < n; ++e) p[e] = Vec4{px[e], py[e], pz[e], 0.0};
    const double* pd = &p[0].x;
    const __m256d one = _mm256_set1_pd(1.0), rat = _mm256_set1_pd(ratio), zero = _mm256_setzero_pd();
    if (kPass1)
      for (std::size_t q = 0; q < groups.size(); ++q) {
        const SpringGroup& G = groups[q];
        std::size_t ia[4], ib[4];
        detail::record_offsets(G.a, ia);
        detail::record_offsets(G.b, ib);
        __m256d v[4];
        for (int c = 0; c < 4; ++c)
          v[c] = _mm256_sub_pd(_mm256_load_pd(pd + ib[c]), _mm256_load_pd(pd + ia[c]));
        const __m256d t0 = _mm256_unpacklo_pd(v[0], v[1]), t1 = _mm256_unpackhi_pd(v[0], v[1]);
        const __m256d t2 = _mm256_unpacklo_pd(v[2], v[3]), t3 = _mm256_unpackhi_pd(v[2], v[3]);
        const __m256d dx = _mm256_insertf128_pd(t0, _mm256_castpd256_pd128(t2), 1);
        const __m256d dy = _mm256_insertf128_pd(t1, _mm256_castpd256_pd128(t3), 1);
        const __m256d dz = _mm256_insertf128_pd(t2, _mm256_extractf128_pd(t0, 1), 0);
        const __m256d r2 =
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        const __m256d len = _mm256_sqrt_pd(r2);
        const __m256d el = _mm256_sub_pd(len, _mm256_load_pd(G.rest_length));
        const __m256d fac = _mm256_blendv_pd(rat, one, _mm256_cmp_pd(el, zero, _CMP_GT_OQ));
        _mm256_storeu_pd(  // the vector's data is 16-byte aligned only
            &scale[4 * q],
            _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_load_pd(G.stiffness), fac), el), len));
      }
    if (kPass2) {
      const std::uint64_t* A = adj.data();
      const double* s = scale.data();
      for (std::size_t e = 0; e < n; ++e) {
        const __m256d pe = _mm256_load_pd(pd + 4 * e);
        __m256d acc0 = _mm256_setzero_pd(), acc1 = _mm256_setzero_pd();
        std::uint32_t k = start[e], end = start[e + 1];
        for (; k + 1 < end; k += 2) {
          const std::uint64_t u = A[k], w = A[k + 1];
          acc0 = _mm256_add_pd(acc0,
                               _mm256_mul_pd(_mm256_broadcast_sd(s + (u >> 32)),
                                             _mm256_sub_pd(_mm256_load_pd(pd + 4 * (std::uint32_t)u), pe)));
          acc1 = _mm256_add_pd(acc1,
                               _mm256_mul_pd(_mm256_broadcast_sd(s + (w >> 32)),
                                             _mm256_sub_pd(_mm256_load_pd(pd + 4 * (std::uint32_t)w), pe)));
        }
        if (k < end) {
          const std::uint64_t u = A[k];
          acc0 = _mm256_add_pd(acc0,
                               _mm256_mul_pd(_mm256_broadcast_sd(s + (u >> 32)),
                                             _mm256_sub_pd(_mm256_load_pd(pd + 4 * (std::uint32_t)u), pe)));
        }
        alignas(32) double o[4];
        _mm256_store_pd(o, _mm256_add_pd(acc0, acc1));
        fx[e] += o[0];
        fy[e] += o[1];
        fz[e] += o[2];
      }
    }
  }
};

template <class F>
double timeit(Lattice& L, int steps, F&& f) {
  auto t0 = std::chrono::steady_clock::now();
  for (int s = 0; s < steps; ++s) {
    clear_forces(L);
    f();
    integrate(L, 1e-6);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: layout_compare NX NY NZ STEPS\n");
    return 2;
  }
  LatticeOptions o;
  o.nx = atoi(argv[1]);
  o.ny = atoi(argv[2]);
  o.nz = atoi(argv[3]);
  const int steps = atoi(argv[4]);
  Lattice L = make_lattice(o);
  prepare_packed(L);
  Csr C;
  C.build(L);
  // check forces once
  {
    Lattice A = L, B = L;
    clear_forces(A);
    clear_forces(B);
    for (std::size_t e = 0; e < A.size(); ++e) {
      A.px[e] += 1e-5 * std::sin(e);
      B.px[e] = A.px[e];
    }
    spring_forces<&packed_kernel>(A);
    C.run<true, true>(B.px.data(), B.py.data(), B.pz.data(), B.fx.data(), B.fy.data(), B.fz.data());
    double md = 0, mf = 0;
    for (std::size_t e = 0; e < A.size(); ++e) {
      md = std::max(md, std::fabs(A.fx[e] - B.fx[e]));
      mf = std::max(mf, std::fabs(A.fx[e]));
    }
    {
      Lattice D = L;
      clear_forces(D);
      for (std::size_t e = 0; e < D.size(); ++e) D.px[e] = A.px[e];
      C.run2(D.px.data(), D.py.data(), D.pz.data(), D.fx.data(), D.fy.data(), D.fz.data());
      double m2 = 0;
      for (std::size_t e = 0; e < A.size(); ++e) m2 = std::max(m2, std::fabs(A.fx[e] - D.fx[e]));
      printf("csr2 max |df| %.3g\n", m2);
    }
    printf("max |df| %.3g of max |f| %.3g\n", md, mf);
  }
  const double nb = L.bond_count();
  // each variant as the force call of a lattice W
  using Call = void (*)(Csr&, Lattice&);
  const std::pair<const char*, Call> variants[] = {
      {"shipped", [](Csr&, Lattice& W) { spring_forces<&packed_kernel>(W); }},
      {"csr",
       [](Csr& C, Lattice& W) {
         C.run<true, true>(W.px.data(), W.py.data(), W.pz.data(), W.fx.data(), W.fy.data(), W.fz.data());
       }},
      {"csr p1",
       [](Csr& C, Lattice& W) {
         C.run<true, false>(W.px.data(), W.py.data(), W.pz.data(), W.fx.data(), W.fy.data(), W.fz.data());
       }},
      {"csr p2",
       [](Csr& C, Lattice& W) {
         C.run<false, true>(W.px.data(), W.py.data(), W.pz.data(), W.fx.data(), W.fy.data(), W.fz.data());
       }},
      {"base",
       [](Csr& C, Lattice& W) {
         C.run<false, false>(W.px.data(), W.py.data(), W.pz.data(), W.fx.data(), W.fy.data(), W.fz.data());
       }},
      {"csr2",
       [](Csr& C, Lattice& W) {
         C.run2(W.px.data(), W.py.data(), W.pz.data(), W.fx.data(), W.fy.data(), W.fz.data());
       }},
  };
  for (int round = 0; round < 3; ++round)
    for (const auto& [name, call] : variants) {
      Lattice W = L;
      const double t = timeit(W, steps, [&] { call(C, W); });
      printf("%-9s %.3f ns/bond\n", name, t / steps / nb * 1e9);
    }
}
