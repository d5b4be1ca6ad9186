#include "cut_off_pairing.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace imfphd {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
constexpr double kLowestNormalLog = -700.0;  // exp of anything above is a normal double
constexpr int kRescalings = 8;               // each finds a pairing no costlier than the last

// The largest log cost over the assigned pairs (-inf when none, or all at distance 0).
double largest_assigned(const Matrix& log_cost, const Assignment& a) {
  double top = kNegInf;
  for (std::size_t i = 0; i < a.row_to_col.size(); ++i)
    if (a.row_to_col[i] != kUnassigned)
      top = std::max(top, log_cost(static_cast<Eigen::Index>(i), a.row_to_col[i]));
  return top;
}

// exp(log_cost - shift), those above 1e300 / n held there: the pairing found before costs at most
// n in these units, so no pair that costly can be in a cheaper one, and n of them cannot overflow.
Matrix rescaled_costs(const Matrix& log_cost, double shift, double n) {
  const double cap = 1e300 / n;
  return log_cost.unaryExpr([shift, cap](double l) { return std::min(std::exp(l - shift), cap); });
}

}  // namespace

double log_add(double a, double b) {
  const double hi = std::max(a, b), lo = std::min(a, b);
  return hi == kNegInf ? hi : hi + std::log1p(std::exp(lo - hi));
}

CutOffPairing cut_off_pairing(const Matrix& D, double c, double p) {
  CutOffPairing out;
  out.cost = D.unaryExpr([c, p](double d) { return std::pow(std::min(d, c) / c, p); });
  out.assignment = solve_assignment(out.cost);
  // When the pairing's largest cost is a normal double (or every assigned pair is at distance 0),
  // the costs that underflowed are below 1e-19 of it, and the pairing is optimal to that precision.
  const Assignment& a = out.assignment;
  bool all_coincident = true;
  double largest = 0.0;
  for (std::size_t i = 0; i < a.row_to_col.size(); ++i) {
    if (a.row_to_col[i] == kUnassigned) continue;
    const auto row = static_cast<Eigen::Index>(i);
    largest = std::max(largest, out.cost(row, a.row_to_col[i]));
    all_coincident = all_coincident && D(row, a.row_to_col[i]) == 0.0;
  }
  if (largest >= std::exp(kLowestNormalLog) || all_coincident) return out;
  // Otherwise it is found again on costs rescaled by its largest, until that is a normal double.
  out.log_cost = D.unaryExpr([c, p](double d) { return p * std::log(std::min(d, c) / c); });
  const double n = static_cast<double>(std::max(D.rows(), D.cols()));
  double top = largest_assigned(out.log_cost, out.assignment);
  double shift = 0.0;  // the costs the pairing was found on are exp(log_cost - shift)
  for (int round = 0; top - shift < kLowestNormalLog && round < kRescalings; ++round) {
    shift = top;
    out.assignment = solve_assignment(rescaled_costs(out.log_cost, shift, n));
    top = largest_assigned(out.log_cost, out.assignment);
  }
  return out;
}

double CutOffPairing::log_sum(const Matrix& distances, double c, bool below_cut_off) const {
  const Assignment& a = assignment;
  const auto counts = [&](std::size_t i) {
    return a.row_to_col[i] != kUnassigned &&
           (!below_cut_off || distances(static_cast<Eigen::Index>(i), a.row_to_col[i]) < c);
  };
  double top = kNegInf;
  for (std::size_t i = 0; i < a.row_to_col.size(); ++i)
    if (counts(i)) top = std::max(top, log_cost(static_cast<Eigen::Index>(i), a.row_to_col[i]));
  if (top == kNegInf) return top;
  double sum = 0.0;
  for (std::size_t i = 0; i < a.row_to_col.size(); ++i)
    if (counts(i)) sum += std::exp(log_cost(static_cast<Eigen::Index>(i), a.row_to_col[i]) - top);
  return top + std::log(sum);
}

}  // namespace imfphd
