#include "imfphd/gaussian/random.hpp"

#include <algorithm>
#include <cmath>

#include "imfphd/core/error.hpp"

namespace imfphd {

std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t derive_seed(std::uint64_t master, std::uint64_t run) { return mix_seed(mix_seed(master) ^ run); }

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double standard_normal(Rng& rng) {
  // Marsaglia's polar method on our own uniforms: the same stream on every standard library.
  for (;;) {
    const double u = 2.0 * uniform01(rng) - 1.0;
    const double v = 2.0 * uniform01(rng) - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

Vector sample_gaussian(Rng& rng, const Vector& mean, const Matrix& cholesky_lower) {
  Vector white(mean.size());
  for (Eigen::Index i = 0; i < white.size(); ++i) white[i] = standard_normal(rng);
  return mean + cholesky_lower * white;
}

MixtureSampler::MixtureSampler(const GaussianMixture& mixture) : mixture_(mixture) {
  mixture_.validate();
  double total = 0.0;
  for (const auto& c : mixture_.components) {
    const Eigen::LLT<Matrix> llt(c.covariance);
    chol_.push_back(llt.matrixL());
    total += c.weight;
    cumulative_.push_back(total);
  }
  for (auto& c : cumulative_) c /= total;
  cumulative_.back() = 1.0;
}

Vector MixtureSampler::operator()(Rng& rng) const {
  const double u = uniform01(rng);
  const auto l = static_cast<std::size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), u) - cumulative_.begin());
  const std::size_t pick = std::min(l, cumulative_.size() - 1);
  return sample_gaussian(rng, mixture_.components[pick].mean, chol_[pick]);
}

Matrix MixtureSampler::samples(Rng& rng, std::size_t n) const {
  Matrix out(static_cast<Eigen::Index>(n), mixture_.dim());
  for (Eigen::Index i = 0; i < out.rows(); ++i) out.row(i) = (*this)(rng).transpose();
  return out;
}

}  // namespace imfphd
