#pragma once
// OSPA distance (Schuhmacher, Vo & Vo 2008) between two finite point sets, with its
// localisation and cardinality parts (ALGORITHMS.md section 7).
#include "imfphd/core/types.hpp"

namespace imfphd {

// All three are in distance units and satisfy distance^p = localisation^p + cardinality^p:
//   localisation = ( sum over the optimal pairs of min(d, c)^p / max(n, m) )^(1/p)
//   cardinality  = ( c^p |m - n| / max(n, m) )^(1/p)
struct OspaResult {
  double distance = 0.0;
  double localisation = 0.0;
  double cardinality = 0.0;
};

// n x m matrix of Euclidean distances between the columns of X (d x n) and Y (d x m). Throws
// InvalidArgument for non-finite points, or when both sets are non-empty and their row counts differ.
Matrix pairwise_distances(const Matrix& X, const Matrix& Y);

// OSPA of order p >= 1 and cut-off c > 0 between X (d x n) and Y (d x m), one point per column.
// Both empty gives 0; exactly one empty gives c. The pairing is the exact optimal assignment
// on min(d, c)^p. It is computed in units of c, so no p overflows; where the pairing's costs
// (d / c)^p underflow (d < c 10^(-308 / p): d < 0.0008 c for p = 100) it is found again on rescaled
// costs and its sums are taken in the log domain, so the distances stay right for any p. Throws
// InvalidArgument for bad c or p, non-finite points, or when both sets are non-empty and their row
// counts differ.
OspaResult ospa(const Matrix& X, const Matrix& Y, double c, double p);

}  // namespace imfphd
