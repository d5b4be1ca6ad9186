#pragma once
// Gaussian densities evaluated through a Cholesky factor, in the log domain so that very
// peaked covariances (1e-10) or far points (1e9 away) never underflow to 0/0.
#include <numbers>

#include "imfphd/core/types.hpp"

namespace imfphd {

// log N(x; mean, cov). Throws InvalidArgument when cov is not positive definite or the sizes of
// x, mean and cov do not match.
double log_gaussian_pdf(const Vector& x, const Vector& mean, const Matrix& cov);

// True when M is square, finite, symmetric to a relative tolerance, and has a Cholesky factor.
bool is_symmetric_positive_definite(const Matrix& M, double relative_tolerance = 1e-9);

// True if every coefficient of M is finite. x * 0 is 0 for a finite x and NaN for an infinite or
// NaN one, so the products sum to 0 exactly when all are finite: one vectorised pass, where
// Eigen's allFinite branches on every coefficient.
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& M) {
  return (M.array() * 0.0).sum() == 0.0;
}

// Forces exact symmetry, (M + M') / 2; keeps round-off from accumulating over many scans. The
// diagonal is left as it is (it is its own mean), so a variance near the largest double does not
// overflow in the sum.
template <class Derived>
void symmetrize(Eigen::MatrixBase<Derived>& M) {
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = i + 1; j < M.cols(); ++j) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
}

// Inverse of the chi-square CDF with `dof` degrees of freedom: the gate threshold for P_G.
double chi2_inverse_cdf(double probability, int dof);

// log(sum exp(v)) without overflow or underflow; -inf for an empty or all -inf input.
double log_sum_exp(const double* values, std::size_t count);

inline constexpr double kLogTwoPi = 1.8378770664093454835606594728112;

}  // namespace imfphd
