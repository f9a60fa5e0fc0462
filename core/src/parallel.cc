// Threads inside a run: the SDK's run_tasks, on the host's own pool of
// worker threads.
//
// Why not OpenMP (which the host used until 2026-12-23): on the Zen 5
// virtual machines of bench/README.md a libgomp `parallel for` costs
// 3.2-4.4 us to hand a loop to the second core and back (LLVM's libomp
// 1.8-2.5 us), against 0.46 us for a round trip through one atomic flag
// each way; a step of the default pennate MTC hands over a dozen loops
// (every spring family, the active law, the contacts, the force clear, the
// integration). The pool below is that flag: each worker waits on its own
// cache line for the next loop, spinning for a while, then asleep in the
// kernel (std::atomic::wait, a futex on Linux) so that an idle run costs
// no CPU. bench/README.md, "Threads inside a run", has the measurements.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

#include <pthread.h>
#include <sched.h>

#include "cores.h"

#include "myodem/plugin.h"

namespace myodem {

namespace {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

// How long a waiting thread spins before it sleeps: longer than the serial
// phases between two loops of a step (the holds, sensors, contact updates:
// tens of microseconds), short enough that a finished run or a long serial
// phase (output, a contact rebuild) leaves the cores to others.
constexpr std::chrono::microseconds kSpin{200};

// Spins until `flag` differs from `seen`, then sleeps on it; returns the
// new value. `sleeping` tells the other side to wake this thread (Dekker:
// both sides use sequentially consistent operations, so either the waker
// sees `sleeping` or this thread sees the new value before it sleeps).
std::uint32_t wait_for_change(const std::atomic<std::uint32_t>& flag, std::uint32_t seen,
                              std::atomic<bool>& sleeping) {
  std::uint32_t now = flag.load(std::memory_order_acquire);
  if (now != seen) return now;
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (unsigned i = 1;; ++i) {
    cpu_relax();
    now = flag.load(std::memory_order_acquire);
    if (now != seen) return now;
    if (i % 256 == 0) {
      if (std::chrono::steady_clock::now() >= until) break;
      // the thread this one waits for may need this very core (another
      // program on the other one): let it run
      if (i % 1024 == 0) std::this_thread::yield();
    }
  }
  for (;;) {
    sleeping.store(true, std::memory_order_seq_cst);
    now = flag.load(std::memory_order_seq_cst);
    if (now == seen) flag.wait(seen, std::memory_order_seq_cst);
    sleeping.store(false, std::memory_order_relaxed);
    now = flag.load(std::memory_order_acquire);
    if (now != seen) return now;
  }
}

// Sets `flag` and wakes its waiter if it went to sleep.
void signal(std::atomic<std::uint32_t>& flag, std::uint32_t value, const std::atomic<bool>& sleeping) {
  flag.store(value, std::memory_order_seq_cst);
  if (sleeping.load(std::memory_order_seq_cst)) flag.notify_one();
}

class Pool {
 public:
  // Runs task(t), t < tasks, on `threads` threads, this one included: thread
  // i runs tasks i, i + threads, i + 2 threads, ... (the same thread gets the
  // same tasks at every call, and with them the same cache lines). False if
  // the pool is busy (a call from inside a task, or from a second thread of
  // the program): the caller then runs the tasks itself.
  bool run(int threads, std::size_t tasks, TaskRef task) {
    if (inside_task) return false;  // before the lock: this thread may hold it
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    // (reserved first: a Worker whose thread has started must not be
    // destroyed by a throwing push_back)
    workers_.reserve(static_cast<std::size_t>(threads - 1));
    while (static_cast<int>(workers_.size()) < threads - 1)
      workers_.push_back(std::make_unique<Worker>(static_cast<int>(workers_.size()) + 1));
    failures_.assign(tasks, nullptr);
    const Job job{task, tasks, threads, failures_.data()};
    for (int w = 0; w < threads - 1; ++w) {
      Worker& worker = *workers_[w];
      worker.job = job;  // on the line of `go`: the worker gets both at once
      // each worker counts its own loops: one it sat out (a call with fewer
      // threads) can never make its count come round to the same value
      signal(worker.go, ++worker.calls, worker.sleeping);
    }
    inside_task = true;
    run_share(job, 0);
    inside_task = false;
    for (int w = 0; w < threads - 1; ++w) {
      Worker& worker = *workers_[w];
      std::uint32_t seen = worker.done.load(std::memory_order_acquire);
      while (seen != worker.calls) seen = wait_for_change(worker.done, seen, worker.caller_sleeping);
    }
    for (const auto& f : failures_)
      if (f) std::rethrow_exception(f);
    return true;
  }

