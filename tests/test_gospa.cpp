#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/metrics/gospa.hpp"

namespace imfphd {
namespace {

Matrix random_points(std::mt19937& rng, int dim, int count, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  Matrix P(dim, count);
  for (int j = 0; j < count; ++j)
    for (int r = 0; r < dim; ++r) P(r, j) = u(rng);
  return P;
}

// The definition: every partial assignment gamma of pairs with d < c, each point at most once,
// costing sum d^p + c^p / 2 (n + m - 2 |gamma|). Enumerated row by row.
double brute_force_gospa_p(const Matrix& X, const Matrix& Y, double c, double p, int i,
                           std::vector<bool>& used) {
  const int n = static_cast<int>(X.cols());
  const int m = static_cast<int>(Y.cols());
  if (i == n) {
    const auto free_y = std::count(used.begin(), used.end(), false);
    return 0.5 * std::pow(c, p) * static_cast<double>(free_y);
  }
  // Row i unassigned: a missed target.
  double best = 0.5 * std::pow(c, p) + brute_force_gospa_p(X, Y, c, p, i + 1, used);
  for (int j = 0; j < m; ++j) {
    const double d = (X.col(i) - Y.col(j)).norm();
    if (used[static_cast<std::size_t>(j)] || !(d < c)) continue;
    used[static_cast<std::size_t>(j)] = true;
    best = std::min(best, std::pow(d, p) + brute_force_gospa_p(X, Y, c, p, i + 1, used));
    used[static_cast<std::size_t>(j)] = false;
  }
  return best;
}

double brute_force_gospa(const Matrix& X, const Matrix& Y, double c, double p) {
  std::vector<bool> used(static_cast<std::size_t>(Y.cols()), false);
  return std::pow(brute_force_gospa_p(X, Y, c, p, 0, used), 1.0 / p);
}

TEST(Gospa, ZeroForEqualSetsAndForTwoEmptySets) {
  std::mt19937 rng(11);
  const Matrix X = random_points(rng, 2, 5, 100.0);
  const GospaResult r = gospa(X, X, 20.0, 2.0);
  EXPECT_NEAR(r.distance, 0.0, 1e-12);
  EXPECT_EQ(r.assigned_count, 5);
  EXPECT_EQ(r.missed_count, 0);
  EXPECT_EQ(r.false_count, 0);
  const GospaResult e = gospa(Matrix(2, 0), Matrix(2, 0), 20.0, 2.0);
  EXPECT_EQ(e.distance, 0.0);
  EXPECT_EQ(e.assigned_count + e.missed_count + e.false_count, 0);
}

TEST(Gospa, OneEmptySetCountsEveryPointAsMissedOrFalse) {
  std::mt19937 rng(12);
  const Matrix X = random_points(rng, 2, 3, 100.0);
  const GospaResult missed = gospa(X, Matrix(2, 0), 10.0, 2.0);
  EXPECT_EQ(missed.missed_count, 3);
  EXPECT_EQ(missed.false_count, 0);
  EXPECT_DOUBLE_EQ(missed.missed, 150.0);
  EXPECT_DOUBLE_EQ(missed.distance, std::sqrt(150.0));
  const GospaResult false_only = gospa(Matrix(), X, 10.0, 2.0);
  EXPECT_EQ(false_only.missed_count, 0);
  EXPECT_EQ(false_only.false_count, 3);
  EXPECT_DOUBLE_EQ(false_only.false_targets, 150.0);
}

TEST(Gospa, KnownValueSplitsIntoParts) {
  Matrix X(2, 2), Y(2, 1);
  X << 0, 50, 0, 0;
  Y << 1, 0;
  const GospaResult r = gospa(X, Y, 10.0, 2.0);
  EXPECT_DOUBLE_EQ(r.localisation, 1.0);
  EXPECT_DOUBLE_EQ(r.missed, 50.0);
  EXPECT_DOUBLE_EQ(r.false_targets, 0.0);
  EXPECT_EQ(r.missed_count, 1);
  EXPECT_EQ(r.false_count, 0);
  EXPECT_DOUBLE_EQ(r.distance, std::sqrt(51.0));
}

TEST(Gospa, PartsAddUp) {
  std::mt19937 rng(13);
  for (double p : {1.0, 2.0, 3.0}) {
    for (int t = 0; t < 40; ++t) {
      const int n = t % 7;
      const int m = (t * 3) % 8;
      const Matrix X = random_points(rng, 2, n, 25.0);
      const Matrix Y = random_points(rng, 2, m, 25.0);
      const GospaResult r = gospa(X, Y, 20.0, p);
      EXPECT_NEAR(std::pow(r.distance, p), r.localisation + r.missed + r.false_targets,
                  1e-9 * std::pow(20.0, p) * (n + m + 1));
      EXPECT_EQ(r.assigned_count + r.missed_count, n);
      EXPECT_EQ(r.assigned_count + r.false_count, m);
      EXPECT_DOUBLE_EQ(r.missed, 0.5 * std::pow(20.0, p) * r.missed_count);
      EXPECT_DOUBLE_EQ(r.false_targets, 0.5 * std::pow(20.0, p) * r.false_count);
      EXPECT_LT(r.localisation, std::pow(20.0, p) * r.assigned_count + 1e-9);
    }
  }
}

TEST(Gospa, EqualsBruteForceOverPartialAssignments) {
  std::mt19937 rng(14);
  for (double p : {1.0, 2.0}) {
    for (int n = 0; n <= 5; ++n) {
      for (int m = 0; m <= 5; ++m) {
        for (int t = 0; t < 4; ++t) {
          const Matrix X = random_points(rng, 2, n, 20.0);
          const Matrix Y = random_points(rng, 2, m, 20.0);
          EXPECT_NEAR(gospa(X, Y, 15.0, p).distance, brute_force_gospa(X, Y, 15.0, p), 1e-9)
              << "n=" << n << " m=" << m << " p=" << p;
        }
      }
    }
  }
}

TEST(Gospa, AllPointsFarApartCountAsMissedAndFalse) {
  for (double p : {1.0, 2.0}) {
    for (int n = 0; n <= 4; ++n) {
      for (int m = 0; m <= 4; ++m) {
        Matrix X = Matrix::Zero(2, n), Y = Matrix::Zero(2, m);
        for (int i = 0; i < n; ++i) X(0, i) = 100.0 * i;
        for (int j = 0; j < m; ++j) Y(1, j) = 1000.0 + 100.0 * j;
        const double c = 20.0;
        const GospaResult r = gospa(X, Y, c, p);
        EXPECT_NEAR(r.distance, std::pow(0.5 * std::pow(c, p) * (n + m), 1.0 / p), 1e-9);
        EXPECT_EQ(r.missed_count, n);
        EXPECT_EQ(r.false_count, m);
        EXPECT_EQ(r.localisation, 0.0);
      }
    }
  }
}

TEST(Gospa, PairAtExactlyTheCutoffIsUnassigned) {
  Matrix X(1, 1), Y(1, 1);
  X << 0.0;
  Y << 10.0;
  const GospaResult r = gospa(X, Y, 10.0, 1.0);
  EXPECT_EQ(r.assigned_count, 0);
  EXPECT_EQ(r.missed_count, 1);
  EXPECT_EQ(r.false_count, 1);
  EXPECT_DOUBLE_EQ(r.distance, 10.0);
}

TEST(Gospa, SwappingTheSetsSwapsMissedAndFalse) {
  std::mt19937 rng(15);
  for (int t = 0; t < 20; ++t) {
    const Matrix X = random_points(rng, 2, t % 5, 30.0);
    const Matrix Y = random_points(rng, 2, (t / 5) % 5, 30.0);
    const GospaResult a = gospa(X, Y, 20.0, 1.0);
    const GospaResult b = gospa(Y, X, 20.0, 1.0);
    EXPECT_NEAR(a.distance, b.distance, 1e-10);
    EXPECT_EQ(a.missed_count, b.false_count);
    EXPECT_EQ(a.false_count, b.missed_count);
  }
}

TEST(Gospa, SatisfiesTriangleInequality) {
  std::mt19937 rng(16);
  for (double p : {1.0, 2.0}) {
    for (int t = 0; t < 100; ++t) {
      const Matrix X = random_points(rng, 2, t % 6, 25.0);
      const Matrix Y = random_points(rng, 2, (t / 6) % 6, 25.0);
      const Matrix Z = random_points(rng, 2, (t * 7) % 6, 25.0);
      EXPECT_LE(gospa(X, Z, 20.0, p).distance,
                gospa(X, Y, 20.0, p).distance + gospa(Y, Z, 20.0, p).distance + 1e-9);
    }
  }
}

TEST(Gospa, RejectsInvalidArguments) {
  const Matrix X = Matrix::Zero(2, 2);
  EXPECT_THROW(gospa(X, X, 0.0, 1.0), InvalidArgument);
  EXPECT_THROW(gospa(X, X, 10.0, 0.9), InvalidArgument);
  EXPECT_THROW(gospa(X, Matrix::Zero(3, 2), 10.0, 1.0), InvalidArgument);
}

// The parts are p-th powers, so they exist only while c^p does: 20^236 is about 1e307, 20^237
// beyond double. Up to there the distance matches the definition, computed in units of c.
// Regression: the costs (d / c)^p underflowed, so at p = 1000 a pair 0.5 apart gave a distance of 0;
// and among pairings whose costs all underflow the assignment picked by ties, not by distance.
TEST(Gospa, OrdersWhoseCostsUnderflowKeepTheirDistanceAndPairing) {
  Matrix origin(2, 1), half(2, 1);
  origin << 0, 0;
  half << 0.5, 0;
  const GospaResult r = gospa(origin, half, 1.5, 1000.0);
  EXPECT_NEAR(r.distance / 0.5, 1.0, 1e-12);
  EXPECT_NEAR(r.localisation / std::pow(0.5, 1000.0), 1.0, 1e-9);  // 9.3e-302, still a double
  EXPECT_EQ(r.assigned_count, 1);
  EXPECT_EQ(r.missed, 0.0);
  Matrix X(2, 2), Y(2, 3);
  X << 0, 0.01, 0, 0;
  Y << 0.012, 0.001, 40, 0, 0, 0;  // the first pairing by index is the worse one; 40 is cut off
  const GospaResult t = gospa(X, Y, 1.5, 1000.0);
  EXPECT_EQ(t.assigned_count, 2);
  EXPECT_EQ(t.false_count, 1);
  // GOSPA^p = 0.002^p + 0.001^p + c^p / 2: the cut-off term is all of it to 1e-1900.
  EXPECT_NEAR(t.distance, 1.5 * std::pow(0.5, 1.0 / 1000.0), 1e-12);
  EXPECT_EQ(t.localisation, 0.0);  // 0.002^1000 is below the smallest double
  Matrix Y2 = Y.leftCols(2);
  const GospaResult u = gospa(X, Y2, 1.5, 1000.0);
  EXPECT_NEAR(u.distance / (0.002 * std::pow(1.0 + std::pow(0.5, 1000.0), 1.0 / 1000.0)), 1.0, 1e-12);
}

// Regression: beside a pair at d >= c (cost 1 in units of c^p) the costs of the pairs inside c fell
// below the first solve's precision, so it paired 3 with 1 (localisation 2^20) as readily as 0 with
// 1 (1), by the order of the columns.
TEST(Gospa, PairsInsideTheCutOffArePairedBesideACutOffPair) {
  Matrix X(2, 2), Y(2, 2), Y_swapped(2, 2);
  X << 3, 0, 0, 0;
  Y << 1, 100, 0, 0;
  Y_swapped << 100, 1, 0, 0;
  for (const Matrix& y : {Y, Y_swapped}) {
    const GospaResult r = gospa(X, y, 20.0, 20.0);
    EXPECT_NEAR(r.localisation, 1.0, 1e-12);  // 1^20, against 2^20 for the other pair
    EXPECT_EQ(r.assigned_count, 1);
    EXPECT_EQ(r.missed, 0.5 * std::pow(20.0, 20.0));
    EXPECT_EQ(r.false_targets, 0.5 * std::pow(20.0, 20.0));
  }
  // The pair inside c alone is 1e-400 in units of c^p, 1e-300 times c^p = 1e100: a double, where
  // the sum beside the cut-off pair's 1 was 0.
  Matrix A(2, 2), B(2, 2);
  A << 0, 5, 0, 0;
  B << 1e-3, 100, 0, 0;
  const GospaResult u = gospa(A, B, 10.0, 100.0);
  EXPECT_NEAR(u.localisation / 1e-300, 1.0, 1e-9);
  EXPECT_EQ(u.assigned_count, 1);
}

// Given the number of pairs inside c the optimum keeps, its localisation part is the least sum
// of d^p over that many pairs inside c: at p = 20 the cut-off pairs no longer hide it.
double least_localisation(const Matrix& X, const Matrix& Y, double c, double p, int i, int pairs,
                          std::vector<bool>& used) {
  const int n = static_cast<int>(X.cols());
  if (pairs == 0) return 0.0;
  if (i == n) return std::numeric_limits<double>::infinity();
  double best = least_localisation(X, Y, c, p, i + 1, pairs, used);
  for (int j = 0; j < static_cast<int>(Y.cols()); ++j) {
    const double d = (X.col(i) - Y.col(j)).norm();
    if (used[static_cast<std::size_t>(j)] || !(d < c)) continue;
    used[static_cast<std::size_t>(j)] = true;
    best = std::min(best, std::pow(d, p) + least_localisation(X, Y, c, p, i + 1, pairs - 1, used));
    used[static_cast<std::size_t>(j)] = false;
  }
  return best;
}

TEST(Gospa, LocalisationIsTheLeastOverPairsInsideTheCutOffAtHighOrder) {
  // Scans as a tracker gives them: about half the estimates near a target, the rest anywhere.
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> size(0, 6);
  std::normal_distribution<double> near(0.0, 3.0);
  for (int t = 0; t < 5000; ++t) {
    const Matrix X = random_points(rng, 2, size(rng), 100.0);
    Matrix Y = random_points(rng, 2, size(rng), 100.0);
    for (Eigen::Index j = 0; j < Y.cols(); ++j)
      if (X.cols() > 0 && rng() % 2 == 0) {
        const auto i = static_cast<Eigen::Index>(rng() % static_cast<unsigned>(X.cols()));
        Y(0, j) = X(0, i) + near(rng);
        Y(1, j) = X(1, i) + near(rng);
      }
    const GospaResult r = gospa(X, Y, 20.0, 20.0);
    std::vector<bool> used(static_cast<std::size_t>(Y.cols()), false);
    const double least = least_localisation(X, Y, 20.0, 20.0, 0, r.assigned_count, used);
    ASSERT_NEAR(r.localisation, least, 1e-9 * least) << "scan " << t;
  }
}

// A scan of thousands of estimates beside a missed target, in both orientations: the refinement
// of the pairs inside c (which a pair at d >= c sets off) is solved on the smaller side, and still
// gives the least localisation. (Its square form had taken 5 s for 2,000 estimates, 99 s for 4,000.)
TEST(Gospa, ManyEstimatesBesideAMissedTargetPairTheNearestInsideTheCutOff) {
  std::mt19937 rng(3);
  Matrix X(2, 3);
  X << 20, 5000, -7000, 20, 5000, 300;
  Matrix Y = random_points(rng, 2, 3000, 100.0);
  Y.array() += 100.0;  // over [0, 200]^2, around the first target only
  const double c = 20.0, p = 20.0;
  double nearest = std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < Y.cols(); ++j) nearest = std::min(nearest, (Y.col(j) - X.col(0)).norm());
  ASSERT_LT(nearest, c);
  for (bool swapped : {false, true}) {
    const GospaResult r = swapped ? gospa(Y, X, c, p) : gospa(X, Y, c, p);
    EXPECT_EQ(r.assigned_count, 1);
    EXPECT_NEAR(r.localisation, std::pow(nearest, p), 1e-9 * std::pow(nearest, p));
    EXPECT_EQ(swapped ? r.false_count : r.missed_count, 2);
    EXPECT_EQ(swapped ? r.missed_count : r.false_count, 2999);
  }
}

TEST(Gospa, LargeOrdersWorkUpToWhereThePartsOverflow) {
  Matrix X(2, 2), Y(2, 1);
  X << 0, 100, 0, 0;
  Y << 10, 0;
  for (const double p : {1.0, 2.0, 50.0, 236.0}) {
    const GospaResult r = gospa(X, Y, 20.0, p);
    // One pair 10 apart and one missed target: (10^p + 20^p / 2)^(1/p).
    const double expected = 20.0 * std::pow(std::pow(0.5, p) + 0.5, 1.0 / p);
    EXPECT_NEAR(r.distance, expected, 1e-9 * expected) << "p=" << p;
    EXPECT_NEAR(r.distance, brute_force_gospa(X, Y, 20.0, p), 1e-9 * expected) << "p=" << p;
    EXPECT_TRUE(std::isfinite(r.localisation + r.missed + r.false_targets)) << "p=" << p;
    EXPECT_EQ(r.missed_count, 1);
  }
  try {
    gospa(X, Y, 20.0, 237.0);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("c^p"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace imfphd
