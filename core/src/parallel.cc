// Threads inside a run: the SDK's run_tasks, on OpenMP.
#include <cstddef>
#include <functional>

#include "myodem/plugin.h"

namespace myodem {

void run_tasks(int threads, std::size_t tasks, const std::function<void(std::size_t)>& task) {
  if (threads <= 1 || tasks <= 1) {
    for (std::size_t t = 0; t < tasks; ++t) task(t);
    return;
  }
  const long long count = static_cast<long long>(tasks);
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (long long t = 0; t < count; ++t) task(static_cast<std::size_t>(t));
}

}  // namespace myodem
