#pragma once
// [0, n) cut into contiguous chunks run on the shared thread pool's workers. Callers write each chunk's
// results into its own slot and combine the slots in chunk order, so the output does not depend on the thread
// count. There are several chunks per thread, handed out as threads come free: per-item costs are
// uneven (births have wide gates; the heaviest components, listed first, keep the most terms), and
// one chunk per thread left one thread doing most of the work.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <limits>
#include <thread>
#include <vector>

#include "imfphd/core/thread_pool.hpp"

namespace imfphd {

// One chunk's own result or scratch, alone on its cache lines. Chunks on different threads write
// their slots' headers all the time (a vector's end pointer on every push_back); slots packed
// side by side would share lines, and each write would pull the line from the other core.
template <class T>
struct alignas(128) PerChunk {
  T value;
};

// How n items are split: `chunks` contiguous chunks shared out among `threads` threads.
struct ChunkPlan {
  std::size_t chunks = 1;
  std::size_t threads = 1;
};

inline constexpr std::size_t kChunksPerThread = 8;

// The plan for n items on `threads` threads, with at least min_per_chunk items per chunk.
inline ChunkPlan chunk_plan(std::size_t n, std::size_t threads, std::size_t min_per_chunk = 64) {
  if (threads <= 1 || n < 2 * min_per_chunk) return {};
  // Saturated: a huge thread count (say 2^61) wrapped the product to 0 chunks, and chunk 0 then
  // wrote past the callers' per-chunk results.
  const std::size_t most = std::numeric_limits<std::size_t>::max() / kChunksPerThread;
  const std::size_t chunks = std::min(n / min_per_chunk, std::min(threads, most) * kChunksPerThread);
  return {chunks, std::min(threads, chunks)};
}

// The first item of chunk c of n items in `chunks` chunks (c == chunks gives n).
inline std::size_t chunk_begin(std::size_t n, std::size_t chunks, std::size_t c) {
  return n / chunks * c + std::min(c, n % chunks);
}

// The threads a parallel step can use: at most the CPUs the process may run on (hardware_threads).
// A step ends when every one of its threads has, so a thread with no core to run on holds the
// others until it is scheduled: on 2 cores, 3 threads made a 7-tile scan 3.5 times slower than 1.
// The output does not depend on the thread count, so the cap changes nothing else.
inline std::size_t usable_threads(std::size_t threads) {
  const std::size_t hardware = hardware_threads();
  return hardware > 0 ? std::min(threads, hardware) : threads;
}

// Calls f(chunk, begin, end) once for every chunk of the plan; the calling thread is one of the
// workers (at most usable_threads(plan.threads) of them; the chunks are as planned whatever their
// number). The first exception a chunk throws is rethrown here once every thread has stopped.
template <class F>
void parallel_chunks(std::size_t n, ChunkPlan plan, F&& f) {
  plan.threads = usable_threads(plan.threads);
  if (plan.chunks <= 1 || plan.threads <= 1) {
    for (std::size_t c = 0; c < std::max<std::size_t>(plan.chunks, 1); ++c)
      f(c, chunk_begin(n, std::max<std::size_t>(plan.chunks, 1), c),
        chunk_begin(n, std::max<std::size_t>(plan.chunks, 1), c + 1));
    return;
  }
  std::atomic<std::size_t> next{0};
  std::vector<std::exception_ptr> errors(plan.threads);
  const auto work = [&](std::size_t worker) {
    try {
      for (std::size_t c = next++; c < plan.chunks; c = next++)
        f(c, chunk_begin(n, plan.chunks, c), chunk_begin(n, plan.chunks, c + 1));
    } catch (...) {
      errors[worker] = std::current_exception();
      next = plan.chunks;  // the others stop after their current chunk
    }
  };
  if (!ThreadPool::shared().try_run(plan.threads, work)) {
    // The pool is running another job (another caller's, or this one's from inside a chunk).
    std::vector<std::thread> threads;
    threads.reserve(plan.threads - 1);
    for (std::size_t t = 1; t < plan.threads; ++t) threads.emplace_back(work, t);
    work(0);
    for (auto& t : threads) t.join();
  }
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace imfphd
