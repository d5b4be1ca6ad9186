#pragma once
// Linear-algebra aliases used across the library. Public interfaces use the dynamic-size
// types; the filter engines convert to fixed sizes internally for the common 4/2 model.
#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace imfphd {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

// One scan's measurements: one column per measurement (nz rows, m columns).
using MeasurementSet = Eigen::MatrixXd;

// Track label: births get fresh labels, updated components inherit their parent's.
using Label = std::int64_t;
inline constexpr Label kNoLabel = -1;

}  // namespace imfphd
