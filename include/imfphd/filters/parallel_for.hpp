#pragma once
// Static partition of [0, n) into contiguous chunks run on std::threads. Callers write each
// chunk's results into its own slot and combine the slots in chunk order, so the output does not
// depend on the thread count.
#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace imfphd {

// Number of chunks parallel_chunks will use for n items on `threads` threads.
inline std::size_t chunk_count(std::size_t n, std::size_t threads, std::size_t min_per_chunk = 64) {
  if (threads <= 1 || n < 2 * min_per_chunk) return 1;
  return std::min(threads, n / min_per_chunk);
}

// Calls f(chunk, begin, end) for every chunk; chunk 0 runs on the calling thread.
template <class F>
void parallel_chunks(std::size_t n, std::size_t chunks, F&& f) {
  if (chunks <= 1) {
    f(std::size_t{0}, std::size_t{0}, n);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(chunks - 1);
  for (std::size_t c = 1; c < chunks; ++c)
    pool.emplace_back([&, c] { f(c, n * c / chunks, n * (c + 1) / chunks); });
  f(std::size_t{0}, std::size_t{0}, n / chunks);
  for (auto& t : pool) t.join();
}

}  // namespace imfphd
