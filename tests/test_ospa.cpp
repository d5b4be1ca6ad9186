#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <utility>

#include "imfphd/core/error.hpp"
#include "imfphd/metrics/gospa.hpp"
#include "imfphd/metrics/ospa.hpp"

namespace imfphd {
namespace {

Matrix random_points(std::mt19937& rng, int dim, int count, double half_width) {
  std::uniform_real_distribution<double> u(-half_width, half_width);
  Matrix P(dim, count);
  for (int j = 0; j < count; ++j)
    for (int r = 0; r < dim; ++r) P(r, j) = u(rng);
  return P;
}

Matrix permute_columns(const Matrix& P, std::mt19937& rng) {
  std::vector<int> order(static_cast<std::size_t>(P.cols()));
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  Matrix Q(P.rows(), P.cols());
  for (int j = 0; j < P.cols(); ++j) Q.col(j) = P.col(order[static_cast<std::size_t>(j)]);
  return Q;
}

// The definition, evaluated over every injective map of the smaller set into the larger one.
double brute_force_ospa(const Matrix& X, const Matrix& Y, double c, double p) {
  const Matrix& A = X.cols() <= Y.cols() ? X : Y;
  const Matrix& B = X.cols() <= Y.cols() ? Y : X;
  const int n = static_cast<int>(A.cols());
  const int m = static_cast<int>(B.cols());
  if (m == 0) return 0.0;
  std::vector<int> pi(static_cast<std::size_t>(m));
  std::iota(pi.begin(), pi.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const double d = std::sqrt((A.col(i) - B.col(pi[static_cast<std::size_t>(i)])).squaredNorm());
      sum += std::pow(std::min(d, c), p);
    }
    best = std::min(best, sum);
  } while (std::next_permutation(pi.begin(), pi.end()));
  return std::pow((best + std::pow(c, p) * (m - n)) / m, 1.0 / p);
}

TEST(Ospa, ZeroForEqualSets) {
  std::mt19937 rng(1);
  for (int n = 1; n <= 6; ++n) {
    const Matrix X = random_points(rng, 2, n, 100.0);
    const OspaResult r = ospa(X, permute_columns(X, rng), 20.0, 1.0);
    EXPECT_NEAR(r.distance, 0.0, 1e-12);
    EXPECT_NEAR(r.localisation, 0.0, 1e-12);
    EXPECT_EQ(r.cardinality, 0.0);
  }
}

TEST(Ospa, BothEmptyIsZero) {
  const OspaResult r = ospa(Matrix(2, 0), Matrix(2, 0), 20.0, 2.0);
  EXPECT_EQ(r.distance, 0.0);
  EXPECT_EQ(r.localisation, 0.0);
  EXPECT_EQ(r.cardinality, 0.0);
  EXPECT_EQ(ospa(Matrix(), Matrix(), 5.0, 1.0).distance, 0.0);
}

TEST(Ospa, EqualsCutoffWhenOneSetIsEmpty) {
  std::mt19937 rng(2);
  for (double p : {1.0, 2.0, 3.5}) {
    const Matrix X = random_points(rng, 2, 4, 100.0);
    for (const OspaResult& r : {ospa(X, Matrix(2, 0), 20.0, p), ospa(Matrix(), X, 20.0, p)}) {
      EXPECT_NEAR(r.distance, 20.0, 1e-12);
      EXPECT_NEAR(r.cardinality, 20.0, 1e-12);
      EXPECT_EQ(r.localisation, 0.0);
    }
  }
}

TEST(Ospa, KnownValueWithOneMissedPoint) {
  Matrix X(2, 1), Y(2, 2);
  X << 0, 0;
  Y << 3, 100, 4, 0;
  const OspaResult r = ospa(X, Y, 10.0, 1.0);  // (5 + 10) / 2
  EXPECT_DOUBLE_EQ(r.distance, 7.5);
  EXPECT_DOUBLE_EQ(r.localisation, 2.5);
  EXPECT_DOUBLE_EQ(r.cardinality, 5.0);
  const OspaResult r2 = ospa(X, Y, 10.0, 2.0);  // sqrt((25 + 100) / 2)
  EXPECT_DOUBLE_EQ(r2.distance, std::sqrt(62.5));
  EXPECT_DOUBLE_EQ(r2.localisation, std::sqrt(12.5));
  EXPECT_DOUBLE_EQ(r2.cardinality, std::sqrt(50.0));
}

TEST(Ospa, InvariantUnderPermutationOfEitherSet) {
  std::mt19937 rng(3);
  for (int t = 0; t < 30; ++t) {
    const Matrix X = random_points(rng, 2, 1 + t % 7, 40.0);
    const Matrix Y = random_points(rng, 2, 1 + (t / 3) % 7, 40.0);
    const OspaResult r = ospa(X, Y, 20.0, 2.0);
    const OspaResult rx = ospa(permute_columns(X, rng), Y, 20.0, 2.0);
    const OspaResult ry = ospa(X, permute_columns(Y, rng), 20.0, 2.0);
    EXPECT_NEAR(rx.distance, r.distance, 1e-10);
    EXPECT_NEAR(ry.distance, r.distance, 1e-10);
    EXPECT_NEAR(rx.localisation, r.localisation, 1e-10);
    EXPECT_NEAR(ry.cardinality, r.cardinality, 1e-10);
  }
}

TEST(Ospa, IsSymmetric) {
  std::mt19937 rng(4);
  for (int t = 0; t < 30; ++t) {
    const Matrix X = random_points(rng, 2, t % 6, 40.0);
    const Matrix Y = random_points(rng, 2, (t / 2) % 6, 40.0);
    EXPECT_NEAR(ospa(X, Y, 15.0, 1.0).distance, ospa(Y, X, 15.0, 1.0).distance, 1e-10);
  }
}

TEST(Ospa, EqualsBruteForceMinimumOverPermutations) {
  std::mt19937 rng(5);
  for (double p : {1.0, 2.0}) {
    for (int n = 0; n <= 7; ++n) {
      for (int m = 0; m <= 7; ++m) {
        const int trials = (n == 7 || m == 7) ? 2 : 4;
        for (int t = 0; t < trials; ++t) {
          // Width about twice the cut-off so that some pairs are cut and some are not.
          const Matrix X = random_points(rng, 2, n, 20.0);
          const Matrix Y = random_points(rng, 2, m, 20.0);
          EXPECT_NEAR(ospa(X, Y, 15.0, p).distance, brute_force_ospa(X, Y, 15.0, p), 1e-9)
              << "n=" << n << " m=" << m << " p=" << p;
        }
      }
    }
  }
}

TEST(Ospa, PartsCompose) {
  std::mt19937 rng(6);
  for (double p : {1.0, 2.0, 3.0}) {
    for (int t = 0; t < 30; ++t) {
      const Matrix X = random_points(rng, 2, t % 7, 30.0);
      const Matrix Y = random_points(rng, 2, (t * 5) % 8, 30.0);
      const OspaResult r = ospa(X, Y, 20.0, p);
      EXPECT_NEAR(std::pow(r.distance, p), std::pow(r.localisation, p) + std::pow(r.cardinality, p),
                  1e-9 * std::pow(20.0, p));
      EXPECT_LE(r.distance, 20.0 + 1e-12);
    }
  }
}

TEST(Ospa, SatisfiesTriangleInequality) {
  std::mt19937 rng(7);
  for (double p : {1.0, 2.0, 3.0}) {
    for (int t = 0; t < 100; ++t) {
      const Matrix X = random_points(rng, 2, t % 6, 25.0);
      const Matrix Y = random_points(rng, 2, (t / 6) % 6, 25.0);
      const Matrix Z = random_points(rng, 2, (t * 7) % 6, 25.0);
      const double xz = ospa(X, Z, 20.0, p).distance;
      const double xy = ospa(X, Y, 20.0, p).distance;
      const double yz = ospa(Y, Z, 20.0, p).distance;
      EXPECT_LE(xz, xy + yz + 1e-9) << "p=" << p << " t=" << t;
    }
  }
}

TEST(Ospa, CutoffCapsEachPairDistance) {
  Matrix X(2, 2), Y(2, 2);
  X << 0, 1000, 0, 0;
  Y << 1, 1000, 0, 1e6;  // second pair is 1e6 away: counts as c
  const OspaResult r = ospa(X, Y, 10.0, 1.0);
  EXPECT_DOUBLE_EQ(r.distance, (1.0 + 10.0) / 2.0);
  EXPECT_EQ(r.cardinality, 0.0);
}

// c^p overflows double for c = 20 and p >= 237, but OSPA is computed in units of c and stays finite
// for any p. One pair 10 apart: 10; one more estimate: c ((1/2)^p + 1) / 2)^(1/p). (Beyond p = 1074,
// (1/2)^p underflows to 0, and the pair counts as 0: see ospa.hpp.)
TEST(Ospa, OrdersWhosePowerOfTheCutOffOverflowsStayFinite) {
  Matrix X(2, 1), Y(2, 2);
  X << 0, 0;
  Y << 10, 500, 0, 0;
  for (const double p : {1.0, 236.0, 237.0, 500.0, 1000.0}) {
    const OspaResult one = ospa(X, Y.leftCols(1), 20.0, p);
    EXPECT_NEAR(one.distance, 10.0, 1e-9) << "p=" << p;
    EXPECT_NEAR(one.localisation, 10.0, 1e-9) << "p=" << p;
    const OspaResult two = ospa(X, Y, 20.0, p);
    const double expected = 20.0 * std::pow((std::pow(0.5, p) + 1.0) / 2.0, 1.0 / p);
    EXPECT_NEAR(two.distance, expected, 1e-9) << "p=" << p;
    EXPECT_NEAR(two.cardinality, 20.0 * std::pow(0.5, 1.0 / p), 1e-9) << "p=" << p;
  }
}

// Regression: the distance was the root of a sum of squares, which overflowed for points 1e160
// apart (so a pair well inside c = 1e200 counted as cut off) and underflowed for points 1e-160 apart.
TEST(Ospa, DistancesOfPointsFarApartOrVeryCloseNeitherOverflowNorUnderflow) {
  Matrix origin(2, 1), far(2, 1), near(2, 1);
  origin << 0, 0;
  far << 1e160, 0;
  near << 3e-160, 4e-160;
  EXPECT_NEAR(pairwise_distances(origin, far)(0, 0) / 1e160, 1.0, 1e-15);
  EXPECT_NEAR(pairwise_distances(origin, near)(0, 0) / 5e-160, 1.0, 1e-15);
  const OspaResult r = ospa(origin, far, 1e200, 1.0);
  EXPECT_NEAR(r.distance / 1e160, 1.0, 1e-12);
  EXPECT_NEAR(r.localisation / 1e160, 1.0, 1e-12);
  EXPECT_EQ(r.cardinality, 0.0);
}

// Regression: costs (d / c)^p that underflow counted as 0, so at p = 1000 a pair 0.5 apart scored
// 0 (c = 1.5) and at p = 200 a subnormal cost lost six digits (c = 20); and among pairings whose
// costs all underflow the assignment picked by ties, not by distance.
TEST(Ospa, OrdersWhoseCostsUnderflowKeepTheirDistancesAndPairing) {
  Matrix origin(2, 1), half(2, 1);
  origin << 0, 0;
  half << 0.5, 0;
  for (const auto& [c, p] : {std::pair{1.5, 1000.0}, std::pair{20.0, 200.0}, std::pair{1e6, 100.0}}) {
    const OspaResult r = ospa(origin, half, c, p);
    EXPECT_NEAR(r.distance / 0.5, 1.0, 1e-12) << "c=" << c << " p=" << p;
    EXPECT_NEAR(r.localisation / 0.5, 1.0, 1e-12) << "c=" << c << " p=" << p;
    EXPECT_EQ(r.cardinality, 0.0);
  }
  // Every cost below 1e-1900; listed so that the first pairing by index is the worse one.
  Matrix X(2, 2), Y(2, 2);
  X << 0, 0.01, 0, 0;
  Y << 0.012, 0.001, 0, 0;
  const OspaResult r = ospa(X, Y, 1.5, 1000.0);
  // Pairs 0.001 and 0.002 apart, not 0.012 and 0.009: (0.002^p + 0.001^p) / 2 to the 1/p.
  const double expected = 0.002 * std::pow(0.5 * (1.0 + std::pow(0.5, 1000.0)), 1.0 / 1000.0);
  EXPECT_NEAR(r.localisation / expected, 1.0, 1e-12);
  EXPECT_NEAR(r.distance / expected, 1.0, 1e-12);
  // With one point more on one side the cardinality part joins: ((2 (loc^p / c^p) + 1) / 3)^(1/p) c.
  Matrix Y3(2, 3);
  Y3 << 0.012, 0.001, 40, 0, 0, 0;
  const OspaResult r3 = ospa(X, Y3, 1.5, 1000.0);
  EXPECT_NEAR(r3.cardinality, 1.5 * std::pow(1.0 / 3.0, 1.0 / 1000.0), 1e-12);
  EXPECT_NEAR(r3.distance, r3.cardinality, 1e-12);  // the localisation part is 1e-1900 of it
  EXPECT_NEAR(r3.localisation / (expected * std::pow(2.0 / 3.0, 1.0 / 1000.0)), 1.0, 1e-12);
}

// Regression: with every cost below the normal doubles the pairing was rescaled until its pairs
// were coincident, and then by -inf (NaN costs: "every cost must be finite"); and a quotient d / c
// that underflowed made a pair 1e-200 apart (c = 1e200) coincident, or its root underflowed.
TEST(Ospa, PairsFarInsideTheCutOffNeitherThrowNorVanish) {
  Matrix origin(2, 1), Y(2, 2), Y_swapped(2, 2);
  origin << 0, 0;
  Y << 0.01, 0, 0, 0;
  Y_swapped << 0, 0.01, 0, 0;
  for (const Matrix& y : {Y, Y_swapped}) {
    const OspaResult r = ospa(origin, y, 20.0, 100.0);
    EXPECT_NEAR(r.distance, 20.0 * std::pow(0.5, 0.01), 1e-12);
    EXPECT_EQ(r.localisation, 0.0);
    const GospaResult g = gospa(origin, y, 20.0, 100.0);
    EXPECT_NEAR(g.distance, 20.0 * std::pow(0.5, 0.01), 1e-12);
    EXPECT_EQ(g.assigned_count, 1);
    EXPECT_EQ(g.localisation, 0.0);
  }
  Matrix x(1, 1), y(1, 1);
  x << 0;
  for (const auto& [d, c] : {std::pair{1e-200, 1e200}, std::pair{1e-150, 1e300}, std::pair{1e-24, 1e300}}) {
    y << d;
    EXPECT_NEAR(ospa(x, y, c, 1.0).distance / d, 1.0, 1e-12) << d;
    EXPECT_NEAR(gospa(x, y, c, 1.0).distance / d, 1.0, 1e-12) << d;
  }
}

// Regression: beyond 1e160 and below 1e-160 the distance came from a rescaled norm one ulp short,
// so in two dimensions a pair exactly c apart counted as inside c.
TEST(Ospa, AnAxisDifferenceIsItsDistanceAtAnyMagnitude) {
  Matrix X(2, 1), Y(2, 1);
  X << 1.25e-300, 0;
  Y << 2.25e-300, 0;
  EXPECT_EQ(pairwise_distances(X, Y)(0, 0), Y(0, 0) - X(0, 0));
  EXPECT_EQ(gospa(X, Y, 1e-300, 1.0).assigned_count, 0);
  X << 1e200, 0;
  Y << -2e200, 0;
  EXPECT_EQ(pairwise_distances(X, Y)(0, 0), 3e200);
}

TEST(Ospa, RejectsInvalidArguments) {
  const Matrix X = Matrix::Zero(2, 2);
  EXPECT_THROW(ospa(X, X, 0.0, 1.0), InvalidArgument);
  EXPECT_THROW(ospa(X, X, -1.0, 1.0), InvalidArgument);
  EXPECT_THROW(ospa(X, X, 10.0, 0.5), InvalidArgument);
  EXPECT_THROW(ospa(X, X, std::numeric_limits<double>::quiet_NaN(), 1.0), InvalidArgument);
  EXPECT_THROW(ospa(X, Matrix::Zero(3, 1), 10.0, 1.0), InvalidArgument);
  Matrix bad = X;
  bad(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(ospa(bad, X, 10.0, 1.0), InvalidArgument);
}

}  // namespace
}  // namespace imfphd
