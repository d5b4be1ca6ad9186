#pragma once
// GOSPA (Rahmathullah, Garcia-Fernandez & Svensson 2017) with alpha = 2 (ALGORITHMS.md section 7):
//   GOSPA^p = min over assignments gamma of  sum_{(i,j) in gamma} d(x_i, y_j)^p
//                                           + c^p / 2 (#missed + #false),
// where only pairs with d < c may be assigned. X is the truth and Y the estimate: a missed
// target is an unassigned column of X, a false target an unassigned column of Y.
#include "imfphd/core/types.hpp"

namespace imfphd {

// `distance` is in distance units. `localisation`, `missed` and `false_targets` are the
// p-th-power contributions, so distance^p = localisation + missed + false_targets:
//   localisation  = sum of d^p over the assigned pairs
//   missed        = c^p / 2 * missed_count
//   false_targets = c^p / 2 * false_count
struct GospaResult {
  double distance = 0.0;
  double localisation = 0.0;
  double missed = 0.0;
  double false_targets = 0.0;
  int assigned_count = 0;
  int missed_count = 0;
  int false_count = 0;
};

// GOSPA (alpha = 2) of order p >= 1 and cut-off c > 0 between truth X (d x n) and estimate Y
// (d x m), one point per column. Solved exactly as an assignment on min(d^p, c^p); an optimal
// pair with d >= c costs the same as leaving both points unassigned, and is reported so. As in
// ospa(), underflowing costs do not change the pairing or the distance; a p-th-power part below the
// smallest double is reported as that (or 0). Throws InvalidArgument like ospa(), and when c^p
// exceeds the largest double.
GospaResult gospa(const Matrix& X, const Matrix& Y, double c, double p);

}  // namespace imfphd
