#pragma once
// The greedy order of the mixture reduction (heaviest first, ties by position) and a sort into
// it. Every scan ranks hundreds of thousands of components, where a comparison sort was one of
// the costliest steps of the merge; a radix sort on the weights' bits gives the same order in a
// few passes over memory.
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

// Below this many ranks sort_few_by_weight is used: the full radix sort's fixed cost, clearing
// and summing its digit counts, is about 6 us. `imfphd_bench --benchmark_filter=SortByWeight`
// (weights of an updated 25-tile mixture), each sort alone: 128 ranks 1.4 us against 7.0 us
// (std::sort then); 2,047 ranks 30.6 against 28.3 us; 4,000 ranks 65.7 against 50.8 us.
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

// Sorts v (no NaN weights) into WeightRank's order, the result std::sort would give, provided v
// lists equal weights in ascending index (as it does when filled in index order): a stable
// least-significant-digit radix sort keeps them so. Digits on which all keys agree are skipped.
inline void sort_by_weight(std::vector<WeightRank>& v, std::vector<WeightRank>& scratch) {
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kBits;
  constexpr int kDigits = (64 + kBits - 1) / kBits;
  const std::size_t n = v.size();
  if (n < 2) return;
  if (n < kRadixSortFrom) {
    sort_few_by_weight(v, scratch);
    return;
  }
  std::vector<std::array<std::size_t, kBuckets>> count(kDigits);
  for (auto& c : count) c.fill(0);
  for (const WeightRank& r : v) {
    const std::uint64_t key = descending_weight_key(r.w);
    for (int d = 0; d < kDigits; ++d) ++count[d][(key >> (d * kBits)) & (kBuckets - 1)];
  }
  scratch.resize(n);
  for (int d = 0; d < kDigits; ++d) {
    auto& c = count[d];
    const std::uint64_t first_digit = (descending_weight_key(v.front().w) >> (d * kBits)) & (kBuckets - 1);
    if (c[first_digit] == n) continue;  // every key has this digit: the pass would not move anything
    std::size_t start = 0;
    for (auto& bucket : c) {
      const std::size_t k = bucket;
      bucket = start;
      start += k;
    }
    for (const WeightRank& r : v)
      scratch[c[(descending_weight_key(r.w) >> (d * kBits)) & (kBuckets - 1)]++] = r;
    v.swap(scratch);
  }
}

}  // namespace imfphd
