#pragma once
// Ground truth: the live targets' states at every scan (index k - 1 holds scan k).
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct TargetState {
  int id = 0;
  Vector x;
};

struct Truth {
  std::vector<std::vector<TargetState>> scans;

  int scan_count() const { return static_cast<int>(scans.size()); }
  const std::vector<TargetState>& at(int k) const { return scans.at(static_cast<std::size_t>(k - 1)); }
};

// Measurements of every scan (index k - 1 holds scan k), clutter included.
struct MeasurementHistory {
  std::vector<MeasurementSet> scans;

  int scan_count() const { return static_cast<int>(scans.size()); }
  const MeasurementSet& at(int k) const { return scans.at(static_cast<std::size_t>(k - 1)); }
};

}  // namespace imfphd
