// sort_by_weight gives exactly std::sort's greedy order: descending weight, ties by index.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "imfphd/reduction/weight_rank.hpp"

namespace imfphd {
namespace {

std::vector<WeightRank> in_index_order(const std::vector<double>& w) {
  std::vector<WeightRank> v(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) v[i] = {w[i], static_cast<std::uint32_t>(i)};
  return v;
}

void expect_std_sort_order(const std::vector<double>& w) {
  auto expected = in_index_order(w);
  std::sort(expected.begin(), expected.end());
  auto sorted = in_index_order(w);
  std::vector<WeightRank> scratch;
  sort_by_weight(sorted, scratch);
  ASSERT_EQ(sorted.size(), expected.size());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    ASSERT_EQ(sorted[i].index, expected[i].index) << "at " << i << " of " << w.size();
    ASSERT_EQ(sorted[i].w, expected[i].w);
  }
}

TEST(WeightRank, KeyOrderIsDescendingWeightOrder) {
  const double inf = std::numeric_limits<double>::infinity();
  const double tiny = std::numeric_limits<double>::denorm_min();
  const std::vector<double> descending{inf,  1e300, 2.0,   1.0,  1e-5,   1e-300,
                                       tiny, 0.0,   -tiny, -1.0, -1e300, -inf};
  for (std::size_t i = 0; i + 1 < descending.size(); ++i)
    EXPECT_LT(descending_weight_key(descending[i]), descending_weight_key(descending[i + 1])) << i;
  EXPECT_EQ(descending_weight_key(0.0), descending_weight_key(-0.0));
}

TEST(WeightRank, RadixSortEqualsStdSortOnTiesZerosInfinitiesAndSubnormals) {
  const double inf = std::numeric_limits<double>::infinity();
  expect_std_sort_order({});
  expect_std_sort_order({0.5});
  const std::vector<double> special = {0.0,
                                       -0.0,
                                       0.0,
                                       -0.0,
                                       1.0,
                                       -inf,
                                       inf,
                                       -inf,
                                       inf,
                                       std::numeric_limits<double>::denorm_min(),
                                       -std::numeric_limits<double>::denorm_min()};
  expect_std_sort_order(special);
  // The same values repeated past kRadixSortFrom, where the distribution into many runs takes over.
  std::vector<double> many;
  while (many.size() < kRadixSortFrom + 7) many.insert(many.end(), special.begin(), special.end());
  expect_std_sort_order(many);
  std::mt19937_64 rng(11);
  for (const std::size_t n : std::vector<std::size_t>{2, 100, kRadixSortFrom - 1, kRadixSortFrom, 5000,
                                                      200000, kTwoLevelSortFrom + 5}) {
    std::vector<double> w(n);
    // A few distinct values, so that most of the order falls to the index, then spread weights
    // as the filter makes them, from the prune threshold to several targets' worth.
    std::uniform_int_distribution<int> pick(0, 7);
    const double few[8] = {0.3, 1e-5, 0.3, 2.0, 0.0, -0.0, 1e-5, 0.7};
    for (auto& x : w) x = few[pick(rng)];
    expect_std_sort_order(w);
    std::uniform_real_distribution<double> log10w(-5.0, 1.0);
    for (auto& x : w) x = std::pow(10.0, log10w(rng));
    for (std::size_t i = 0; i < n / 10; ++i) w[rng() % n] = w[rng() % n];  // some exact ties
    expect_std_sort_order(w);
    // Weights a few ulps apart, in random order: below kRadixSortFrom they share their keys'
    // high bits, so only the insertion pass can order them; from there they crowd a few runs,
    // which std::sort orders.
    std::uniform_int_distribution<int> ulps(0, 40);
    for (auto& x : w) {
      x = 0.3;
      for (int k = ulps(rng); k > 0; --k) x = std::nextafter(x, 1.0);
    }
    expect_std_sort_order(w);
  }
}

}  // namespace
}  // namespace imfphd
