// The host's worker threads (core/src/parallel.cc) through the SDK's
// run_tasks: every task runs once, on the thread the schedule gives it
// (thread i runs tasks i, i + T, ...), for any thread and task count; a
// task that throws leaves the others to run and the first exception in
// task order comes back; a run_tasks from inside a task runs in order (no
// deadlock); two program threads calling at once both finish (one runs its
// tasks itself); the workers still answer after sleeping; and a forked
// child gets workers of its own. A lost
// wake-up would hang: a watchdog ends the program after 60 s (the tests
// take a fraction of a second).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include "myodem/plugin.h"

namespace myodem {
namespace {

class Watchdog : public ::testing::Environment {
 public:
  void SetUp() override {
    std::thread([] {
      std::this_thread::sleep_for(std::chrono::seconds(60));
      std::fprintf(stderr, "test_parallel: still running after 60 s (a lost wake-up?)\n");
      std::abort();
    }).detach();
  }
};
const auto* const watchdog = ::testing::AddGlobalTestEnvironment(new Watchdog);

void add_twice_to(std::size_t t);
std::atomic<int> plain_function_calls{0};
void add_twice_to(std::size_t t) { plain_function_calls.fetch_add(2 * static_cast<int>(t) + 2); }

TEST(Parallel, EveryTaskRunsOnceOnItsThreadForAnyCounts) {
  for (int threads : {2, 3, 8}) {
    for (std::size_t tasks : {2, 3, 7, 64, 1000}) {
      SCOPED_TRACE(threads);
      SCOPED_TRACE(tasks);
      std::vector<std::atomic<int>> runs(tasks);
      std::vector<std::thread::id> who(tasks);
      run_tasks(threads, tasks, [&](std::size_t t) {
        runs[t].fetch_add(1);
        who[t] = std::this_thread::get_id();
      });
      const std::size_t used = std::min<std::size_t>(threads, tasks);
      for (std::size_t t = 0; t < tasks; ++t) {
        EXPECT_EQ(runs[t].load(), 1) << "task " << t;
        // the same thread for tasks t and t + T; the caller takes tasks 0, T, ...
        if (t >= used) EXPECT_EQ(who[t], who[t - used]) << "task " << t;
      }
      EXPECT_EQ(who[0], std::this_thread::get_id());
      // distinct threads for the first T tasks
      for (std::size_t a = 0; a < used; ++a)
        for (std::size_t b = a + 1; b < used; ++b) EXPECT_NE(who[a], who[b]) << a << " " << b;
    }
  }
}

TEST(Parallel, ManyCallsInARowAndAfterTheWorkersSlept) {
  std::vector<long> sum(2, 0);
  for (int call = 0; call < 20000; ++call)
    run_tasks(2, 2, [&](std::size_t t) { sum[t] += call; });
  EXPECT_EQ(sum[0], 20000L * 19999 / 2);
  EXPECT_EQ(sum[1], sum[0]);
  for (int nap = 0; nap < 3; ++nap) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // past the workers' spin: they sleep
    std::atomic<int> ran{0};
    run_tasks(3, 6, [&](std::size_t) { ran.fetch_add(1); });
    EXPECT_EQ(ran.load(), 6);
  }
}

TEST(Parallel, TheFirstExceptionInTaskOrderComesBackAfterEveryTaskRan) {
  std::vector<std::atomic<int>> runs(10);
  try {
    run_tasks(3, 10, [&](std::size_t t) {
      runs[t].fetch_add(1);
      if (t == 4 || t == 7 || t == 9) throw std::runtime_error("task " + std::to_string(t));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task 4");
  }
  for (auto& r : runs) EXPECT_EQ(r.load(), 1);
  // the pool is still usable afterwards
  std::atomic<int> ran{0};
  run_tasks(2, 4, [&](std::size_t) { ran.fetch_add(1); });
  EXPECT_EQ(ran.load(), 4);
}

TEST(Parallel, RunTasksInsideATaskRunsInOrder) {
  std::mutex m;
  std::map<std::size_t, std::vector<std::size_t>> inner;
  run_tasks(2, 4, [&](std::size_t t) {
    std::vector<std::size_t> order;
    const auto me = std::this_thread::get_id();
    run_tasks(2, 5, [&](std::size_t u) {
      EXPECT_EQ(std::this_thread::get_id(), me);  // on the task's own thread
      order.push_back(u);
    });
    std::lock_guard<std::mutex> lock(m);
    inner[t] = order;
  });
  ASSERT_EQ(inner.size(), 4u);
  for (const auto& [t, order] : inner) EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4})) << t;
}

