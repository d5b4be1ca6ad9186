#pragma once
// Fitting the measurement-noise Gaussian mixture p(r) = sum delta_l N(mu_l, R_l) to noise samples
// by EM (ALGORITHMS.md section 6): k-means++ restarts and two co-centred starts (components about one
// centre, different spreads), a covariance floor, optional zero means, and the number of components L
// chosen by BIC when it is not given.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "imfphd/core/types.hpp"
#include "imfphd/gaussian/gaussian_mixture.hpp"

namespace imfphd {

struct MixtureFitOptions {
  std::optional<std::size_t> components;  // fixed L; empty means choose L in 1..max_components by BIC
  std::size_t max_components = 4;         // L_max for BIC
  bool zero_mean = false;                 // fix every mu_l = 0 (M-step: R_l = sum r x x' / sum r)
  std::uint64_t seed = 1;                 // k-means++ draws; restart i of L uses derive_seed(seed, ...)
  std::size_t restarts = 5;               // k-means++ EM runs per L (and two co-centred runs for L > 1)
  std::size_t max_iterations = 500;       // M-steps per run
  // Converged when |logL_t - logL_{t-1}| <= tolerance * N: a change per sample, the same in any
  // units (logL itself shifts by N d log(unit) with them).
  double tolerance = 1e-8;
  // Relative, per axis: floor * v_a is added to R_l's diagonal entry a, where v_a is the samples'
  // variance on axis a (an axis without spread takes the mean variance of all, or 1). Relative and
  // per axis keeps the fit independent of each axis's units; with v_a ~ 30 the default adds 3e-8,
  // far below a 0.01-variance component.
  double covariance_floor = 1e-9;
  // When set, read before every EM step: once it holds true the fit throws Cancelled. A large fit
  // (millions of samples, many components) can take minutes, and a caller stopping on Ctrl-C
  // should not have to wait for it.
  const std::atomic<bool>* cancel = nullptr;
};

struct MixtureFit {
  GaussianMixture mixture;  // components by descending weight
  double log_likelihood = 0.0;
  double bic = 0.0;            // -2 logL + p ln N, p = (L-1) + L d [unless zero_mean] + L d(d+1)/2
  std::size_t iterations = 0;  // M-steps of the winning run
  bool converged = false;      // the winning run met the tolerance within max_iterations
  std::vector<std::pair<std::size_t, double>> bic_by_components;  // (L, BIC) for every L tried
  // Per entry of bic_by_components: the components its fit kept, fewer than L when some lost their
  // support (its BIC is then that smaller fit's).
  std::vector<std::size_t> kept_by_components;
};

// Fits a Gaussian mixture to `samples` (N x d, one row per sample). Deterministic for a given seed.
// When BIC chooses, L runs from 1 to max_components or to N / (d + 1), whichever is smaller. Finite
// samples of any magnitude a double's variance can hold are fitted, at an exact power-of-two scale.
// Throws InvalidArgument on d = 0, non-finite samples, N < L (d + 1) for a fixed L or for L = 1, a
// fitted covariance beyond the largest double or a variance below the smallest normal one, or bad
// options. Components that lose their support (sum of responsibilities < d + 1) are re-seeded at the
// worst-explained sample, and dropped if they collapse again, so the result may have fewer
// components than asked for; it always passes GaussianMixture::validate(). Throws Cancelled when
// options.cancel is set to true during the fit.
MixtureFit fit_mixture(const Matrix& samples, const MixtureFitOptions& options);

// BIC's free-parameter count p for L components of dimension d.
std::size_t mixture_parameter_count(std::size_t L, std::size_t d, bool zero_mean);

}  // namespace imfphd
