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

// The gate's forward substitution on its own Cholesky factor against d' P^-1 d from Eigen's LDLT,
// for covariances from well to badly conditioned (condition numbers up to about 1e12), fixed and
// dynamic size. Points within a relative 1e-6 of the threshold are left out: there round-off
// may decide either way.
TEST(MergeGate, AgreesWithTheMahalanobisDistanceFromAnLdltSolve) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> log_scale(-6.0, 6.0);
  const double U = 4.0;
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 300; ++trial) {
    StateCovariance<4> A;
    for (int i = 0; i < 16; ++i) A.data()[i] = normal(rng);
    const Eigen::HouseholderQR<StateCovariance<4>> qr(A);
    const StateCovariance<4> Q = qr.householderQ();
    StateVector<4> eigen;
    for (int i = 0; i < 4; ++i) eigen[i] = std::pow(10.0, log_scale(rng));
    StateCovariance<4> P = Q * eigen.asDiagonal() * Q.transpose();
    symmetrize(P);
    StateVector<4> head;
    for (int i = 0; i < 4; ++i) head[i] = 100.0 * normal(rng);
    const MergeGate<4> gate(head, P, U);
    const Matrix P_dynamic = P;
    const Vector head_dynamic = head;
    const MergeGate<Eigen::Dynamic> gate_dynamic(head_dynamic, P_dynamic, U);
    const Eigen::LDLT<StateCovariance<4>> ldlt(P);
    for (int point = 0; point < 20; ++point) {
      // Points spread around the head in P's own shape, so both sides of U are hit.
      StateVector<4> unit;
      for (int i = 0; i < 4; ++i) unit[i] = normal(rng);
      const StateVector<4> m = head + 1.3 * (Q * (eigen.cwiseSqrt().asDiagonal() * unit));
      const StateVector<4> d = m - head;
      const double d2 = d.dot(ldlt.solve(d));
      if (std::abs(d2 - U) <= 1e-6 * U) continue;
      const bool expected = d2 <= U;
      EXPECT_EQ(gate.admits_mean(m), expected) << "trial " << trial << " d2 " << d2;
      EXPECT_EQ(gate_dynamic.admits_mean(Vector(m)), expected) << "trial " << trial << " d2 " << d2;
      (expected ? inside : outside)++;
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
}

// A covariance that is not positive definite, or not finite, gives a gate that admits nothing,
// not even its own mean (the merge then keeps such a head alone).
TEST(MergeGate, AdmitsNothingUnderACovarianceThatIsNotPositiveDefinite) {
  const StateVector<4> head = StateVector<4>::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<StateCovariance<4>> bad;
  bad.push_back(StateCovariance<4>::Zero());
  StateCovariance<4> indefinite = StateCovariance<4>::Identity();
  indefinite(3, 3) = -1.0;
  bad.push_back(indefinite);
  StateCovariance<4> singular = StateCovariance<4>::Identity();
  singular(2, 3) = singular(3, 2) = 1.0;  // rows 2 and 3 equal
  singular(2, 2) = singular(3, 3) = 1.0;
  bad.push_back(singular);
  StateCovariance<4> with_nan = StateCovariance<4>::Identity();
  with_nan(1, 0) = with_nan(0, 1) = nan;
  bad.push_back(with_nan);
  StateCovariance<4> with_inf = StateCovariance<4>::Identity();
  with_inf(2, 2) = inf;
  bad.push_back(with_inf);
  for (std::size_t b = 0; b < bad.size(); ++b) {
    const MergeGate<4> gate(head, bad[b], 4.0);
    EXPECT_FALSE(gate.admits_mean(head)) << "covariance " << b;
    EXPECT_FALSE(gate.admits_mean(StateVector<4>::Constant(1e-3))) << "covariance " << b;
  }
  const MergeGate<4> good(head, StateCovariance<4>::Identity(), 4.0);
  EXPECT_TRUE(good.admits_mean(head));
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

// With T = 0 weightless terms survive the prune (p_D = 1 gives missed-detection terms of weight 0).
// Merged, they have no moments to match: the result is the head's, not 0/0.
TEST(Reduction, WeightlessComponentsMergeWithoutNaN) {
  std::vector<C4> components = {make(0.0, StateVector<4>(1, 2, 3, 4), 1.0, 1),
                                make(0.0, StateVector<4>(1, 2, 3, 4.5), 2.0, 2),
                                make(0.5, StateVector<4>(50, 0, 0, 0), 1.0, 3)};
  for (const bool indexed : {false, true}) {
    std::vector<C4> in = components;
    MixtureReducer<4> reducer;
    ReductionParameters params;
    params.prune_threshold = 0.0;
    reducer.reduce(in, params, indexed ? 0 : -1, indexed ? 2 : -1);
    ASSERT_EQ(in.size(), 2u);
    for (const auto& c : in) {
      EXPECT_TRUE(c.m.allFinite()) << c.m.transpose();
      EXPECT_TRUE(c.P.allFinite());
      if (c.w == 0.0) {
        EXPECT_EQ(c.m, components[0].m);
        EXPECT_EQ(c.P, components[0].P);
      }
    }
  }
}

// The moment match depends only on the weights' ratios, so weights scaled by a power of two
// (here exactly representable: subnormal ones, which T = 0 keeps, and ones near DBL_MAX) must
// give the same moments bit for bit. Unscaled, w m and w P underflowed (the covariance lost its
// small entries and was not positive definite) or overflowed (the mean became inf).
TEST(Reduction, MergedMomentsDependOnlyOnTheWeightsRatiosDownToSubnormalAndUpToHugeWeights) {
  StateCovariance<4> P = StateVector<4>(1.1e-3, 0.7, 2.1, 0.9).asDiagonal();
  P(0, 1) = P(1, 0) = -9e-4;
  const auto members = [&](double w_scale) {
    C4 a = make(0.75 * w_scale, StateVector<4>(2224.8, 0.5, 2.0, -0.5), 1.0, 1);
    C4 b = make(0.25 * w_scale, StateVector<4>(2224.81, 0.52, 2.01, -0.5), 1.0, 2);
    a.P = P;
    b.P = 1.5 * P;
    a.models = {{0.9, a.m, a.P}, {0.1, a.m, 2.0 * a.P}};
    b.models = {{0.5, b.m, b.P}, {0.5, b.m, 2.0 * b.P}};
    return std::vector<C4>{a, b};
  };
  const C4 reference = merge_brute_force(members(1.0), 4.0).at(0);
  ASSERT_TRUE(Eigen::LLT<StateCovariance<4>>(reference.P).info() == Eigen::Success);
  for (const double w_scale : {std::ldexp(1.0, -1068), std::ldexp(1.0, -1040), std::ldexp(1.0, 1000)}) {
    for (const auto& merged :
         {merge_brute_force(members(w_scale), 4.0), merge_bucketed(members(w_scale), 4.0, 0, 2)}) {
      ASSERT_EQ(merged.size(), 1u) << w_scale;
      EXPECT_EQ(merged[0].w, w_scale) << "0.75 + 0.25, scaled";
      EXPECT_TRUE(merged[0].m == reference.m) << w_scale << ": " << merged[0].m.transpose();
      EXPECT_TRUE(merged[0].P == reference.P) << w_scale << ":\n" << merged[0].P;
      ASSERT_EQ(merged[0].models.size(), 2u);
      for (std::size_t u = 0; u < 2; ++u) {
        EXPECT_EQ(merged[0].models[u].theta, reference.models[u].theta) << w_scale;
        EXPECT_TRUE(merged[0].models[u].m == reference.models[u].m) << w_scale;
        EXPECT_TRUE(merged[0].models[u].P == reference.models[u].P) << w_scale;
      }
    }
  }
}

// Likewise a model's moments depend only on the ratios of its members' w theta: a theta that
// underflowed to a subnormal (IMF's exp) must still give that model a positive-definite
// covariance, and thetas scaled by a power of two the same moments bit for bit.
TEST(Reduction, PerModelMomentsSurviveSubnormalModelProbabilities) {
  StateCovariance<4> P;
  P << 1.41, 1.05, 0.49, 0.21, 1.05, 1.30, 0.19, 0.12, 0.49, 0.19, 3.46, 1.76, 0.21, 0.12, 1.76, 1.47;
  const auto members = [&](double theta_scale) {
    C4 a = make(4.9e-4, StateVector<4>(620.1, 1.0, 300.0, -1.0), 1.0, 1);
    C4 b = make(3.3e-4, StateVector<4>(620.2, 1.1, 300.1, -1.0), 1.0, 2);
    a.P = b.P = P;
    a.models = {{1.0, a.m, 0.03 * P}, {0.75 * theta_scale, a.m, 0.03 * P}};
    b.models = {{1.0, b.m, 0.05 * P}, {0.25 * theta_scale, b.m, 0.02 * P}};
    return std::vector<C4>{a, b};
  };
  const C4 reference = merge_brute_force(members(1.0), 4.0).at(0);
  for (const double theta_scale : {std::ldexp(1.0, -1060), std::ldexp(1.0, -1030)}) {
    for (const auto& merged :
         {merge_brute_force(members(theta_scale), 4.0), merge_bucketed(members(theta_scale), 4.0, 0, 2)}) {
      ASSERT_EQ(merged.size(), 1u);
      const auto& mu = merged[0].models[1];
      EXPECT_GT(mu.theta, 0.0);
      EXPECT_TRUE(mu.m == reference.models[1].m) << theta_scale << ": " << mu.m.transpose();
      EXPECT_TRUE(mu.P == reference.models[1].P) << theta_scale << ":\n" << mu.P;
      EXPECT_TRUE(Eigen::LLT<StateCovariance<4>>(mu.P).info() == Eigen::Success);
      EXPECT_TRUE(merged[0].models[0].P == reference.models[0].P);
    }
  }
  // One member's theta subnormal, the other's zero: the model's covariance is that member's.
  auto lone = members(1.0);
  lone[0].models[1].theta = 1.31e-319;
  lone[1].models[1].theta = 0.0;
  const auto merged = merge_brute_force(lone, 4.0).at(0);
  EXPECT_TRUE(merged.models[1].P.isApprox(lone[0].models[1].P, 1e-12)) << merged.models[1].P;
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
