#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

Scenario noise_scenario() {
  Scenario s;
  s.model.measurement.H = Matrix::Identity(2, 4);
  s.model.measurement.noise = GaussianMixture{{{0.3, Vector::Zero(2), 100.0 * Matrix::Identity(2, 2)},
                                               {0.7, Vector::Zero(2), 0.01 * Matrix::Identity(2, 2)}}};
  s.noise_fit.samples = 10000;
  s.noise_fit.max_components = 4;
  s.noise_fit.seed = 1;
  return s;
}

TEST(FilterNoise, OracleGivesTheTrueMixture) {
  Scenario s = noise_scenario();
  s.noise_fit.oracle = true;
  const GaussianMixture m = filter_noise_mixture(s);
  ASSERT_EQ(m.size(), 2u);
  for (std::size_t l = 0; l < 2; ++l) {
    EXPECT_EQ(m.components[l].weight, s.model.measurement.noise.components[l].weight);
    EXPECT_EQ(m.components[l].covariance, s.model.measurement.noise.components[l].covariance);
  }
  const MixtureFit fit = fit_scenario_noise(s);
  EXPECT_TRUE(std::isnan(fit.log_likelihood));
  EXPECT_TRUE(std::isnan(fit.bic));
  EXPECT_EQ(fit.iterations, 0u);
  EXPECT_TRUE(fit.bic_by_components.empty());
}

// A fit that fails says that it fitted the scenario's own samples (the user wrote none).
TEST(FilterNoise, AFailedFitNamesTheScenarioNoise) {
  Scenario s = noise_scenario();
  s.model.measurement.noise.components[0].covariance = 1e308 * Matrix::Identity(2, 2);
  try {
    filter_noise_mixture(s);
    FAIL() << "a fitted covariance beyond the largest double was accepted";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("[noise_fit]: fitted to 10000 samples of the scenario's [[noise]] mixture"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("spread is too large"), std::string::npos) << message;
  }
}

TEST(FilterNoise, FittedMixtureIsTheFitOfSeededSamples) {
  Scenario s = noise_scenario();
  s.noise_fit.samples = 3000;
  Rng rng(s.noise_fit.seed);
  const Matrix samples = MixtureSampler(s.model.measurement.noise).samples(rng, s.noise_fit.samples);
  MixtureFitOptions options;
  options.seed = s.noise_fit.seed;
  const MixtureFit direct = fit_mixture(samples, options);
  const MixtureFit via = fit_scenario_noise(s);
  EXPECT_EQ(via.log_likelihood, direct.log_likelihood);
  EXPECT_EQ(via.bic_by_components, direct.bic_by_components);
  ASSERT_EQ(via.mixture.size(), direct.mixture.size());
  for (std::size_t l = 0; l < via.mixture.size(); ++l)
    EXPECT_EQ(via.mixture.components[l].covariance, direct.mixture.components[l].covariance);
}

TEST(FilterNoise, FittedMixtureApproximatesTheTrueNoise) {
  const GaussianMixture m = filter_noise_mixture(noise_scenario());
  ASSERT_NO_THROW(m.validate());
  ASSERT_EQ(m.size(), 2u);  // chosen by BIC
  EXPECT_NEAR(m.components[0].weight, 0.7, 0.02);
  EXPECT_NEAR(m.components[0].covariance(0, 0), 0.01, 0.001);
  EXPECT_NEAR(m.components[1].covariance(1, 1), 100.0, 10.0);
}

TEST(FilterNoise, FitFollowsTheNoiseFitConfig) {
  Scenario s = noise_scenario();
  s.noise_fit.samples = 2000;
  s.noise_fit.components = 3;
  s.noise_fit.zero_mean = true;
  const MixtureFit fit = fit_scenario_noise(s);
  ASSERT_EQ(fit.bic_by_components.size(), 1u);
  EXPECT_EQ(fit.bic_by_components[0].first, 3u);
  for (const auto& c : fit.mixture.components) EXPECT_TRUE((c.mean.array() == 0.0).all());

  Scenario other = s;
  other.noise_fit.seed = 2;
  EXPECT_NE(fit_scenario_noise(other).log_likelihood, fit.log_likelihood);
}

}  // namespace
}  // namespace imfphd
