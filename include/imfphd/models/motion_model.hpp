#pragma once
// Linear-Gaussian motion x_k = F x_{k-1} + q, q ~ N(0, Q), survival p_S, and optional
// spawning (ALGORITHMS.md section 1).
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct MotionModel {
  Matrix F;
  Matrix Q;
  double p_S = 0.99;

  Eigen::Index dim() const { return F.rows(); }
  void validate() const;
};

// One spawn term beta(x | x') = w N(x; F x' + d, Q).
struct SpawnModel {
  double w = 0.0;
  Matrix F;
  Vector d;
  Matrix Q;
};

}  // namespace imfphd
