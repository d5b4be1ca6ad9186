#pragma once
// The greedy order of the mixture reduction (heaviest first, ties by position) and a sort into
// it. Every scan ranks hundreds of thousands of components, where a comparison sort was one of
// the costliest steps of the merge; distributing the ranks by their weights' bits (a most
// significant digit first radix sort) gives the same order in a few passes over memory.
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace imfphd {

// A component's place in the greedy order: descending weight, ties by position.
struct WeightRank {
  double w;
  std::uint32_t index;
  friend bool operator<(const WeightRank& a, const WeightRank& b) {
    return a.w > b.w || (a.w == b.w && a.index < b.index);
  }
};

// An integer whose ascending order is the descending order of w (w not NaN): the bits of a
// double order like its value once negative values have all their bits flipped and positive
// ones their sign bit set. -0 is taken as +0, since the two compare equal.
inline std::uint64_t descending_weight_key(double w) {
  constexpr std::uint64_t kSign = std::uint64_t{1} << 63;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(w == 0.0 ? 0.0 : w);
  const std::uint64_t ascending = (bits & kSign) ? ~bits : (bits | kSign);
  return ~ascending;
}

// Below this many ranks sort_few_by_weight is used, whose counts fit on the stack.
// `imfphd_bench --benchmark_filter=SortByWeight` (weights of an updated 25-tile mixture), each
// sort alone, against std::sort: 128 ranks 1.4 against 7.0 us.
inline constexpr std::size_t kRadixSortFrom = 2048;

// sort_by_weight for a few ranks. A comparison sort of random weights mispredicts about every
// other comparison, which made std::sort one of the costliest steps of a small scan. So: one
// counting-sort pass into about n buckets by the keys' high 32 bits (a monotone map of their range
// onto the buckets), which leaves out of order only ranks that share a bucket, then an insertion
// pass by the full order to put those right. Keys spread over their range about as log w does,
// so the buckets are shallow, and the pass's comparisons are nearly all "in order", so they are
// predicted. (Many ranks in one bucket would make the pass quadratic; below kRadixSortFrom that
// stays bounded.)
inline void sort_few_by_weight(std::vector<WeightRank>& v, std::vector<WeightRank>& scratch) {
  constexpr std::size_t kMostBuckets = kRadixSortFrom;
  const std::size_t n = v.size();
  const auto high = [](const WeightRank& r) {
    return static_cast<std::uint32_t>(descending_weight_key(r.w) >> 32);
  };
  std::uint32_t lo = 0xffffffffu, hi = 0;
  for (const WeightRank& r : v) {
    lo = std::min(lo, high(r));
    hi = std::max(hi, high(r));
  }
  const std::size_t buckets = std::clamp<std::size_t>(std::bit_ceil(n), 16, kMostBuckets);
  const int bucket_bits = std::countr_zero(buckets);
  // (hi - lo) >> shift < buckets
  const int shift = std::max(0, static_cast<int>(std::bit_width(hi - lo)) - bucket_bits);
  std::array<std::uint32_t, kMostBuckets> start;
  std::fill_n(start.begin(), buckets, 0u);
  for (const WeightRank& r : v) ++start[(high(r) - lo) >> shift];
  std::uint32_t next = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::uint32_t count = start[b];
    start[b] = next;
    next += count;
  }
  scratch.resize(n);
  for (const WeightRank& r : v) scratch[start[(high(r) - lo) >> shift]++] = r;
  v.swap(scratch);
  for (std::size_t i = 1; i < n; ++i) {
    if (!(v[i] < v[i - 1])) continue;
    const WeightRank r = v[i];
    std::size_t j = i;
    for (; j > 0 && r < v[j - 1]; --j) v[j] = v[j - 1];
    v[j] = r;
  }
}

