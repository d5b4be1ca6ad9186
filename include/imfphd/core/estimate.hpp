#pragma once
// What a filter reports per scan: extracted target states with their track labels.
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct TargetEstimate {
  Vector x;
  Label label = kNoLabel;
  double w = 1.0;  // weight of the component (or particle mass) it came from
};

// Estimates of every scan (index k - 1 holds scan k).
struct EstimateHistory {
  std::vector<std::vector<TargetEstimate>> scans;

  int scan_count() const { return static_cast<int>(scans.size()); }
  const std::vector<TargetEstimate>& at(int k) const { return scans.at(static_cast<std::size_t>(k - 1)); }
};

}  // namespace imfphd
