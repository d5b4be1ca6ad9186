#pragma once
// Linear measurement z = H x + r with Gaussian-mixture noise r and detection probability p_D.
#include "imfphd/gaussian/gaussian_mixture.hpp"

namespace imfphd {

struct MeasurementModel {
  Matrix H;
  double p_D = 0.98;
  GaussianMixture noise;  // L = 1 is ordinary Gaussian noise

  Eigen::Index dim() const { return H.rows(); }
  void validate(Eigen::Index state_dim) const;
};

}  // namespace imfphd