namespace detail {

// A run of ranks that share a bucket: few, and mostly in order already.
inline void sort_run(WeightRank* first, WeightRank* last) {
  constexpr std::ptrdiff_t kInsertionUpTo = 32;
  if (last - first > kInsertionUpTo) {  // a crowded bucket: many weights within a few ulps
    std::sort(first, last);
    return;
  }
  for (WeightRank* i = first + 1; i < last; ++i) {
    if (!(*i < *(i - 1))) continue;
    const WeightRank r = *i;
    WeightRank* j = i;
    for (; j > first && r < *(j - 1); --j) *j = *(j - 1);
    *j = r;
  }
}

// Writes src[0, n) to dst in `buckets` (a power of two) runs by the position of each key in
// the keys' range, a monotone map, so that run b holds the ranks of keys below run b + 1's.
// Stable: equal keys keep their order. On return ends[b] is where run b ends in dst.
inline void distribute(const WeightRank* src, std::size_t n, WeightRank* dst, std::uint32_t* ends,
                       std::size_t buckets) {
  std::uint64_t lo = ~std::uint64_t{0}, hi = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t key = descending_weight_key(src[i].w);
    lo = std::min(lo, key);
    hi = std::max(hi, key);
  }
  // (hi - lo) >> shift < buckets
  const int shift = std::max(0, static_cast<int>(std::bit_width(hi - lo)) - std::countr_zero(buckets));
  const auto bucket = [&](const WeightRank& r) { return (descending_weight_key(r.w) - lo) >> shift; };
  std::fill_n(ends, buckets, 0u);
  for (std::size_t i = 0; i < n; ++i) ++ends[bucket(src[i])];
  std::uint32_t next = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::uint32_t count = ends[b];
    ends[b] = next;
    next += count;
  }
  for (std::size_t i = 0; i < n; ++i) dst[ends[bucket(src[i])]++] = src[i];
}

// src[0, n) sorted into dst: one distribution into about n runs, then each run sorted.
inline void sort_by_buckets(const WeightRank* src, std::size_t n, WeightRank* dst, std::uint32_t* ends,
                            std::size_t most_buckets) {
  const std::size_t buckets = std::clamp<std::size_t>(std::bit_ceil(n), 16, most_buckets);
  distribute(src, n, dst, ends, buckets);
  std::uint32_t begin = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    sort_run(dst + begin, dst + ends[b]);
    begin = ends[b];
  }
}

}  // namespace detail

// From this many ranks sort_by_weight distributes twice: into a few thousand runs, then each run
// (a few hundred ranks, in the cache) into runs of its own. A single distribution over a million
// runs writes all over memory. `imfphd_bench --benchmark_filter=SortByWeight`.
inline constexpr std::size_t kTwoLevelSortFrom = std::size_t{1} << 18;
inline constexpr std::size_t kTopLevelRuns = 2048;

// Sorts v (no NaN weights) into WeightRank's order, the result std::sort would give, provided v
// lists equal weights in ascending index (as it does when filled in index order): the
// distributions are stable, and a run sorts by the full order. The keys spread over their range
// about as log w does, so the runs are short; a crowded run falls to std::sort. `scratch` and
// `ends` are working space, kept by a caller that sorts every scan so that it does not allocate.
inline void sort_by_weight(std::vector<WeightRank>& v, std::vector<WeightRank>& scratch,
                           std::vector<std::uint32_t>& ends) {
  const std::size_t n = v.size();
  if (n < 2) return;
  if (n < kRadixSortFrom) {
    sort_few_by_weight(v, scratch);
    return;
  }
  scratch.resize(n);
  if (n < kTwoLevelSortFrom) {
    ends.resize(std::bit_ceil(n));
    detail::sort_by_buckets(v.data(), n, scratch.data(), ends.data(), kTwoLevelSortFrom);
    v.swap(scratch);
    return;
  }
  // The top level's runs in scratch, each then sorted into its place in v.
  std::array<std::uint32_t, kTopLevelRuns> top;
  detail::distribute(v.data(), n, scratch.data(), top.data(), kTopLevelRuns);
  std::uint32_t begin = 0;
  for (const std::uint32_t end : top) {
    const std::size_t count = end - begin;
    if (count > 0) {
      ends.resize(std::max<std::size_t>(std::bit_ceil(count), 16));
      detail::sort_by_buckets(scratch.data() + begin, count, v.data() + begin, ends.data(),
                              kTwoLevelSortFrom);
    }
    begin = end;
  }
}

inline void sort_by_weight(std::vector<WeightRank>& v, std::vector<WeightRank>& scratch) {
  std::vector<std::uint32_t> ends;
  sort_by_weight(v, scratch, ends);
}

}  // namespace imfphd
