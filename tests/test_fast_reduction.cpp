// The bucketed greedy merge gives exactly merge_brute_force's result: same heads in the same
// order, same members, same moments (per-model moments too).
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "imfphd/reduction/reduction.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

std::vector<GmComponent<4>> clustered(Rng& rng, std::size_t clusters, std::size_t per_cluster,
                                      bool with_models) {
  std::vector<GmComponent<4>> out;
  for (std::size_t c = 0; c < clusters; ++c) {
    const double cx = 2000.0 * uniform01(rng), cy = 2000.0 * uniform01(rng);
    for (std::size_t i = 0; i < per_cluster; ++i) {
      GmComponent<4> g;
      // Equal weights now and then, so ties are broken by index.
      g.w = i % 7 == 0 ? 0.25 : uniform01(rng);
      const double spread = std::pow(10.0, 2.0 * uniform01(rng) - 1.0);
      g.m << cx + spread * standard_normal(rng), standard_normal(rng), cy + spread * standard_normal(rng),
          standard_normal(rng);
      Eigen::Matrix4d A;  // from rng, not Eigen's Random(): the tests must not depend on their order
      for (int e = 0; e < 16; ++e) A.data()[e] = 2.0 * uniform01(rng) - 1.0;
      g.P = std::pow(10.0, 2.0 * uniform01(rng) - 1.0) *
            (A * A.transpose() + 0.1 * Eigen::Matrix4d::Identity());
      g.label = static_cast<Label>(out.size() + 1);
      if (with_models)
        for (int u = 0; u < 2; ++u) g.models.push_back({u == 0 ? 0.3 : 0.7, g.m, g.P * (1.0 + u)});
      out.push_back(g);
    }
  }
  return out;
}

// Equal, or both NaN (a NaN weight or mean must come out as NaN on both paths).
bool same(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}
template <class M>
bool same(const M& a, const M& b) {
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!same(a.data()[i], b.data()[i])) return false;
  return true;
}

void expect_same(const std::vector<GmComponent<4>>& a, const std::vector<GmComponent<4>>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t j = 0; j < a.size(); ++j) {
    ASSERT_TRUE(same(a[j].w, b[j].w)) << j;
    ASSERT_EQ(a[j].label, b[j].label) << j;
    ASSERT_TRUE(same(a[j].m, b[j].m)) << j;
    ASSERT_TRUE(same(a[j].P, b[j].P)) << j;
    ASSERT_EQ(a[j].models.size(), b[j].models.size());
    for (std::size_t u = 0; u < a[j].models.size(); ++u) {
      ASSERT_TRUE(same(a[j].models[u].theta, b[j].models[u].theta)) << j;
      ASSERT_TRUE(same(a[j].models[u].m, b[j].models[u].m)) << j;
      ASSERT_TRUE(same(a[j].models[u].P, b[j].models[u].P)) << j;
    }
  }
}

TEST(FastReduction, BucketedMergeEqualsBruteForceMerge) {
  Rng rng(3);
  for (bool with_models : {false, true}) {
    const auto components = clustered(rng, 40, 25, with_models);
    const auto oracle = merge_brute_force(components, 4.0);
    ASSERT_LT(oracle.size(), components.size() * 3 / 4);  // plenty of merging happened
    ASSERT_GT(oracle.size(), 40u);
    expect_same(oracle, merge_bucketed(components, 4.0, 0, 2));
    expect_same(oracle, merge_bucketed(components, 4.0, 2, -1));  // one indexed axis
    expect_same(oracle, merge_bucketed(components, 4.0, 1, 3));   // the velocity axes work too
  }
}

