#include "imfphd/metrics/gospa.hpp"

#include <algorithm>
#include <cmath>

#include "imfphd/core/error.hpp"
#include "imfphd/metrics/assignment.hpp"
#include "imfphd/metrics/ospa.hpp"

namespace imfphd {

GospaResult gospa(const Matrix& X, const Matrix& Y, double c, double p) {
  if (!(c > 0.0) || !std::isfinite(c)) throw InvalidArgument("gospa: cut-off c must be finite and > 0");
  if (!(p >= 1.0) || !std::isfinite(p)) throw InvalidArgument("gospa: order p must be finite and >= 1");
  const Matrix D = pairwise_distances(X, Y);
  const int n = static_cast<int>(X.cols());
  const int m = static_cast<int>(Y.cols());
  const double c_p = std::pow(c, p);

  // With alpha = 2, leaving a pair unassigned costs c^p / 2 + c^p / 2 = c^p, so the optimum over
  // partial assignments (d < c only) equals the full assignment on min(d^p, c^p).
  const Matrix cost = D.unaryExpr([c_p, p](double d) { return std::min(std::pow(d, p), c_p); });
  const Assignment a = solve_assignment(cost);
  GospaResult result;
  for (int i = 0; i < n; ++i) {
    const int j = a.row_to_col[static_cast<std::size_t>(i)];
    if (j == kUnassigned || !(D(i, j) < c)) continue;
    result.localisation += cost(i, j);
    ++result.assigned_count;
  }
  result.missed_count = n - result.assigned_count;
  result.false_count = m - result.assigned_count;
  result.missed = 0.5 * c_p * static_cast<double>(result.missed_count);
  result.false_targets = 0.5 * c_p * static_cast<double>(result.false_count);
  result.distance = std::pow(result.localisation + result.missed + result.false_targets, 1.0 / p);
  return result;
}

}  // namespace imfphd