 private:
  struct Job {
    TaskRef task;
    std::size_t tasks;
    int threads;
    std::exception_ptr* failures;  // one per task
  };

  struct alignas(64) Worker {
    explicit Worker(int index) : thread([this, index] { work(*this, index); }) {}
    // the loop to run and its number (written by the caller), then the
    // number of the last one this worker finished: two cache lines, one
    // each way
    alignas(64) std::atomic<std::uint32_t> go{0};
    std::atomic<bool> sleeping{false};
    Job job{};
    std::uint32_t calls = 0;  // loops given to this worker (the caller's count)
    alignas(64) std::atomic<std::uint32_t> done{0};
    std::atomic<bool> caller_sleeping{false};  // the caller sleeps waiting for `done`
    std::thread thread;  // never joined: the pool lives until the process ends
  };

  static void run_share(const Job& job, int index) {
    for (std::size_t t = static_cast<std::size_t>(index); t < job.tasks; t += static_cast<std::size_t>(job.threads)) {
      try {
        job.task.call(job.task.context, t);
      } catch (...) {
        job.failures[t] = std::current_exception();
      }
    }
  }

  static void work(Worker& self, int index) {
    inside_task = true;  // a run_tasks inside a task runs in order
    std::uint32_t seen = 0;
    for (;;) {
      seen = wait_for_change(self.go, seen, self.sleeping);
      run_share(self.job, index);
      signal(self.done, seen, self.caller_sleeping);
    }
  }

  static thread_local bool inside_task;

  std::mutex mutex_;
  std::vector<std::unique_ptr<Worker>> workers_;
  std::vector<std::exception_ptr> failures_;
};

thread_local bool Pool::inside_task = false;

// The pool, created on first use and never destroyed (its threads end with
// the process). A child of fork() has none of its parent's workers (only
// the forking thread is copied), and the old pool's mutex may be held by a
// parent thread that is not there: the child gets a new, empty pool
// (pthread_atfork), which starts its own workers when it first needs them;
// the old one is left as it is, unreachable. (A fork from inside a task
// still leaves that task's caller waiting in the child; the host itself
// starts its child runs with posix_spawn, core/src/sweep.cc.)
std::atomic<Pool*> current_pool{nullptr};

void new_pool_in_child() { current_pool.store(new Pool, std::memory_order_relaxed); }

Pool& pool() {
  static const bool registered = [] {
    current_pool.store(new Pool, std::memory_order_release);
    pthread_atfork(nullptr, nullptr, new_pool_in_child);
    return true;
  }();
  (void)registered;
  return *current_pool.load(std::memory_order_acquire);
}

}  // namespace

void run_task_ref(int threads, std::size_t tasks, TaskRef task) {
  auto in_order = [&] { run_tasks_in_order(tasks, [task](std::size_t t) { task.call(task.context, t); }); };
  if (threads <= 1 || tasks <= 1) {
    in_order();
    return;
  }
  if (static_cast<std::size_t>(threads) > tasks) threads = static_cast<int>(tasks);
  if (!pool().run(threads, tasks, task)) in_order();
}

void run_tasks(int threads, std::size_t tasks, const std::function<void(std::size_t)>& task) {
  run_task_ref(threads, tasks,
               TaskRef{[](void* f, std::size_t t) { (*static_cast<const std::function<void(std::size_t)>*>(f))(t); },
                       const_cast<void*>(static_cast<const void*>(&task))});
}

int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  return static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace myodem
