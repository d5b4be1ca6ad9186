// parallel_chunks: every chunk runs exactly once over its own range, whatever the thread count,
// and a chunk's exception reaches the caller. The thread pool under it: every worker runs once,
// a job inside a job and jobs from several callers at once still get done. The CPU count that caps
// the threads: CPU-time limits as the cgroup files write them.
#include <gtest/gtest.h>

#include <atomic>
#include <limits>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "imfphd/core/parallel_for.hpp"
#include "imfphd/core/thread_pool.hpp"

namespace imfphd {
namespace {

TEST(ParallelFor, PlanKeepsChunksLargeEnoughAndOneThreadSerial) {
  EXPECT_EQ(chunk_plan(10000, 1).chunks, 1u);
  EXPECT_EQ(chunk_plan(100, 2).chunks, 1u);  // fewer than two chunks' worth
  const ChunkPlan p = chunk_plan(10000, 2);
  EXPECT_EQ(p.threads, 2u);
  EXPECT_EQ(p.chunks, 2u * kChunksPerThread);
  EXPECT_EQ(chunk_plan(300, 4).chunks, 4u);  // 300 / 64
  EXPECT_EQ(chunk_plan(300, 4).threads, 4u);
  EXPECT_EQ(chunk_plan(200, 8).threads, 3u);  // no more threads than chunks
  for (std::size_t huge : {std::size_t{1} << 61, std::numeric_limits<std::size_t>::max()}) {
    EXPECT_EQ(chunk_plan(10000, huge).chunks, 10000u / 64u);  // times kChunksPerThread, not wrapped
    EXPECT_EQ(chunk_plan(10000, huge).threads, 10000u / 64u);
  }
}

TEST(ParallelFor, ChunksTileTheRangeAndEachRunsOnce) {
  for (std::size_t n : {0u, 1u, 7u, 1000u, 1027u})
    for (std::size_t threads : {1u, 2u, 3u}) {
      const ChunkPlan plan{std::max<std::size_t>(1, std::min<std::size_t>(n, 13)), threads};
      std::vector<std::atomic<int>> seen(n);
      std::vector<std::atomic<int>> ran(plan.chunks);
      parallel_chunks(n, plan, [&](std::size_t c, std::size_t first, std::size_t last) {
        ++ran[c];
        EXPECT_EQ(first, chunk_begin(n, plan.chunks, c));
        EXPECT_EQ(last, chunk_begin(n, plan.chunks, c + 1));
        for (std::size_t i = first; i < last; ++i) ++seen[i];
      });
      for (std::size_t c = 0; c < plan.chunks; ++c) EXPECT_EQ(ran[c], 1) << "n " << n << " chunk " << c;
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(seen[i], 1) << "n " << n << " item " << i;
    }
}

TEST(ParallelFor, AChunksExceptionReachesTheCaller) {
  for (std::size_t threads : {1u, 2u}) {
    std::atomic<int> done{0};
    EXPECT_THROW(parallel_chunks(1600, ChunkPlan{16, threads},
                                 [&](std::size_t c, std::size_t, std::size_t) {
                                   if (c == 3) throw std::runtime_error("chunk 3 failed");
                                   ++done;
                                 }),
                 std::runtime_error);
    EXPECT_LT(done, 16);
  }
}

TEST(ThreadPool, EveryWorkerRunsOnceAndWorkerZeroOnTheCaller) {
  ThreadPool pool;
  for (std::size_t workers : {1u, 2u, 3u, 2u, 5u}) {
    std::vector<std::atomic<int>> ran(workers);
    std::vector<std::thread::id> ids(workers);
    const auto work = [&](std::size_t w) {
      ++ran[w];
      ids[w] = std::this_thread::get_id();
    };
    ASSERT_TRUE(pool.try_run(workers, work));
    for (std::size_t w = 0; w < workers; ++w) EXPECT_EQ(ran[w], 1) << workers << " workers, worker " << w;
    EXPECT_EQ(ids[0], std::this_thread::get_id());
    for (std::size_t w = 1; w < workers; ++w) EXPECT_NE(ids[w], ids[0]);
  }
}

TEST(ThreadPool, AJobInsideAJobIsRefusedAndParallelChunksStillRunsIt) {
  ThreadPool pool;
  std::atomic<int> refused{0};
  const auto inner = [](std::size_t) {};
  const auto outer = [&](std::size_t) {
    if (!pool.try_run(2, inner)) ++refused;
  };
  ASSERT_TRUE(pool.try_run(2, outer));
  EXPECT_EQ(refused, 2);
  // parallel_chunks inside parallel_chunks (the shared pool busy with the outer one).
  std::vector<std::atomic<int>> seen(64 * 64);
  parallel_chunks(64, ChunkPlan{8, 2}, [&](std::size_t, std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i)
      parallel_chunks(64, ChunkPlan{4, 2}, [&](std::size_t, std::size_t f2, std::size_t l2) {
        for (std::size_t k = f2; k < l2; ++k) ++seen[i * 64 + k];
      });
  });
  for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 1) << i;
}

