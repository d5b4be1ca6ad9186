#include "imfphd/gaussian/gaussian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "imfphd/core/error.hpp"

namespace imfphd {

double log_gaussian_pdf(const Vector& x, const Vector& mean, const Matrix& cov) {
  if (mean.size() != x.size() || cov.rows() != x.size() || cov.cols() != x.size())
    throw InvalidArgument("log_gaussian_pdf: a point of dimension " + std::to_string(x.size()) +
                          ", a mean of " + std::to_string(mean.size()) + " and a " +
                          std::to_string(cov.rows()) + " x " + std::to_string(cov.cols()) +
                          " covariance do not match");
  const Eigen::LLT<Matrix> llt(cov);
  if (llt.info() != Eigen::Success)
    throw InvalidArgument("log_gaussian_pdf: covariance is not positive definite");
  const Vector white = llt.matrixL().solve(x - mean);
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  return -0.5 * (static_cast<double>(x.size()) * kLogTwoPi + log_det + white.squaredNorm());
}

bool is_symmetric_positive_definite(const Matrix& M, double relative_tolerance) {
  if (M.rows() != M.cols() || M.size() == 0 || !M.allFinite()) return false;
  const double scale = std::max(M.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  if ((M - M.transpose()).cwiseAbs().maxCoeff() > relative_tolerance * scale) return false;
  const Eigen::LLT<Matrix> llt(0.5 * (M + M.transpose()));
  return llt.info() == Eigen::Success && (llt.matrixL().toDenseMatrix().diagonal().array() > 0.0).all();
}

namespace {
// Regularised lower incomplete gamma P(a, x) by its series (x < a + 1) or continued fraction.
double regularized_gamma_p(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 1000 && std::abs(term) > 1e-17 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return sum * std::exp(log_prefactor);
  }
  // Lentz's continued fraction for Q(a, x).
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 1000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefactor) * h;
}
}  // namespace

double chi2_inverse_cdf(double probability, int dof) {
  if (!(probability > 0.0 && probability < 1.0))
    throw InvalidArgument("chi2_inverse_cdf: probability must be in (0, 1)");
  if (dof < 1) throw InvalidArgument("chi2_inverse_cdf: degrees of freedom must be >= 1");
  if (dof == 2) return -2.0 * std::log1p(-probability);
  const double a = 0.5 * dof;
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (regularized_gamma_p(a, 0.5 * hi) < probability) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (regularized_gamma_p(a, 0.5 * mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double log_sum_exp(const double* values, std::size_t count) {
  double peak = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < count; ++i) peak = std::max(peak, values[i]);
  if (!std::isfinite(peak)) return peak;
  double sum = 0.0;
  for (std::size_t i = 0; i < count; ++i) sum += std::exp(values[i] - peak);
  return peak + std::log(sum);
}

}  // namespace imfphd