TEST(Parallel, TwoProgramThreadsCallingAtOnceBothFinish) {
  std::atomic<long> total{0};
  auto caller = [&] {
    for (int call = 0; call < 2000; ++call) run_tasks(2, 4, [&](std::size_t t) { total.fetch_add(long(t) + 1); });
  };
  std::thread a(caller), b(caller);
  a.join();
  b.join();
  EXPECT_EQ(total.load(), 2 * 2000L * (1 + 2 + 3 + 4));
}

// A std::function (the non-template overload, which plugins built before
// TaskRef call) runs the same way.
TEST(Parallel, AStdFunctionRunsTheSame) {
  std::vector<int> out(9, 0);
  const std::function<void(std::size_t)> fn = [&](std::size_t t) { out[t] = int(t) * 2; };
  run_tasks(3, 9, fn);
  for (std::size_t t = 0; t < out.size(); ++t) EXPECT_EQ(out[t], int(t) * 2);
}

// A worker that sat out some calls (fewer threads) runs its tasks again
// when it is called (each worker counts its own calls).
TEST(Parallel, AWorkerThatSatOutCallsRunsItsTasksAgain) {
  for (int round = 0; round < 3; ++round) {
    std::vector<std::atomic<int>> runs(3);
    run_tasks(3, 3, [&](std::size_t t) { runs[t].fetch_add(1); });
    for (auto& r : runs) EXPECT_EQ(r.load(), 1);
    for (int call = 0; call < 1000; ++call) run_tasks(2, 2, [&](std::size_t) {});
  }
}

// A function's name (not only a lambda) is a task.
TEST(Parallel, AFunctionNameIsATask) {
  plain_function_calls = 0;
  run_tasks(2, 4, add_twice_to);
  EXPECT_EQ(plain_function_calls.load(), 2 + 4 + 6 + 8);
}

// A child of fork() (no exec) has none of its parent's workers: it gets a
// pool of its own and its tasks still run on 2 threads, not wait for ever
// for the parent's workers (a hang ends the child by SIGALRM after 10 s).
// Under ThreadSanitizer run it with TSAN_OPTIONS=die_after_fork=0: TSan
// otherwise kills a child of a multi-threaded process that starts threads
// (exit 66; helper-36's TSan run, 2026-12-24, passed 6 of 6 with it).
TEST(Parallel, AForkedChildRunsTasksOnWorkersOfItsOwn) {
  run_tasks(2, 8, [](std::size_t) {});  // the parent's worker is running
  std::fflush(nullptr);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    alarm(10);
    std::vector<std::atomic<int>> runs(64);
    std::vector<std::thread::id> who(64);
    for (int call = 0; call < 100; ++call)
      run_tasks(2, 64, [&](std::size_t t) {
        runs[t].fetch_add(1);
        who[t] = std::this_thread::get_id();
      });
    bool ok = who[1] != std::this_thread::get_id() && who[0] == std::this_thread::get_id();
    for (auto& r : runs) ok = ok && r.load() == 100;
    _exit(ok ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the child ended by signal " << WTERMSIG(status) << " (14: it hung)";
  EXPECT_EQ(WEXITSTATUS(status), 0) << "the child's tasks did not all run, or not on two threads";
  // and the parent's pool still works
  std::atomic<int> sum{0};
  run_tasks(2, 10, [&](std::size_t t) { sum.fetch_add(static_cast<int>(t)); });
  EXPECT_EQ(sum.load(), 45);
}

}  // namespace
}  // namespace myodem
