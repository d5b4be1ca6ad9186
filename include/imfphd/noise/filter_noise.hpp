#pragma once
// The noise mixture the filters use (ALGORITHMS.md section 6): the true mixture under `oracle`,
// otherwise an EM fit to noise_fit.samples draws of the true noise.
#include <atomic>

#include "imfphd/gaussian/gaussian_mixture.hpp"
#include "imfphd/noise/mixture_fit.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd {

// The full fit record, for reports. Samples come from MixtureSampler(scenario.model.measurement.noise)
// with Rng(noise_fit.seed); the fit uses noise_fit's components, max_components, zero_mean and seed and
// the other MixtureFitOptions defaults. Under oracle: the true mixture as given, NaN
// log_likelihood and bic, 0 iterations, converged = true and empty bic_by_components. `cancel`
// is MixtureFitOptions::cancel: the fit throws Cancelled once it holds true.
MixtureFit fit_scenario_noise(const Scenario& scenario, const std::atomic<bool>* cancel = nullptr);

// fit_scenario_noise(scenario).mixture.
GaussianMixture filter_noise_mixture(const Scenario& scenario);

}  // namespace imfphd
