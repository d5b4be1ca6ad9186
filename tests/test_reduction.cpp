#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "imfphd/reduction/reduction.hpp"

namespace imfphd {
namespace {

using C4 = GmComponent<4>;

C4 make(double w, StateVector<4> m, double var, Label label) {
  C4 c;
  c.w = w;
  c.m = m;
  c.P = var * StateCovariance<4>::Identity();
  c.label = label;
  return c;
}

std::vector<C4> random_components(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(0.0, 10.0), w(0.0, 1.0), var(0.5, 3.0);
  std::vector<C4> out;
  for (std::size_t i = 0; i < n; ++i) {
    StateVector<4> m(pos(rng), pos(rng), pos(rng), pos(rng));
    out.push_back(make(w(rng), m, var(rng), static_cast<Label>(i + 1)));
  }
  return out;
}

TEST(Reduction, MergePreservesMass) {
  std::mt19937_64 rng(3);
  const auto components = random_components(60, rng);
  double before = 0.0;
  for (const auto& c : components) before += c.w;
  const auto merged = merge_brute_force(components, 4.0);
  double after = 0.0;
  for (const auto& c : merged) after += c.w;
  EXPECT_LT(merged.size(), components.size());
  EXPECT_NEAR(after, before, 1e-12 * before);
}

TEST(Reduction, MergedMomentsAreTheMomentMatch) {
  const C4 a = make(0.6, StateVector<4>(0, 0, 0, 0), 1.0, 7);
  const C4 b = make(0.2, StateVector<4>(1, 0, 0.5, 0), 2.0, 8);
  const auto merged = merge_brute_force(std::vector<C4>{b, a}, 4.0);
  ASSERT_EQ(merged.size(), 1u);
  const double w = 0.8;
  const StateVector<4> m = (0.6 * a.m + 0.2 * b.m) / w;
  StateCovariance<4> P =
      0.6 * (a.P + (a.m - m) * (a.m - m).transpose()) + 0.2 * (b.P + (b.m - m) * (b.m - m).transpose());
  P /= w;
  EXPECT_DOUBLE_EQ(merged[0].w, w);
  EXPECT_LT((merged[0].m - m).norm(), 1e-14);
  EXPECT_LT((merged[0].P - P).norm(), 1e-13);
  EXPECT_EQ(merged[0].label, 7) << "the heaviest component's label survives a merge";
}

TEST(Reduction, MergeUsesTheHeaviestComponentsCovarianceAndThreshold) {
  // Distance^2 under the heaviest's P = 1: 3.9 merges, 4.1 does not (U = 4).
  const C4 head = make(1.0, StateVector<4>::Zero(), 1.0, 1);
  const C4 near = make(0.1, StateVector<4>(std::sqrt(3.9), 0, 0, 0), 100.0, 2);
  const C4 far = make(0.1, StateVector<4>(std::sqrt(4.1), 0, 0, 0), 100.0, 3);
  const auto merged = merge_brute_force(std::vector<C4>{far, near, head}, 4.0);
  ASSERT_EQ(merged.size(), 2u);
  EXPECT_DOUBLE_EQ(merged[0].w, 1.1);
  EXPECT_EQ(merged[1].label, 3);
}

TEST(Reduction, PruneKeepsExactlyTheComponentsAtOrAboveThreshold) {
  std::vector<C4> c{make(1e-6, StateVector<4>::Zero(), 1, 1), make(1e-5, StateVector<4>::Zero(), 1, 2),
                    make(0.3, StateVector<4>::Zero(), 1, 3), make(9.99e-6, StateVector<4>::Zero(), 1, 4)};
  prune(c, 1e-5);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].label, 2);
  EXPECT_EQ(c[1].label, 3);
}

TEST(Reduction, CapKeepsTheHeaviestAndRescalesToTheSameMass) {
  std::mt19937_64 rng(5);
  auto c = random_components(30, rng);
  double before = 0.0;
  for (const auto& x : c) before += x.w;
  auto sorted = c;
  std::sort(sorted.begin(), sorted.end(), [](const C4& a, const C4& b) { return a.w > b.w; });
  cap(c, 10);
  ASSERT_EQ(c.size(), 10u);
  double after = 0.0;
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(c[i].label, sorted[i].label);
    after += c[i].w;
  }
  EXPECT_NEAR(after, before, 1e-12);
  EXPECT_NEAR(c[0].w / c[1].w, sorted[0].w / sorted[1].w, 1e-12);
}

// A NaN weight ranks last and makes the mass before the cap NaN: the kept weights are then NaN
// rather than silently rescaled by a finite factor. With the NaN outside the kept set and every
// other weight finite, the kept set and its rescaling are those of the finite weights alone.
TEST(Reduction, CapWithANanWeightRanksItLastAndPropagatesTheUnknownMass) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<C4> c{make(0.5, StateVector<4>::Zero(), 1, 1), make(nan, StateVector<4>::Zero(), 1, 2),
                    make(0.3, StateVector<4>::Zero(), 1, 3), make(0.2, StateVector<4>::Zero(), 1, 4)};
  cap(c, 2);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].label, 1);
  EXPECT_EQ(c[1].label, 3);
  EXPECT_TRUE(std::isnan(c[0].w));
  EXPECT_TRUE(std::isnan(c[1].w));

  std::vector<C4> finite{make(0.5, StateVector<4>::Zero(), 1, 1), make(0.3, StateVector<4>::Zero(), 1, 3),
                         make(0.2, StateVector<4>::Zero(), 1, 4)};
  cap(finite, 2);
  ASSERT_EQ(finite.size(), 2u);
  EXPECT_DOUBLE_EQ(finite[0].w, 0.5 * 1.0 / 0.8);
  EXPECT_DOUBLE_EQ(finite[1].w, 0.3 * 1.0 / 0.8);
}

TEST(Reduction, MergesPerModelMomentsWeightedByModelMass) {
  C4 a = make(0.6, StateVector<4>::Zero(), 1.0, 1);
  C4 b = make(0.4, StateVector<4>(0.5, 0, 0, 0), 1.0, 2);
  a.models = {{0.9, a.m, a.P}, {0.1, a.m + StateVector<4>(1, 0, 0, 0), a.P}};
  b.models = {{0.5, b.m, b.P}, {0.5, b.m, 2.0 * b.P}};
  const auto merged = merge_brute_force(std::vector<C4>{a, b}, 4.0);
  ASSERT_EQ(merged.size(), 1u);
  ASSERT_EQ(merged[0].models.size(), 2u);
  EXPECT_NEAR(merged[0].models[0].theta, (0.6 * 0.9 + 0.4 * 0.5) / 1.0, 1e-15);
  EXPECT_NEAR(merged[0].models[1].theta, (0.6 * 0.1 + 0.4 * 0.5) / 1.0, 1e-15);
  const StateVector<4> m1 = (0.06 * a.models[1].m + 0.2 * b.models[1].m) / 0.26;
  EXPECT_LT((merged[0].models[1].m - m1).norm(), 1e-14);
}

}  // namespace
}  // namespace imfphd
