#pragma once
// The checks every filter's update makes on a scan's measurements before using them.
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/core/types.hpp"
#include "imfphd/gaussian/gaussian.hpp"

namespace imfphd {

// Throws InvalidArgument, prefixed with `who`, unless Z has nz rows (or no columns) and every
// coordinate is finite: the gate would silently drop a NaN or infinite measurement.
inline void require_valid_measurements(const MeasurementSet& Z, Eigen::Index nz, const std::string& who) {
  if (Z.cols() == 0) return;
  if (Z.rows() != nz)
    throw InvalidArgument(who + ": measurements have " + std::to_string(Z.rows()) +
                          " rows, the model expects " + std::to_string(nz));
  if (all_finite(Z)) return;
  for (Eigen::Index i = 0; i < Z.cols(); ++i)
    if (!Z.col(i).allFinite())
      throw InvalidArgument(who + ": measurement " + std::to_string(i + 1) + " has a non-finite coordinate");
}

}  // namespace imfphd
