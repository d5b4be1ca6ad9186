#include "imfphd/metrics/ospa.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "cut_off_pairing.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/metrics/assignment.hpp"

namespace imfphd {

namespace {

// The Euclidean norm of v computed at the scale 2^e of its largest entry.
double scaled_norm(const Vector& v) {
  const double peak = v.cwiseAbs().maxCoeff();
  if (!(peak > 0.0) || !std::isfinite(peak)) return peak;
  int e = 0;
  std::frexp(peak, &e);
  double sum = 0.0;
  for (Eigen::Index a = 0; a < v.size(); ++a) {
    const double x = std::ldexp(v[a], -e);
    sum += x * x;
  }
  return std::ldexp(std::sqrt(sum), e);
}

}  // namespace

Matrix pairwise_distances(const Matrix& X, const Matrix& Y) {
  if (!X.allFinite() || !Y.allFinite()) throw InvalidArgument("metric: every point must be finite");
  const Eigen::Index n = X.cols();
  const Eigen::Index m = Y.cols();
  if (n > 0 && m > 0 && X.rows() != Y.rows()) {
    throw InvalidArgument("metric: point dimensions differ (" + std::to_string(X.rows()) + " vs " +
                          std::to_string(Y.rows()) + ")");
  }
  Matrix D(n, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      // The plain root of the sum of squares where it neither overflows nor underflows; past
      // that (points 1e160 apart, or 1e-160), the root at a power-of-two scale of the largest
      // difference, which is exact: so a difference along one axis is its own distance at any
      // magnitude, as it is in between (a pair exactly c apart stays out of the pairs inside c).
      const double squared = (X.col(i) - Y.col(j)).squaredNorm();
      D(i, j) = squared > 1e-290 && squared < 1e290 ? std::sqrt(squared) : scaled_norm(X.col(i) - Y.col(j));
    }
  }
  return D;
}

void check_ospa_arguments(double c, double p) {
  if (!(c > 0.0) || !std::isfinite(c)) throw InvalidArgument("ospa: cut-off c must be finite and > 0");
  if (!(p >= 1.0) || !std::isfinite(p)) throw InvalidArgument("ospa: order p must be finite and >= 1");
}

OspaResult ospa(const Matrix& X, const Matrix& Y, double c, double p) {
  check_ospa_arguments(c, p);
  const Matrix D = pairwise_distances(X, Y);
  if (D.rows() == 0 && D.cols() == 0) return {};
  return ospa_of_pairing(D, c, p, cut_off_pairing(D, c, p));
}

OspaResult ospa_of_pairing(const Matrix& D, double c, double p, const CutOffPairing& pairing) {
  const Eigen::Index n = D.rows();
  const Eigen::Index m = D.cols();
  OspaResult result;

  // In units of c, every cost (min(d, c) / c)^p lies in [0, 1], so no p overflows them (c^p does
  // for c = 20 and p >= 237); the root then returns to distance units.
  const double max_nm = static_cast<double>(std::max(n, m));
  const double cardinality_sum = static_cast<double>(std::abs(m - n));
  result.cardinality = c * std::pow(cardinality_sum / max_nm, 1.0 / p);
  if (!pairing.in_log_domain()) {
    const double localisation_sum = pairing.assignment.cost;
    result.localisation = c * std::pow(localisation_sum / max_nm, 1.0 / p);
    result.distance = c * std::pow((localisation_sum + cardinality_sum) / max_nm, 1.0 / p);
    return result;
  }
  // The roots from the log domain: (e^s / n)^(1/p) = e^((s - log n) / p). So a pair 0.5 apart is not
  // scored as 0 at p = 1000 and c = 1.5.
  const double log_sum = pairing.log_sum(D, c, false);
  // With c's log inside the exponential: exp((log_sum - log_n) / p) alone underflows at c = 1e300
  // for a pair 1e-150 apart, whose distance is a double.
  const double log_n = std::log(max_nm), log_c = std::log(c);
  result.localisation = std::exp(log_c + (log_sum - log_n) / p);
  const double log_total = cardinality_sum > 0.0 ? log_add(log_sum, std::log(cardinality_sum)) : log_sum;
  result.distance = std::exp(log_c + (log_total - log_n) / p);
  return result;
}

}  // namespace imfphd