// The dynamic-size path (any model but 4 x 2) takes the same box searches, through run-time sizes.
TEST(FastReduction, DynamicSizeBucketedMergeEqualsFixedSize) {
  Rng rng(12);
  const auto components = clustered(rng, 40, 25, true);
  std::vector<GmComponent<Eigen::Dynamic>> dynamic;
  for (const auto& c : components) {
    GmComponent<Eigen::Dynamic> d;
    d.w = c.w;
    d.m = c.m;
    d.P = c.P;
    d.label = c.label;
    for (const auto& mu : c.models) d.models.push_back({mu.theta, mu.m, mu.P});
    dynamic.push_back(d);
  }
  const auto oracle = merge_brute_force(components, 4.0);
  ASSERT_LT(oracle.size(), components.size() * 3 / 4);
  // The head loop and the three passes, on one thread and two.
  for (const auto& merged : {merge_bucketed(dynamic, 4.0, 0, 2), merge_bucketed(dynamic, 4.0, 0, 2, 1, 0, 0),
                             merge_bucketed(dynamic, 4.0, 0, 2, 2, 0)}) {
    ASSERT_EQ(merged.size(), oracle.size());
    for (std::size_t j = 0; j < oracle.size(); ++j) {
      ASSERT_EQ(merged[j].w, oracle[j].w) << j;
      ASSERT_EQ(merged[j].label, oracle[j].label) << j;
      ASSERT_TRUE(merged[j].m == oracle[j].m) << j;
      ASSERT_TRUE(merged[j].P == oracle[j].P) << j;
    }
  }
}

TEST(FastReduction, BucketedMergeHandlesLargeThresholdAndEmptyInput) {
  Rng rng(8);
  const auto components = clustered(rng, 10, 10, false);
  expect_same(merge_brute_force(components, 400.0), merge_bucketed(components, 400.0, 0, 2));
  const double inf = std::numeric_limits<double>::infinity();
  expect_same(merge_brute_force(components, inf), merge_bucketed(components, inf, 0, 2));
  EXPECT_TRUE(merge_bucketed(std::vector<GmComponent<4>>{}, 4.0, 0, 2).empty());
}

// Over 2,048 components, and the three-pass merge forced (parallel_merge_from = 0 on several
// threads, serial_passes_from = 0 on one).
TEST(FastReduction, MergeOnSeveralThreadsEqualsBruteForceMerge) {
  Rng rng(21);
  for (bool with_models : {false, true}) {
    const auto components = clustered(rng, 120, 25, with_models);
    const auto oracle = merge_brute_force(components, 4.0);
    ASSERT_LT(oracle.size(), components.size() * 3 / 4);
    for (std::size_t threads : {2, 3, 8}) {
      expect_same(oracle, merge_bucketed(components, 4.0, 0, 2, threads, 0));
      expect_same(oracle, merge_bucketed(components, 4.0, 2, -1, threads, 0));
    }
    expect_same(oracle, merge_bucketed(components, 4.0, 0, 2, 1, 0, 0));
    expect_same(oracle, merge_bucketed(components, 4.0, 2, -1, 1, 0, 0));
  }
}

// Wide components crowded together: every box holds nearly all the others, so the three-pass
// merge's first pass (every component searching its box) would cost J^2 and gives up for the
// head loop part way through. The result must not depend on where it gave up.
TEST(FastReduction, CrowdedMixtureFallsBackToTheHeadLoopExactly) {
  Rng rng(23);
  auto components = clustered(rng, 1, 3000, false);
  for (auto& c : components) c.P *= 1e4;
  const auto oracle = merge_brute_force(components, 0.01);
  ASSERT_GT(oracle.size(), 10u);
  for (std::size_t threads : {1, 2})
    expect_same(oracle, merge_bucketed(components, 0.01, 0, 2, threads, 0, 0));
}

// A component whose box is unbounded (an infinite or NaN variance) searches everything; NaN
// weights and means, a covariance that is not positive definite and exact duplicates stay exact.
TEST(FastReduction, MergeOnSeveralThreadsStaysExactOnDegenerateComponents) {
  Rng rng(22);
  auto components = clustered(rng, 100, 25, false);
  components[10].P(0, 0) = std::numeric_limits<double>::infinity();
  components[20].w = std::numeric_limits<double>::quiet_NaN();
  components[30].m[2] = std::numeric_limits<double>::quiet_NaN();
  components[40].P = -components[40].P;
  components[50] = components[51];
  const auto oracle = merge_brute_force(components, 4.0);
  for (std::size_t threads : {1, 2, 4})
    expect_same(oracle, merge_bucketed(components, 4.0, 0, 2, threads, 0));
  expect_same(oracle, merge_bucketed(components, 4.0, 0, 2, 1, 0, 0));  // three passes, one thread
  components[10].P(0, 0) = std::numeric_limits<double>::quiet_NaN();
  const auto oracle_nan = merge_brute_force(components, 4.0);
  for (std::size_t threads : {1, 2})
    expect_same(oracle_nan, merge_bucketed(components, 4.0, 0, 2, threads, 0));
  expect_same(oracle_nan, merge_bucketed(components, 4.0, 0, 2, 1, 0, 0));
}

