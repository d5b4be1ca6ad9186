#pragma once
// Poisson clutter, mean `rate` points per scan, uniform on a region: kappa(z) = rate / |V|.
#include "imfphd/models/region.hpp"

namespace imfphd {

struct ClutterModel {
  double rate = 10.0;
  Region region;

  double intensity() const { return rate / region.volume(); }
  void validate(Eigen::Index measurement_dim) const;
};

}  // namespace imfphd
