#include "imfphd/noise/filter_noise.hpp"

#include <limits>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {

MixtureFit fit_scenario_noise(const Scenario& scenario, const std::atomic<bool>* cancel) {
  const GaussianMixture& truth = scenario.model.measurement.noise;
  const NoiseFitConfig& config = scenario.noise_fit;
  if (config.oracle) {
    truth.validate();
    MixtureFit fit;
    fit.mixture = truth;
    fit.log_likelihood = std::numeric_limits<double>::quiet_NaN();
    fit.bic = std::numeric_limits<double>::quiet_NaN();
    fit.iterations = 0;
    fit.converged = true;
    return fit;
  }
  Rng rng(config.seed);
  const Matrix samples = MixtureSampler(truth).samples(rng, config.samples);
  MixtureFitOptions options;
  options.components = config.components;
  options.max_components = config.max_components;
  options.zero_mean = config.zero_mean;
  options.seed = config.seed;
  options.cancel = cancel;
  try {
    return fit_mixture(samples, options);
  } catch (const InvalidArgument& e) {
    // The user wrote no samples: say that these are the scenario's own, and where they came from.
    throw InvalidArgument("the filter's noise ([noise_fit]: fitted to " + std::to_string(config.samples) +
                          " samples of the scenario's [[noise]] mixture): " + e.what());
  }
}

GaussianMixture filter_noise_mixture(const Scenario& scenario) {
  return fit_scenario_noise(scenario).mixture;
}

}  // namespace imfphd
