#pragma once
// Per-scan OSPA and GOSPA of a whole run, on positions only (ALGORITHMS.md section 7).
#include <vector>

#include "imfphd/core/types.hpp"
#include "imfphd/core/estimate.hpp"
#include "imfphd/metrics/gospa.hpp"
#include "imfphd/metrics/ospa.hpp"
#include "imfphd/core/truth.hpp"

namespace imfphd {

struct MetricParameters {
  double c = 20.0;                             // cut-off; section 7 decision: c = 20, p = 1 by default
  double p = 1.0;                              // order
  std::vector<int> position_indices = {0, 2};  // px, py of the state [px, vx, py, vy]
};

// One scan's metrics. Units as in OspaResult and GospaResult: the gospa_localisation,
// gospa_missed and gospa_false parts are p-th powers; everything else is a distance or a count.
// Cardinalities are double so that the run mean can hold fractional values.
struct ScanMetrics {
  int k = 0;  // scan index, 1-based; 0 in RunMetrics::mean
  double ospa = 0.0;
  double ospa_localisation = 0.0;
  double ospa_cardinality = 0.0;
  double gospa = 0.0;
  double gospa_localisation = 0.0;
  double gospa_missed = 0.0;
  double gospa_false = 0.0;
  double true_cardinality = 0.0;
  double estimated_cardinality = 0.0;
};

// `mean` is the arithmetic mean over scans of every field of `scans` (all zero when the run
// has no scans). Means of the parts do not compose as the per-scan parts do when p > 1.
struct RunMetrics {
  std::vector<ScanMetrics> scans;
  ScanMetrics mean;
};

// Positions (rows = position_indices) of a scan's targets, one column each. Throws
// InvalidArgument when an index is outside a state or position_indices is empty.
Matrix truth_positions(const std::vector<TargetState>& targets, const std::vector<int>& position_indices);
Matrix estimate_positions(const std::vector<TargetEstimate>& estimates,
                          const std::vector<int>& position_indices);

// Throws InvalidArgument naming the parameter when c is not finite and > 0, p is not finite and
// >= 1, c^p is beyond double (the GOSPA parts are p-th powers), or position_indices is empty.
void validate(const MetricParameters& params);

// Metrics of one scan between truth positions X and estimated positions Y (k left as 0).
ScanMetrics evaluate_scan(const Matrix& X, const Matrix& Y, const MetricParameters& params = {});

// Metrics of every scan k = 1..K. Throws InvalidArgument when the histories' scan counts
// differ or the parameters are invalid.
RunMetrics evaluate_run(const Truth& truth, const EstimateHistory& estimates,
                        const MetricParameters& params = {});

}  // namespace imfphd
