// region_cost: what handing a loop to a second thread costs on this
// machine. For loops of 0 to 65,536 elements (a multiply-add each, about
// 0.4 ns), the time of the loop as an OpenMP parallel for on 2 threads
// against the serial loop, each the mean of 20,000 calls. Where the two
// meet is the least work worth a second thread (myodem run
// --parallel-grain; bench/README.md, "Threads inside a run").
//
//   build/bin/region_cost            (not pinned: it needs both cores)
#include <chrono>
#include <cstdio>
#include <vector>

int main() {
  std::vector<double> a(1 << 16, 1.0);
  const int reps = 20000;
  for (int work : {0, 1000, 2000, 4000, 8000, 16000, 65536}) {
    auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) {
#pragma omp parallel for num_threads(2) schedule(static)
      for (int i = 0; i < work; ++i) a[i] = a[i] * 1.0000001 + 1e-9;
    }
    const double two = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
    t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r)
      for (int i = 0; i < work; ++i) a[i] = a[i] * 1.0000001 + 1e-9;
    const double one = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
    std::printf("elements=%d two_threads_us=%.2f one_thread_us=%.2f\n", work, two * 1e6, one * 1e6);
  }
  std::printf("checksum=%.6f\n", a[5]);
}
