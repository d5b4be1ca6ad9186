#pragma once
// Birth intensity gamma(x) = sum_b w_b N(x; m_b, P_b). Weights are expected numbers of
// births, not probabilities, so they need not sum to one.
#include <vector>

#include "imfphd/gaussian/gaussian_mixture.hpp"

namespace imfphd {

struct BirthModel {
  std::vector<WeightedGaussian> components;

  double mass() const;
  void validate(Eigen::Index state_dim) const;
};

}  // namespace imfphd
