#pragma once
// Seeded random numbers. A run's generator is seeded from (master seed, run index) through
// SplitMix64, so run i draws the same numbers however many runs or threads there are.
#include <cstdint>
#include <random>

#include "imfphd/gaussian/gaussian_mixture.hpp"

namespace imfphd {

using Rng = std::mt19937_64;

// SplitMix64 finaliser: a bijective mix of 64 bits.
std::uint64_t mix_seed(std::uint64_t x);

// Seed of run `run` under master seed `master`.
std::uint64_t derive_seed(std::uint64_t master, std::uint64_t run);

// Uniform in [0, 1) from 53 random bits.
double uniform01(Rng& rng);
double standard_normal(Rng& rng);

// One draw from N(mean, L L') given the lower Cholesky factor L.
Vector sample_gaussian(Rng& rng, const Vector& mean, const Matrix& cholesky_lower);

// Draws from a Gaussian mixture: one component per draw, by weight.
class MixtureSampler {
 public:
  explicit MixtureSampler(const GaussianMixture& mixture);
  Vector operator()(Rng& rng) const;
  // n draws as the rows of an n x d matrix (the layout noise fitting takes).
  Matrix samples(Rng& rng, std::size_t n) const;

 private:
  GaussianMixture mixture_;
  std::vector<Matrix> chol_;
  std::vector<double> cumulative_;
};

}  // namespace imfphd
