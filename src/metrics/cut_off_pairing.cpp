#include "cut_off_pairing.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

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

namespace {

// log min(d, c) - log c, not log(min(d, c) / c): the quotient of d = 1e-200 and c = 1e200
// underflows to 0, and below the normal doubles it has lost digits.
double log_cost_of(double d, double c, double log_c, double p) {
  return d >= c ? 0.0 : p * (std::log(d) - log_c);
}

}  // namespace

Matrix log_costs(const Matrix& D, double c, double p) {
  const double log_c = std::log(c);
  return D.unaryExpr([log_c, c, p](double d) { return log_cost_of(d, c, log_c, p); });
}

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
  out.log_cost = log_costs(D, c, p);
  const double n = static_cast<double>(std::max(D.rows(), D.cols()));
  double top = largest_assigned(out.log_cost, out.assignment);
  double shift = 0.0;  // the costs the pairing was found on are exp(log_cost - shift)
  // top = -inf: every assigned pair coincident, which no pairing beats.
  for (int round = 0; top > kNegInf && top - shift < kLowestNormalLog && round < kRescalings; ++round) {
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

CutOffPairing gospa_pairing(const Matrix& D, double c, double p) {
  return gospa_pairing(D, c, p, cut_off_pairing(D, c, p));
}

CutOffPairing gospa_pairing(const Matrix& D, double c, double p, CutOffPairing first_pairing) {
  CutOffPairing out = std::move(first_pairing);
  const Eigen::Index n = D.rows(), m = D.cols();
  // Each pair's log cost, from the first pairing's matrix when it has one, else computed where it
  // is read: a matrix of them all was one more n x m (512 MB for a scan of 8,000 by 8,000).
  const double log_c = std::log(c);
  const auto logs = [&](Eigen::Index i, Eigen::Index j) {
    return out.in_log_domain() ? out.log_cost(i, j) : log_cost_of(D(i, j), c, log_c, p);
  };
  // The first pairing's pairs inside c (k of them, the largest log cost top) and whether it also
  // pairs points at d >= c.
  std::size_t k = 0;
  bool outer = false;
  double top = kNegInf;
  const Assignment& first = out.assignment;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int j = first.row_to_col[static_cast<std::size_t>(i)];
    if (j == kUnassigned) continue;
    if (D(i, j) < c) {
      ++k;
      top = std::max(top, logs(i, j));
    } else {
      outer = true;
    }
  }
  if (k > 0 && outer && top > kNegInf) {
    // The k pairs inside c found again by themselves, on their costs divided by the largest, in
    // [0, 1]. The smaller side's points (rows when n <= m) are all assigned, against the other
    // side's points and as many dummies as the smaller side has points beyond k, each costing 0:
    // so at least k real pairs, and no more unless extra ones cost 0 too (then the result is
    // dropped below). A pair at d >= c costs k + 1, more than the first pairing's k inside pairs
    // together, so it is in no optimum. The problem is min(n, m) by max(n, m) + min(n, m) - k,
    // where a square one with dummies on both sides took O((n + m)^3): minutes for a scan of
    // thousands of estimates beside one missed target.
    const auto kk = static_cast<Eigen::Index>(k);
    const bool by_rows = n <= m;
    const Eigen::Index dummies = (by_rows ? n : m) - kk;
    const double cap = static_cast<double>(k + 1);
    Matrix M = by_rows ? Matrix::Constant(n, m + dummies, cap) : Matrix::Constant(n + dummies, m, cap);
    if (by_rows)
      M.rightCols(dummies).setZero();
    else
      M.bottomRows(dummies).setZero();
    for (Eigen::Index j = 0; j < m; ++j)
      for (Eigen::Index i = 0; i < n; ++i)
        if (D(i, j) < c) M(i, j) = std::min(std::exp(logs(i, j) - top), cap);
    double before = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const int j = first.row_to_col[static_cast<std::size_t>(i)];
      if (j != kUnassigned && D(i, j) < c) before += M(i, j);
    }
    const Assignment again = solve_assignment(M);
    Assignment refined;
    refined.row_to_col.assign(static_cast<std::size_t>(n), kUnassigned);
    refined.col_to_row.assign(static_cast<std::size_t>(m), kUnassigned);
    double after = 0.0;
    std::size_t pairs = 0;
    bool inside = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      const int j = again.row_to_col[static_cast<std::size_t>(i)];
      if (j == kUnassigned || j >= m) continue;
      inside = inside && D(i, j) < c;
      ++pairs;
      after += M(i, j);
      refined.row_to_col[static_cast<std::size_t>(i)] = j;
      refined.col_to_row[static_cast<std::size_t>(j)] = static_cast<int>(i);
      refined.cost += out.cost(i, j);
    }
    // Kept only when strictly cheaper, so that a pairing already right is left as it was.
    if (inside && pairs == k && after < before) out.assignment = std::move(refined);
  }
  // The parts come from the pairs inside c alone: when the largest of those is below the normal
  // doubles (the pairs at d >= c, at cost 1, kept the first pairing out of the log domain), their
  // sum is taken in the log domain.
  double largest = kNegInf;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int j = out.assignment.row_to_col[static_cast<std::size_t>(i)];
    if (j != kUnassigned && D(i, j) < c) largest = std::max(largest, logs(i, j));
  }
  if (!out.in_log_domain() && largest > kNegInf && largest < kLowestNormalLog)
    out.log_cost = log_costs(D, c, p);
  return out;
}

}  // namespace imfphd
