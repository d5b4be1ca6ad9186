#pragma once
// Poisson clutter, mean `rate` points per scan, uniform on a region: kappa(z) = rate / |V|.
#include "imfphd/models/region.hpp"

namespace imfphd {

struct ClutterModel {
  double rate = 10.0;
  Region region;

  // kappa; 0 without clutter on any region, and at most the largest double (a region too small for
  // its volume to be a double), so that the filters' log kappa is never NaN or inf.
  double intensity() const;
  void validate(Eigen::Index measurement_dim) const;
};

}  // namespace imfphd
