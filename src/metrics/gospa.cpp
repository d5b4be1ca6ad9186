#include "imfphd/metrics/gospa.hpp"

#include <algorithm>
#include <cmath>

#include "cut_off_pairing.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/metrics/assignment.hpp"
#include "imfphd/metrics/ospa.hpp"

namespace imfphd {

void check_gospa_arguments(double c, double p) {
  if (!(c > 0.0) || !std::isfinite(c)) throw InvalidArgument("gospa: cut-off c must be finite and > 0");
  if (!(p >= 1.0) || !std::isfinite(p)) throw InvalidArgument("gospa: order p must be finite and >= 1");
  if (!std::isfinite(std::pow(c, p)))
    throw InvalidArgument("gospa: c^p exceeds the largest double (c = " + format_number(c) + ", p = " +
                          format_number(p) + "), and the parts are p-th powers: choose a smaller c or p");
}

GospaResult gospa(const Matrix& X, const Matrix& Y, double c, double p) {
  check_gospa_arguments(c, p);
  const Matrix D = pairwise_distances(X, Y);
  // Costs in units of c^p, (min(d, c) / c)^p in [0, 1], so that no p overflows them; the
  // p-th-power parts are scaled back by c^p only at the end, and the distance by c after the root.
  // With alpha = 2, leaving a pair unassigned costs 1/2 + 1/2 = 1 in these units, so the optimum
  // over partial assignments (d < c only) equals the full assignment on min((d / c)^p, 1).
  return gospa_of_pairing(D, c, p, gospa_pairing(D, c, p));
}

GospaResult gospa_of_pairing(const Matrix& D, double c, double p, const CutOffPairing& pairing) {
  const int n = static_cast<int>(D.rows());
  const int m = static_cast<int>(D.cols());
  const Assignment& a = pairing.assignment;
  GospaResult result;
  double localisation = 0.0;
  for (int i = 0; i < n; ++i) {
    const int j = a.row_to_col[static_cast<std::size_t>(i)];
    if (j == kUnassigned || !(D(i, j) < c)) continue;
    localisation += pairing.cost(i, j);
    ++result.assigned_count;
  }
  result.missed_count = n - result.assigned_count;
  result.false_count = m - result.assigned_count;
  const double unassigned = 0.5 * static_cast<double>(result.missed_count + result.false_count);
  const double c_p = std::pow(c, p);
  result.missed = 0.5 * c_p * static_cast<double>(result.missed_count);
  result.false_targets = 0.5 * c_p * static_cast<double>(result.false_count);
  if (!pairing.in_log_domain()) {
    result.distance = c * std::pow(localisation + unassigned, 1.0 / p);
    result.localisation = c_p * localisation;
    return result;
  }
  // From the log domain: the distance stays right where the costs underflow (a p-th-power part
  // below the smallest double is that small, and is reported so).
  const double log_localisation = pairing.log_sum(D, c, true);
  const double log_total =
      unassigned > 0.0 ? log_add(log_localisation, std::log(unassigned)) : log_localisation;
  result.distance = std::exp(std::log(c) + log_total / p);  // c inside: exp(log_total / p) can underflow
  result.localisation = std::exp(log_localisation + p * std::log(c));
  return result;
}

}  // namespace imfphd
