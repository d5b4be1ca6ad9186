#pragma once
// The optimal pairing OSPA and GOSPA share: the assignment on the costs (min(d, c) / c)^p, which
// lie in [0, 1] for any p. Where the pairing's costs underflow (large p, or every pair far inside
// c) it is found again on rescaled costs and its sums are taken in the log domain.
#include "imfphd/core/types.hpp"
#include "imfphd/metrics/assignment.hpp"
#include "imfphd/metrics/gospa.hpp"
#include "imfphd/metrics/ospa.hpp"

namespace imfphd {

struct CutOffPairing {
  Assignment assignment;
  Matrix cost;  // (min(d, c) / c)^p, what the pairing is first found on
  // Empty unless the pairing's largest cost is below the smallest normal double and not 0 (all
  // its pairs coincident): then p log(min(d, c) / c), and the sums must come from log_sum.
  Matrix log_cost;

  bool in_log_domain() const { return log_cost.size() > 0; }
  // log of the sum of the assigned pairs' costs (only those with d < c when below_cut_off), from
  // log_cost: -inf when there are none.
  double log_sum(const Matrix& distances, double c, bool below_cut_off) const;
};

// D is the n x m matrix of distances.
CutOffPairing cut_off_pairing(const Matrix& D, double c, double p);

// GOSPA's pairing (alpha = 2). A pair at d >= c costs 1 in units of c^p, as much as leaving both
// points unassigned, and beside it the costs of the pairs inside c can be too small for the first
// solve to tell apart (below about 1e-16 of the total): X = {3, 0}, Y = {1, 100} on a line, c = 20,
// p = 20 paired 3 with 1 (localisation 2^20) as readily as 0 with 1 (1). So the pairs inside c are
// found again among themselves, on their own scale; and their sums are taken in the log domain
// when their largest cost is below the normal doubles.
CutOffPairing gospa_pairing(const Matrix& D, double c, double p);
// The same from `first`, cut_off_pairing(D, c, p) already found (OSPA's pairing).
CutOffPairing gospa_pairing(const Matrix& D, double c, double p, CutOffPairing first);

// ospa() and gospa() from their checked arguments, the distances D (n x m, not both empty for
// OSPA) and their pairings: evaluate_scan finds OSPA's pairing once for both.
void check_ospa_arguments(double c, double p);
void check_gospa_arguments(double c, double p);
OspaResult ospa_of_pairing(const Matrix& D, double c, double p, const CutOffPairing& pairing);
GospaResult gospa_of_pairing(const Matrix& D, double c, double p, const CutOffPairing& pairing);

// p log(min(d, c) / c) for every distance d, without the quotient's underflow.
Matrix log_costs(const Matrix& D, double c, double p);

// log(exp(a) + exp(b)) without overflow or underflow.
double log_add(double a, double b);

}  // namespace imfphd
