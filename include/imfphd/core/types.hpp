#pragma once
// Linear-algebra aliases used across the library. Public interfaces use the dynamic-size
// types; the filter engines convert to fixed sizes internally for the common 4/2 model.
#include <Eigen/Dense>
#include <cstdint>
#include <vector>

// The library and its users must agree on Eigen's memory, or a block the library allocated is
// freed by the user's code as another kind (a crash), and shared structures differ in layout. The
// CMake target imfphd::imfphd defines both macros for every program it builds (CMakeLists.txt
// says why); without them, AVX (-march=native) or AddressSanitizer changes Eigen's defaults.
static_assert(EIGEN_MAX_ALIGN_BYTES == 16 && EIGEN_MALLOC_ALREADY_ALIGNED == 0,
              "imfphd is built with EIGEN_MAX_ALIGN_BYTES=16 and EIGEN_MALLOC_ALREADY_ALIGNED=0: define "
              "both for this build too, as linking imfphd::imfphd in CMake does");

namespace imfphd {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

// One scan's measurements: one column per measurement (nz rows, m columns).
using MeasurementSet = Eigen::MatrixXd;

// Track label: births get fresh labels, updated components inherit their parent's.
using Label = std::int64_t;
inline constexpr Label kNoLabel = -1;

}  // namespace imfphd
