// parallel_sort gives exactly std::sort's order for a total order, whatever the thread count and
// however the parts fall (odd part counts leave one part to carry through a merge round).
#include <gtest/gtest.h>

#include <random>

#include "imfphd/filters/parallel_sort.hpp"

namespace imfphd {
namespace {

struct Keyed {
  int key;
  std::size_t index;
  friend bool operator<(const Keyed& a, const Keyed& b) {
    return a.key < b.key || (a.key == b.key && a.index < b.index);
  }
  friend bool operator==(const Keyed&, const Keyed&) = default;
};

TEST(ParallelSort, EqualsStdSortOnAnyThreadCount) {
  std::mt19937 rng(5);
  for (std::size_t n : {0u, 1u, 100u, 8191u, 8192u, 20000u, 60001u}) {
    std::vector<Keyed> input(n);
    // Few distinct keys, so most comparisons fall to the index.
    for (std::size_t i = 0; i < n; ++i) input[i] = {static_cast<int>(rng() % 50), i};
    std::shuffle(input.begin(), input.end(), rng);
    auto expected = input;
    std::sort(expected.begin(), expected.end());
    for (std::size_t threads : {1u, 2u, 3u, 5u, 8u}) {
      auto v = input;
      std::vector<Keyed> scratch;
      parallel_sort(v, threads, scratch);
      ASSERT_EQ(v, expected) << "n=" << n << " threads=" << threads;
    }
  }
}

TEST(ParallelSort, UsesTheGivenComparator) {
  std::vector<int> v(30000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<int>((i * 7919) % v.size());
  std::vector<int> scratch;
  parallel_sort(v, 3, scratch, std::greater<int>{});
  EXPECT_TRUE(std::is_sorted(v.begin(), v.end(), std::greater<int>{}));
  EXPECT_EQ(v.front(), 29999);
}

}  // namespace
}  // namespace imfphd
