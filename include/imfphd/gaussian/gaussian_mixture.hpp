#pragma once
// A Gaussian mixture as a plain value: the measurement-noise model p(r) = sum delta_l N(mu_l, R_l)
// (ALGORITHMS.md section 1) and the result of fitting it (section 6).
#include <cstddef>
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct WeightedGaussian {
  double weight = 1.0;  // delta_l
  Vector mean;          // mu_l
  Matrix covariance;    // R_l
};

struct GaussianMixture {
  std::vector<WeightedGaussian> components;

  std::size_t size() const { return components.size(); }
  Eigen::Index dim() const { return components.empty() ? 0 : components.front().mean.size(); }

  // Throws InvalidArgument unless: at least one component, equal dimensions, weights in [0, 1]
  // summing to 1 within `weight_tolerance`, finite means, symmetric positive-definite covariances.
  void validate(double weight_tolerance = 1e-6) const;

  // Index of the component with the largest weight (the first on ties): the `nominal` Gaussian.
  // Throws InvalidArgument for a mixture without components, as moment_matched and log_pdf do.
  std::size_t dominant() const;

  // The single moment-matched Gaussian: mu = sum delta mu_l, R = sum delta (R_l + spread).
  WeightedGaussian moment_matched() const;

  // log p(x) computed with log-sum-exp.
  double log_pdf(const Vector& x) const;

  static GaussianMixture single(const Vector& mean, const Matrix& covariance);
};

}  // namespace imfphd