TEST(FastReduction, ReduceBucketedEqualsReduceBruteForce) {
  Rng rng(12);
  auto a = clustered(rng, 30, 20, false);
  for (std::size_t i = 0; i < a.size(); i += 5) a[i].w = 1e-7;  // some are pruned
  auto b = a;
  ReductionParameters params;
  params.max_components = 50;
  reduce_brute_force(a, params, 0, 2);
  reduce_bucketed(b, params, 0, 2);
  expect_same(a, b);
  EXPECT_EQ(a.size(), 50u);
}

// reduce() on axes keeps its result in spatial order: by the slot, in a grid over the pruned
// mixture, of each component's head (the input component whose label it keeps). The components
// are those of merge then cap, and the brute-force search gives the same order.
TEST(FastReduction, ReduceLeavesTheMixtureInTheOrderOfItsHeadsInTheGrid) {
  Rng rng(21);
  const auto input = clustered(rng, 40, 20, false);
  for (std::size_t J_max : {std::size_t{10000}, std::size_t{300}}) {
    auto pruned = input;
    for (std::size_t i = 0; i < pruned.size(); i += 6) pruned[i].w = 1e-7;
    auto reduced = pruned;
    ReductionParameters params;
    params.max_components = J_max;
    MixtureReducer<4>().reduce(reduced, params, 0, 2);
    auto oracle = pruned;
    reduce_brute_force(oracle, params, 0, 2);
    expect_same(oracle, reduced);
    // The three passes on one thread (their serial walk, then the cap in spatial order).
    auto in_passes = pruned;
    MixtureReducer<4>(0, 0).reduce(in_passes, params, 0, 2);
    expect_same(oracle, in_passes);

    prune(pruned, params.prune_threshold);
    std::vector<double> x, y;
    for (const auto& c : pruned) x.push_back(c.m[0]), y.push_back(c.m[2]);
    GridIndex grid;
    grid.build(x.data(), y.data(), pruned.size());
    std::map<Label, std::size_t> slot_of_label;
    for (std::size_t k = 0; k < grid.items().size(); ++k) slot_of_label[pruned[grid.items()[k]].label] = k;
    for (std::size_t j = 1; j < reduced.size(); ++j)
      ASSERT_LT(slot_of_label.at(reduced[j - 1].label), slot_of_label.at(reduced[j].label)) << j;

    auto by_weight = merge_bucketed(pruned, params.merge_threshold, 0, 2);
    cap(by_weight, J_max);
    ASSERT_EQ(by_weight.size(), std::min(J_max, by_weight.size()));
    const auto by_label = [](auto v) {
      std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.label < b.label; });
      return v;
    };
    expect_same(by_label(by_weight), by_label(reduced));
  }
  // Without axes, weight order.
  auto unordered = input;
  reduce_brute_force(unordered, ReductionParameters{});
  for (std::size_t j = 1; j < unordered.size(); ++j) ASSERT_GE(unordered[j - 1].w, unordered[j].w);
}

// Large enough for the parallel weight sort (over 8,192 components) and the parallel cap: the
// same components on any thread count, including weight ties at the J_max boundary.
TEST(FastReduction, ReduceOnSeveralThreadsEqualsOneThread) {
  Rng rng(31);
  auto one = clustered(rng, 500, 25, false);
  for (std::size_t i = 0; i < one.size(); i += 3) one[i].w = 0.5;  // ties everywhere
  ReductionParameters params;
  params.max_components = 4000;
  MixtureReducer<4> serial;
  auto input = one;
  serial.reduce(one, params, 0, 2, 1);
  ASSERT_EQ(one.size(), 4000u);
  for (std::size_t threads : {2u, 3u}) {
    auto many = input;
    MixtureReducer<4> parallel(0);  // the three-pass merge at any size
    parallel.reduce(many, params, 0, 2, threads);
    expect_same(one, many);
    auto capped_one = input, capped_many = input;
    serial.cap(capped_one, 10000, 1);
    parallel.cap(capped_many, 10000, threads);
    expect_same(capped_one, capped_many);
  }
}

}  // namespace
}  // namespace imfphd
