#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>
#include <set>

#include "imfphd/core/error.hpp"
#include "imfphd/metrics/assignment.hpp"

namespace imfphd {
namespace {

// Minimum over every injective map of the smaller side into the larger one.
double brute_force_cost(const Matrix& cost) {
  const bool transpose = cost.rows() > cost.cols();
  const Matrix a = transpose ? Matrix(cost.transpose()) : cost;
  const int n = static_cast<int>(a.rows());
  const int m = static_cast<int>(a.cols());
  if (n == 0) return 0.0;
  std::vector<int> cols(static_cast<std::size_t>(m));
  std::iota(cols.begin(), cols.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += a(i, cols[static_cast<std::size_t>(i)]);
    best = std::min(best, sum);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

// Each row and column used at most once, min(n, m) pairs, both maps agree, cost is the sum.
void expect_valid_matching(const Matrix& cost, const Assignment& a) {
  ASSERT_EQ(a.row_to_col.size(), static_cast<std::size_t>(cost.rows()));
  ASSERT_EQ(a.col_to_row.size(), static_cast<std::size_t>(cost.cols()));
  std::set<int> used_cols;
  double sum = 0.0;
  int pairs = 0;
  for (int i = 0; i < cost.rows(); ++i) {
    const int j = a.row_to_col[static_cast<std::size_t>(i)];
    if (j == kUnassigned) continue;
    ASSERT_GE(j, 0);
    ASSERT_LT(j, cost.cols());
    EXPECT_TRUE(used_cols.insert(j).second) << "column " << j << " used twice";
    EXPECT_EQ(a.col_to_row[static_cast<std::size_t>(j)], i);
    sum += cost(i, j);
    ++pairs;
  }
  const auto assigned_cols =
      std::count_if(a.col_to_row.begin(), a.col_to_row.end(), [](int r) { return r != kUnassigned; });
  EXPECT_EQ(assigned_cols, pairs);
  EXPECT_EQ(pairs, std::min(cost.rows(), cost.cols()));
  EXPECT_DOUBLE_EQ(a.cost, sum);
}

Matrix random_matrix(std::mt19937& rng, int n, int m, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Matrix M(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) M(i, j) = u(rng);
  return M;
}

TEST(Assignment, EqualsBruteForceOnRandomMatricesUpTo7x7) {
  std::mt19937 rng(12345);
  for (int n = 1; n <= 7; ++n) {
    for (int m = 1; m <= 7; ++m) {
      const int trials = (n == 7 || m == 7) ? 3 : 8;
      for (int t = 0; t < trials; ++t) {
        const Matrix cost = random_matrix(rng, n, m, -50.0, 100.0);
        const Assignment a = solve_assignment(cost);
        expect_valid_matching(cost, a);
        EXPECT_NEAR(a.cost, brute_force_cost(cost), 1e-9) << n << "x" << m << " trial " << t;
      }
    }
  }
}

TEST(Assignment, EqualsBruteForceOn5x7And7x5) {
  std::mt19937 rng(777);
  for (int t = 0; t < 20; ++t) {
    const Matrix wide = random_matrix(rng, 5, 7, 0.0, 1.0);
    const Matrix tall = wide.transpose();
    const Assignment aw = solve_assignment(wide);
    const Assignment at = solve_assignment(tall);
    expect_valid_matching(wide, aw);
    expect_valid_matching(tall, at);
    const double expected = brute_force_cost(wide);
    EXPECT_NEAR(aw.cost, expected, 1e-12);
    EXPECT_NEAR(at.cost, expected, 1e-12);
  }
}

TEST(Assignment, EqualsBruteForceWithManyTies) {
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> small(0, 2);
  for (int t = 0; t < 40; ++t) {
    const int n = 1 + t % 7;
    const int m = 1 + (t / 7) % 7;
    Matrix cost(n, m);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < m; ++j) cost(i, j) = small(rng);
    const Assignment a = solve_assignment(cost);
    expect_valid_matching(cost, a);
    EXPECT_EQ(a.cost, brute_force_cost(cost));
  }
}

TEST(Assignment, AllEqualCostsGiveACompleteMatching) {
  const Matrix cost = Matrix::Constant(6, 4, 3.5);
  const Assignment a = solve_assignment(cost);
  expect_valid_matching(cost, a);
  EXPECT_DOUBLE_EQ(a.cost, 4 * 3.5);
}

TEST(Assignment, LargeOffsetsDoNotChangeTheOptimalPairs) {
  // Integers below 2^53 are exact, so the large-offset costs must match brute force exactly.
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> small(0, 1000);
  for (int t = 0; t < 20; ++t) {
    Matrix base(6, 6);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) base(i, j) = small(rng);
    const Matrix big = (base.array() + 1e15).matrix();
    const Assignment a = solve_assignment(big);
    const Assignment b = solve_assignment(base);
    expect_valid_matching(big, a);
    EXPECT_EQ(a.cost, brute_force_cost(big));
    EXPECT_EQ(a.cost - 6e15, b.cost);
  }
  // Huge magnitudes with a huge spread: still finite and optimal.
  Matrix huge(2, 2);
  huge << 1e300, 1e299, 1e299, 1e300;
  const Assignment h = solve_assignment(huge);
  EXPECT_EQ(h.row_to_col, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(h.cost, 2e299);
}

TEST(Assignment, EmptyDimensionsGiveNoPairsAndZeroCost) {
  for (const auto& [n, m] : {std::pair{0, 0}, std::pair{0, 3}, std::pair{4, 0}}) {
    const Assignment a = solve_assignment(Matrix(n, m));
    EXPECT_EQ(a.cost, 0.0);
    EXPECT_EQ(a.row_to_col, std::vector<int>(static_cast<std::size_t>(n), kUnassigned));
    EXPECT_EQ(a.col_to_row, std::vector<int>(static_cast<std::size_t>(m), kUnassigned));
  }
}

TEST(Assignment, KnownThreeByThreeOptimum) {
  Matrix cost(3, 3);
  cost << 4, 1, 3, 2, 0, 5, 3, 2, 2;
  const Assignment a = solve_assignment(cost);
  EXPECT_EQ(a.row_to_col, (std::vector<int>{1, 0, 2}));
  EXPECT_DOUBLE_EQ(a.cost, 5.0);
}

TEST(Assignment, RejectsNonFiniteCosts) {
  Matrix cost = Matrix::Zero(2, 2);
  cost(0, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(solve_assignment(cost), InvalidArgument);
  cost(0, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(solve_assignment(cost), InvalidArgument);
  Matrix spread(1, 2);
  spread << -1.7e308, 1.7e308;  // finite, but the range overflows
  EXPECT_THROW(solve_assignment(spread), InvalidArgument);
}

}  // namespace
}  // namespace imfphd
