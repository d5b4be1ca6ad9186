#include "imfphd/gaussian/gaussian_mixture.hpp"

#include <cmath>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/gaussian.hpp"

namespace imfphd {

void GaussianMixture::validate(double weight_tolerance) const {
  if (components.empty()) throw InvalidArgument("mixture has no components");
  const Eigen::Index n = dim();
  if (n < 1) throw InvalidArgument("mixture component 1 has an empty mean");
  double total = 0.0;
  for (std::size_t l = 0; l < components.size(); ++l) {
    const auto& c = components[l];
    const std::string which = "mixture component " + std::to_string(l + 1);
    if (!(c.weight >= 0.0 && c.weight <= 1.0)) throw InvalidArgument(which + ": weight must be in [0, 1]");
    if (c.mean.size() != n)
      throw InvalidArgument(which + ": mean has dimension " + std::to_string(c.mean.size()) + ", expected " +
                            std::to_string(n));
    if (!c.mean.allFinite()) throw InvalidArgument(which + ": mean is not finite");
    if (c.covariance.rows() != n || c.covariance.cols() != n)
      throw InvalidArgument(which + ": covariance must be " + std::to_string(n) + "x" + std::to_string(n));
    if (!is_symmetric_positive_definite(c.covariance))
      throw InvalidArgument(which + ": covariance is not symmetric positive definite");
    total += c.weight;
  }
  if (std::abs(total - 1.0) > weight_tolerance)
    throw InvalidArgument("mixture weights sum to " + std::to_string(total) + ", not 1");
}

std::size_t GaussianMixture::dominant() const {
  if (components.empty()) throw InvalidArgument("dominant: mixture has no components");
  std::size_t best = 0;
  for (std::size_t l = 1; l < components.size(); ++l)
    if (components[l].weight > components[best].weight) best = l;
  return best;
}

WeightedGaussian GaussianMixture::moment_matched() const {
  if (components.empty()) throw InvalidArgument("moment_matched: mixture has no components");
  double total = 0.0;
  Vector mu = Vector::Zero(dim());
  for (const auto& c : components) {
    total += c.weight;
    mu += c.weight * c.mean;
  }
  mu /= total;
  Matrix R = Matrix::Zero(dim(), dim());
  for (const auto& c : components) {
    const Vector d = c.mean - mu;
    R += c.weight * (c.covariance + d * d.transpose());
  }
  R /= total;
  symmetrize(R);
  return {1.0, mu, R};
}

double GaussianMixture::log_pdf(const Vector& x) const {
  if (components.empty()) throw InvalidArgument("log_pdf: mixture has no components");
  std::vector<double> terms;
  terms.reserve(components.size());
  for (const auto& c : components)
    terms.push_back(std::log(c.weight) + log_gaussian_pdf(x, c.mean, c.covariance));
  return log_sum_exp(terms.data(), terms.size());
}

GaussianMixture GaussianMixture::single(const Vector& mean, const Matrix& covariance) {
  return GaussianMixture{{WeightedGaussian{1.0, mean, covariance}}};
}

}  // namespace imfphd
