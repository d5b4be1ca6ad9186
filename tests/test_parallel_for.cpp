// parallel_chunks: every chunk runs exactly once over its own range, whatever the thread count,
// and a chunk's exception reaches the caller.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>

#include "imfphd/filters/parallel_for.hpp"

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

}  // namespace
}  // namespace imfphd