TEST(ThreadPool, CallersOnSeveralThreadsEachGetTheirWholeResult) {
  constexpr std::size_t kCallers = 4, kRounds = 200, kN = 5000;
  std::vector<std::vector<int>> seen(kCallers, std::vector<int>(kN, 0));
  std::vector<std::thread> callers;
  for (std::size_t t = 0; t < kCallers; ++t)
    callers.emplace_back([&, t] {
      for (std::size_t round = 0; round < kRounds; ++round)
        parallel_chunks(kN, ChunkPlan{8, 2}, [&](std::size_t, std::size_t first, std::size_t last) {
          for (std::size_t i = first; i < last; ++i) ++seen[t][i];
        });
    });
  for (auto& c : callers) c.join();
  for (std::size_t t = 0; t < kCallers; ++t)
    for (std::size_t i = 0; i < kN; ++i) ASSERT_EQ(seen[t][i], static_cast<int>(kRounds)) << t << " " << i;
}

TEST(HardwareThreads, CpuTimeLimitsCountTheirCpusRoundedUp) {
  EXPECT_EQ(cpu_limit_from_quota("100000\n", "100000\n"), 1u);  // v1 files, newline and all
  EXPECT_EQ(cpu_limit_from_quota("150000", "100000"), 2u);      // 1.5 CPUs: two run, throttled
  EXPECT_EQ(cpu_limit_from_quota("50000", "100000"), 1u);
  EXPECT_EQ(cpu_limit_from_quota("9223372036854775807", "1"), 9223372036854775807u);  // no overflow
  EXPECT_EQ(cpu_limit_from_quota("-1", "100000"), std::nullopt);                      // v1: no limit
  EXPECT_EQ(cpu_limit_from_quota("0", "100000"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_quota("100000", "0"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_quota("1e5", "100000"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_quota("", "100000"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_cpu_max("200000 100000\n"), 2u);  // v2 cpu.max
  EXPECT_EQ(cpu_limit_from_cpu_max("250000 100000"), 3u);
  EXPECT_EQ(cpu_limit_from_cpu_max("max 100000\n"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_cpu_max("200000"), std::nullopt);
  EXPECT_EQ(cpu_limit_from_cpu_max(""), std::nullopt);
}

TEST(HardwareThreads, AtLeastOneAndNoMoreThanTheMachineHas) {
  const std::size_t n = hardware_threads();
  EXPECT_GE(n, 1u);
  if (std::thread::hardware_concurrency() > 0) {
    EXPECT_LE(n, std::thread::hardware_concurrency());
  }
  EXPECT_EQ(usable_threads(n + 5), n);
  EXPECT_EQ(usable_threads(1), 1u);
}

}  // namespace
}  // namespace imfphd
