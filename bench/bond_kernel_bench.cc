// Google Benchmark of one lattice time step: clear forces + BondSpring kernel
// (myodem::accumulate_spring_forces) + symplectic Euler, on the BuildLattice
// lattice in plain arrays. items_per_second = bond updates per second.
//
//   bond_kernel_bench --benchmark_filter=BM_Step
//   bond_kernel_bench --benchmark_filter=Variant     (the kernel variants)
//
// Arguments: nx, ny, nz, morton (0 natural order, 1 Morton Z-order).
#include <benchmark/benchmark.h>

#include "lattice.h"
#include "step.h"

namespace {

using myodem::bench::Lattice;
using myodem::bench::LatticeOptions;

constexpr double kTimeStep = 1e-6;  // s, well below the stable step (~3e-5 s)

Lattice lattice_for(const benchmark::State& state) {
  LatticeOptions o;
  o.nx = static_cast<int>(state.range(0));
  o.ny = static_cast<int>(state.range(1));
  o.nz = static_cast<int>(state.range(2));
  o.morton = state.range(3) != 0;
  Lattice L = myodem::bench::make_lattice(o);
  myodem::bench::prepare_packed(L);  // the shipped kernel's layout, outside the timing
  return L;
}

void set_counters(benchmark::State& state, const Lattice& L) {
  state.SetItemsProcessed(static_cast<std::int64_t>(L.bond_count()) *
                          state.iterations());
  state.counters["elements"] = static_cast<double>(L.size());
  state.counters["bonds"] = static_cast<double>(L.bond_count());
}

// the whole step, as the host runs it with BondSpring alone
void BM_Step(benchmark::State& state) {
  Lattice L = lattice_for(state);
  for (auto _ : state) {
    myodem::bench::step(L, kTimeStep);
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(L.px.data());
  set_counters(state, L);
}

// the BondSpring kernel alone (forces accumulate; positions do not move)
void BM_SpringKernel(benchmark::State& state) {
  Lattice L = lattice_for(state);
  myodem::bench::step(L, kTimeStep);  // some bonds stretched, some compressed
  for (auto _ : state) {
    myodem::bench::spring_forces(L);
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(L.fx.data());
  set_counters(state, L);
}

// 10,000 elements (83,130 bonds) and 40,000 elements (342,210 bonds)
void lattice_sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"nx", "ny", "nz", "morton"});
  for (int morton : {0, 1}) {
    b->Args({25, 20, 20, morton});
    b->Args({40, 40, 25, morton});
  }
}

BENCHMARK(BM_Step)->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SpringKernel)->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);

// variants of the BondSpring kernel (step.h), same step
template <myodem::bench::SpringKernel Kernel>
void BM_VariantStep(benchmark::State& state) {
  Lattice L = lattice_for(state);
  for (auto _ : state) {
    myodem::bench::step<Kernel>(L, kTimeStep);
    benchmark::ClobberMemory();
  }
  benchmark::DoNotOptimize(L.px.data());
  set_counters(state, L);
}
BENCHMARK_TEMPLATE(BM_VariantStep, &myodem::accumulate_spring_forces)
    ->Name("BM_VariantStep/blocked")->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_VariantStep, &myodem::detail::blocked_spring_forces_baseline)
    ->Name("BM_VariantStep/baseline")->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_VariantStep, &myodem::reference_spring_forces)
    ->Name("BM_VariantStep/reference")->Apply(lattice_sizes)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
