#pragma once
// std::sort on several threads: contiguous parts are sorted in parallel, then merged pairwise in
// parallel rounds. For a comparator that is a total order (no two elements equivalent) the result
// is exactly std::sort's, whatever the thread count.
#include <algorithm>
#include <cstddef>
#include <vector>

#include "imfphd/filters/parallel_for.hpp"

namespace imfphd {

template <class T, class Less = std::less<T>>
void parallel_sort(std::vector<T>& v, std::size_t threads, std::vector<T>& scratch, Less less = {},
                   std::size_t min_per_part = 4096) {
  const std::size_t n = v.size();
  std::size_t parts = threads <= 1 ? 1 : std::min(threads, n / min_per_part);
  if (parts <= 1) {
    std::sort(v.begin(), v.end(), less);
    return;
  }
  std::vector<std::size_t> begin(parts + 1);
  for (std::size_t p = 0; p <= parts; ++p) begin[p] = chunk_begin(n, parts, p);
  const auto at = [](std::vector<T>& x, std::size_t i) { return x.begin() + static_cast<std::ptrdiff_t>(i); };
  parallel_chunks(parts, {parts, std::min(threads, parts)}, [&](std::size_t p, std::size_t, std::size_t) {
    std::sort(at(v, begin[p]), at(v, begin[p + 1]), less);
  });
  scratch.resize(n);
  while (parts > 1) {
    const std::size_t pairs = (parts + 1) / 2;
    parallel_chunks(pairs, {pairs, std::min(threads, pairs)}, [&](std::size_t q, std::size_t, std::size_t) {
      const std::size_t lo = begin[2 * q], mid = begin[std::min(2 * q + 1, parts)],
                        hi = begin[std::min(2 * q + 2, parts)];
      std::merge(at(v, lo), at(v, mid), at(v, mid), at(v, hi), at(scratch, lo), less);
    });
    for (std::size_t q = 0; q < pairs; ++q) begin[q] = begin[std::min(2 * q, parts)];
    begin[pairs] = n;
    begin.resize(pairs + 1);
    parts = pairs;
    v.swap(scratch);
  }
}

}  // namespace imfphd
