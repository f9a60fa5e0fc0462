// region_cost: what handing a loop to a second thread costs on this
// machine. For loops of 0 to 65,536 elements (a multiply-add each, about
// 0.4 ns), the time of the loop on 2 threads, through the host's pool
// (myodem::run_tasks, core/src/parallel.cc) and as an OpenMP parallel for
// (libgomp, what the host used until 2026-12-23), against the serial loop,
// each the mean of 20,000 calls. Where a 2-thread column meets the serial
// one is the least work worth a second thread (myodem run --parallel-grain;
// bench/README.md, "Threads inside a run").
//
//   build/bin/region_cost            (not pinned: it needs both cores)
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <vector>

#include "myodem/plugin.h"

namespace {
template <class Fn>
double mean_seconds(int reps, const Fn& fn) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) fn();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}
}  // namespace

int main() {
  std::vector<double> a(1 << 16, 1.0);
  double* x = a.data();
  const int reps = 20000;
  for (int work : {0, 1000, 2000, 4000, 8000, 16000, 65536}) {
    const double pool = mean_seconds(reps, [&] {
      myodem::run_tasks(2, 2, [&](std::size_t t) {
        const int begin = static_cast<int>(t) * work / 2, end = static_cast<int>(t + 1) * work / 2;
        for (int i = begin; i < end; ++i) x[i] = x[i] * 1.0000001 + 1e-9;
      });
    });
    const double omp = mean_seconds(reps, [&] {
#pragma omp parallel for num_threads(2) schedule(static)
      for (int i = 0; i < work; ++i) x[i] = x[i] * 1.0000001 + 1e-9;
    });
    const double one = mean_seconds(reps, [&] {
      for (int i = 0; i < work; ++i) x[i] = x[i] * 1.0000001 + 1e-9;
    });
    std::printf("elements=%d pool_two_threads_us=%.2f openmp_two_threads_us=%.2f one_thread_us=%.2f\n", work,
                pool * 1e6, omp * 1e6, one * 1e6);
  }
  std::printf("checksum=%.6f\n", a[5]);
}
