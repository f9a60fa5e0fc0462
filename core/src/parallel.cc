// Threads inside a run: the SDK's run_tasks, on OpenMP.
#include <cstddef>
#include <exception>
#include <functional>
#include <vector>

#include "myodem/plugin.h"

namespace myodem {

void run_tasks(int threads, std::size_t tasks, const std::function<void(std::size_t)>& task) {
  if (threads <= 1 || tasks <= 1) {
    run_tasks_in_order(tasks, task);
    return;
  }
  // an exception must not leave an OpenMP region (it would end the
  // program): each task's is kept, and the first in task order rethrown
  // once all are done, as the serial loop would have thrown it
  std::vector<std::exception_ptr> failure(tasks);
  const long long count = static_cast<long long>(tasks);
#pragma omp parallel for num_threads(threads) schedule(static, 1)
  for (long long t = 0; t < count; ++t) {
    try {
      task(static_cast<std::size_t>(t));
    } catch (...) {
      failure[static_cast<std::size_t>(t)] = std::current_exception();
    }
  }
  for (const auto& f : failure)
    if (f) std::rethrow_exception(f);
}

}  // namespace myodem
