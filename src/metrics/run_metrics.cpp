#include "imfphd/metrics/run_metrics.hpp"

#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "cut_off_pairing.hpp"
#include "imfphd/core/error.hpp"

namespace imfphd {
namespace {

void check_indices(const std::vector<int>& position_indices) {
  if (position_indices.empty()) throw InvalidArgument("metrics: position_indices must not be empty");
}

double position_entry(const Vector& x, int index) {
  if (index < 0 || index >= x.size()) {
    throw InvalidArgument("metrics: position index " + std::to_string(index) +
                          " is outside a state of size " + std::to_string(x.size()));
  }
  return x(index);
}

template <class Item>
Matrix positions_of(const std::vector<Item>& items, const std::vector<int>& position_indices) {
  check_indices(position_indices);
  const auto rows = static_cast<Eigen::Index>(position_indices.size());
  Matrix P(rows, static_cast<Eigen::Index>(items.size()));
  for (std::size_t j = 0; j < items.size(); ++j) {
    for (Eigen::Index r = 0; r < rows; ++r) {
      P(r, static_cast<Eigen::Index>(j)) =
          position_entry(items[j].x, position_indices[static_cast<std::size_t>(r)]);
    }
  }
  return P;
}

void accumulate(ScanMetrics& sum, const ScanMetrics& s, double scale) {
  sum.ospa += scale * s.ospa;
  sum.ospa_localisation += scale * s.ospa_localisation;
  sum.ospa_cardinality += scale * s.ospa_cardinality;
  sum.gospa += scale * s.gospa;
  sum.gospa_localisation += scale * s.gospa_localisation;
  sum.gospa_missed += scale * s.gospa_missed;
  sum.gospa_false += scale * s.gospa_false;
  sum.true_cardinality += scale * s.true_cardinality;
  sum.estimated_cardinality += scale * s.estimated_cardinality;
}

}  // namespace

Matrix truth_positions(const std::vector<TargetState>& targets, const std::vector<int>& position_indices) {
  return positions_of(targets, position_indices);
}

Matrix estimate_positions(const std::vector<TargetEstimate>& estimates,
                          const std::vector<int>& position_indices) {
  return positions_of(estimates, position_indices);
}

ScanMetrics evaluate_scan(const Matrix& X, const Matrix& Y, const MetricParameters& params) {
  // ospa() and gospa() on one distance matrix and one solve of the pairing they share (the
  // assignment, O(n^2 m), is most of a dense scan's cost).
  check_ospa_arguments(params.c, params.p);
  const Matrix D = pairwise_distances(X, Y);  // (the errors in ospa()'s order, then gospa()'s)
  check_gospa_arguments(params.c, params.p);
  OspaResult o;
  GospaResult g;
  if (D.rows() > 0 || D.cols() > 0) {
    CutOffPairing first = cut_off_pairing(D, params.c, params.p);
    o = ospa_of_pairing(D, params.c, params.p, first);
    g = gospa_of_pairing(D, params.c, params.p, gospa_pairing(D, params.c, params.p, std::move(first)));
  } else {
    g = gospa_of_pairing(D, params.c, params.p, gospa_pairing(D, params.c, params.p));
  }
  ScanMetrics s;
  s.ospa = o.distance;
  s.ospa_localisation = o.localisation;
  s.ospa_cardinality = o.cardinality;
  s.gospa = g.distance;
  s.gospa_localisation = g.localisation;
  s.gospa_missed = g.missed;
  s.gospa_false = g.false_targets;
  s.true_cardinality = static_cast<double>(X.cols());
  s.estimated_cardinality = static_cast<double>(Y.cols());
  return s;
}

void validate(const MetricParameters& params) {
  check_indices(params.position_indices);
  if (!(params.c > 0.0) || !std::isfinite(params.c))
    throw InvalidArgument("metrics: the cut-off c must be finite and > 0 (got " + format_number(params.c) +
                          ")");
  if (!(params.p >= 1.0) || !std::isfinite(params.p))
    throw InvalidArgument("metrics: the order p must be finite and >= 1 (got " + format_number(params.p) +
                          ")");
  if (!std::isfinite(std::pow(params.c, params.p)))
    throw InvalidArgument("metrics: c^p exceeds the largest double (c = " + format_number(params.c) +
                          ", p = " + format_number(params.p) +
                          "), and the GOSPA parts are p-th powers: choose a smaller c or p");
  // A c^p below the smallest normal double rounds the GOSPA parts (multiples of c^p / 2) to 0.
  if (std::pow(params.c, params.p) < std::numeric_limits<double>::min())
    throw InvalidArgument("metrics: c^p is below the smallest normal double (c = " + format_number(params.c) +
                          ", p = " + format_number(params.p) +
                          "), and the GOSPA parts are p-th powers: choose a larger c or a smaller p");
}

RunMetrics evaluate_run(const Truth& truth, const EstimateHistory& estimates,
                        const MetricParameters& params) {
  if (truth.scan_count() != estimates.scan_count()) {
    throw InvalidArgument("evaluate_run: truth has " + std::to_string(truth.scan_count()) +
                          " scans but the estimates have " + std::to_string(estimates.scan_count()));
  }
  // Checked here too so that a run without scans still rejects bad parameters.
  validate(params);
  RunMetrics run;
  const int K = truth.scan_count();
  run.scans.reserve(static_cast<std::size_t>(K));
  for (int k = 1; k <= K; ++k) {
    ScanMetrics s = evaluate_scan(truth_positions(truth.at(k), params.position_indices),
                                  estimate_positions(estimates.at(k), params.position_indices), params);
    s.k = k;
    run.scans.push_back(s);
  }
  for (const ScanMetrics& s : run.scans) accumulate(run.mean, s, 1.0 / static_cast<double>(K));
  return run;
}

}  // namespace imfphd
