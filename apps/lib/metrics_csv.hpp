#pragma once
// Per-scan metrics as CSV:
// k,ospa,ospa_loc,ospa_card,gospa,gospa_loc,gospa_missed,gospa_false,card_true,card_est.
#include <ostream>

#include "imfphd/metrics/run_metrics.hpp"

namespace imfphd::cli {

void write_scan_metrics_csv(std::ostream& out, const RunMetrics& metrics);

}  // namespace imfphd::cli
