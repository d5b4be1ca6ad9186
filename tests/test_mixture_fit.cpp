#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>

#include "imfphd/core/error.hpp"
#include "imfphd/noise/mixture_fit.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

Matrix draw(const GaussianMixture& mixture, std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  return MixtureSampler(mixture).samples(rng, n);
}

// The paper's noise: 0.7 N(0, 0.01 I2) + 0.3 N(0, 100 I2).
GaussianMixture paper_noise() {
  return GaussianMixture{{{0.7, Vector::Zero(2), 0.01 * Matrix::Identity(2, 2)},
                          {0.3, Vector::Zero(2), 100.0 * Matrix::Identity(2, 2)}}};
}

MixtureFitOptions with_components(std::size_t L) {
  MixtureFitOptions options;
  options.components = L;
  return options;
}

double sample_log_likelihood(const GaussianMixture& mixture, const Matrix& samples) {
  double total = 0.0;
  for (Eigen::Index n = 0; n < samples.rows(); ++n) total += mixture.log_pdf(samples.row(n).transpose());
  return total;
}

void expect_same(const MixtureFit& a, const MixtureFit& b) {
  ASSERT_EQ(a.mixture.size(), b.mixture.size());
  for (std::size_t l = 0; l < a.mixture.size(); ++l) {
    EXPECT_EQ(a.mixture.components[l].weight, b.mixture.components[l].weight);
    EXPECT_EQ(a.mixture.components[l].mean, b.mixture.components[l].mean);
    EXPECT_EQ(a.mixture.components[l].covariance, b.mixture.components[l].covariance);
  }
  EXPECT_EQ(a.log_likelihood, b.log_likelihood);
  EXPECT_EQ(a.bic, b.bic);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.bic_by_components, b.bic_by_components);
}

TEST(MixtureFit, RecoversNarrowAndWideZeroMeanComponents) {
  const Matrix samples = draw(paper_noise(), 10000, 7);
  MixtureFitOptions options;
  options.components = 2;
  const MixtureFit fit = fit_mixture(samples, options);
  ASSERT_NO_THROW(fit.mixture.validate());
  ASSERT_EQ(fit.mixture.size(), 2u);
  EXPECT_TRUE(fit.converged);
  const auto& narrow = fit.mixture.components[0];  // descending weight
  const auto& wide = fit.mixture.components[1];
  EXPECT_NEAR(narrow.weight, 0.7, 0.02);
  EXPECT_NEAR(wide.weight, 0.3, 0.02);
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(narrow.covariance(i, i), 0.01, 0.001);
    EXPECT_NEAR(wide.covariance(i, i), 100.0, 10.0);
  }
  EXPECT_NEAR(narrow.covariance(0, 1), 0.0, 0.001);
  EXPECT_NEAR(wide.covariance(0, 1), 0.0, 10.0);
  EXPECT_LT(narrow.mean.norm(), 0.01);
  EXPECT_LT(wide.mean.norm(), 1.0);
}

TEST(MixtureFit, LogLikelihoodAndBicMatchTheirDefinitions) {
  const Matrix samples = draw(paper_noise(), 2000, 3);
  MixtureFitOptions options;
  options.components = 2;
  const MixtureFit fit = fit_mixture(samples, options);
  const double ll = sample_log_likelihood(fit.mixture, samples);
  EXPECT_NEAR(fit.log_likelihood, ll, 1e-8 * std::abs(ll));
  const double p = static_cast<double>(mixture_parameter_count(2, 2, false));
  EXPECT_EQ(p, 1.0 + 4.0 + 6.0);
  EXPECT_NEAR(fit.bic, -2.0 * ll + p * std::log(2000.0), 1e-8 * std::abs(fit.bic));
  // EM's maximum is at least as likely as the parameters that generated the data.
  EXPECT_GE(fit.log_likelihood, sample_log_likelihood(paper_noise(), samples) - 1e-6);
}

TEST(MixtureFit, BicChoosesTwoComponentsForTwoComponentNoise) {
  const Matrix samples = draw(paper_noise(), 10000, 11);
  MixtureFitOptions options;  // components empty: BIC over 1..4
  const MixtureFit fit = fit_mixture(samples, options);
  ASSERT_NO_THROW(fit.mixture.validate());
  EXPECT_EQ(fit.mixture.size(), 2u);
  ASSERT_EQ(fit.bic_by_components.size(), 4u);
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(fit.bic_by_components[i].first, i + 1);
    lowest = std::min(lowest, fit.bic_by_components[i].second);
  }
  EXPECT_EQ(fit.bic, lowest);
  EXPECT_EQ(fit.bic, fit.bic_by_components[1].second);
  EXPECT_NEAR(fit.mixture.components[0].weight, 0.7, 0.02);
}

TEST(MixtureFit, BicChoosesOneComponentForGaussianSamples) {
  Matrix R(2, 2);
  R << 4.0, 1.0, 1.0, 2.0;
  const Matrix samples = draw(GaussianMixture::single(Vector::Ones(2), R), 5000, 5);
  const MixtureFit fit = fit_mixture(samples, MixtureFitOptions{});
  ASSERT_EQ(fit.mixture.size(), 1u);
  EXPECT_DOUBLE_EQ(fit.mixture.components[0].weight, 1.0);
  EXPECT_LT((fit.mixture.components[0].covariance - R).cwiseAbs().maxCoeff(), 0.25);
  EXPECT_LT((fit.mixture.components[0].mean - Vector::Ones(2)).norm(), 0.1);
}

TEST(MixtureFit, SameSeedGivesIdenticalFit) {
  const Matrix samples = draw(paper_noise(), 3000, 2);
  MixtureFitOptions options;
  options.seed = 42;
  expect_same(fit_mixture(samples, options), fit_mixture(samples, options));
}

// The cancel flag is read before every EM step: set, the fit throws Cancelled; clear, it changes
// nothing.
TEST(MixtureFit, ACancelFlagStopsTheFitAndAClearOneChangesNothing) {
  const Matrix samples = draw(paper_noise(), 3000, 2);
  MixtureFitOptions options;
  std::atomic<bool> cancel{true};
  options.cancel = &cancel;
  EXPECT_THROW(fit_mixture(samples, options), Cancelled);
  cancel = false;
  expect_same(fit_mixture(samples, options), fit_mixture(samples, MixtureFitOptions{}));
}

TEST(MixtureFit, FixedLEqualsThatLInsideTheBicSearch) {
  const Matrix samples = draw(paper_noise(), 3000, 2);
  MixtureFitOptions search;
  MixtureFitOptions fixed;
  fixed.components = 3;
  const MixtureFit searched = fit_mixture(samples, search);
  const MixtureFit three = fit_mixture(samples, fixed);
  ASSERT_EQ(three.bic_by_components.size(), 1u);
  EXPECT_EQ(three.bic_by_components[0], searched.bic_by_components[2]);
}

TEST(MixtureFit, ZeroMeanOptionGivesExactlyZeroMeans) {
  const Matrix samples = draw(paper_noise(), 5000, 9);
  MixtureFitOptions options;
  options.zero_mean = true;
  const MixtureFit fit = fit_mixture(samples, options);
  ASSERT_NO_THROW(fit.mixture.validate());
  EXPECT_EQ(fit.mixture.size(), 2u);
  for (const auto& c : fit.mixture.components) EXPECT_TRUE((c.mean.array() == 0.0).all());
  EXPECT_NEAR(fit.mixture.components[0].weight, 0.7, 0.02);
  EXPECT_NEAR(fit.mixture.components[0].covariance(0, 0), 0.01, 0.001);
  EXPECT_NEAR(fit.mixture.components[1].covariance(1, 1), 100.0, 10.0);
  // Fewer free parameters than the free-mean fit of the same data.
  const double p = static_cast<double>(mixture_parameter_count(2, 2, true));
  EXPECT_EQ(p, 7.0);
  EXPECT_NEAR(fit.bic, -2.0 * fit.log_likelihood + p * std::log(5000.0), 1e-9 * std::abs(fit.bic));
}

TEST(MixtureFit, OneDimensionalFitRecoversSeparatedComponents) {
  const GaussianMixture truth{{{0.4, Vector::Constant(1, -5.0), Matrix::Constant(1, 1, 1.0)},
                               {0.6, Vector::Constant(1, 3.0), Matrix::Constant(1, 1, 0.25)}}};
  const Matrix samples = draw(truth, 5000, 13);
  const MixtureFit fit = fit_mixture(samples, MixtureFitOptions{});
  ASSERT_NO_THROW(fit.mixture.validate());
  ASSERT_EQ(fit.mixture.size(), 2u);
  const auto& a = fit.mixture.components[0];
  const auto& b = fit.mixture.components[1];
  EXPECT_NEAR(a.weight, 0.6, 0.02);
  EXPECT_NEAR(a.mean[0], 3.0, 0.05);
  EXPECT_NEAR(a.covariance(0, 0), 0.25, 0.025);
  EXPECT_NEAR(b.weight, 0.4, 0.02);
  EXPECT_NEAR(b.mean[0], -5.0, 0.1);
  EXPECT_NEAR(b.covariance(0, 0), 1.0, 0.1);
}

TEST(MixtureFit, ThreeDimensionalFitRecoversMeansAndCorrelatedCovariance) {
  Matrix R1(3, 3), R2(3, 3);
  R1 << 2.0, 0.8, 0.3, 0.8, 1.0, -0.4, 0.3, -0.4, 1.5;
  R2 << 0.5, -0.2, 0.0, -0.2, 0.3, 0.1, 0.0, 0.1, 0.4;
  Vector m1(3), m2(3);
  m1 << 1.0, -2.0, 0.5;
  m2 << 8.0, 4.0, -6.0;
  const GaussianMixture truth{{{0.65, m1, R1}, {0.35, m2, R2}}};
  const Matrix samples = draw(truth, 8000, 17);
  MixtureFitOptions options;
  options.components = 2;
  const MixtureFit fit = fit_mixture(samples, options);
  ASSERT_NO_THROW(fit.mixture.validate());
  const auto& a = fit.mixture.components[0];
  const auto& b = fit.mixture.components[1];
  EXPECT_NEAR(a.weight, 0.65, 0.02);
  EXPECT_LT((a.mean - m1).norm(), 0.1);
  EXPECT_LT((b.mean - m2).norm(), 0.05);
  EXPECT_LT((a.covariance - R1).cwiseAbs().maxCoeff(), 0.15);
  EXPECT_LT((b.covariance - R2).cwiseAbs().maxCoeff(), 0.04);
  // BIC also finds two components here.
  EXPECT_EQ(fit_mixture(samples, MixtureFitOptions{}).mixture.size(), 2u);
}

TEST(MixtureFit, ComponentsAreOrderedByDescendingWeight) {
  const GaussianMixture truth{{{0.2, Vector::Constant(1, 0.0), Matrix::Constant(1, 1, 1.0)},
                               {0.5, Vector::Constant(1, 20.0), Matrix::Constant(1, 1, 1.0)},
                               {0.3, Vector::Constant(1, -20.0), Matrix::Constant(1, 1, 1.0)}}};
  MixtureFitOptions options;
  options.components = 3;
  const MixtureFit fit = fit_mixture(draw(truth, 3000, 19), options);
  ASSERT_EQ(fit.mixture.size(), 3u);
  EXPECT_NEAR(fit.mixture.components[0].mean[0], 20.0, 0.2);
  EXPECT_NEAR(fit.mixture.components[1].mean[0], -20.0, 0.2);
  EXPECT_NEAR(fit.mixture.components[2].mean[0], 0.0, 0.2);
  for (std::size_t l = 1; l < 3; ++l)
    EXPECT_GE(fit.mixture.components[l - 1].weight, fit.mixture.components[l].weight);
}

TEST(MixtureFit, RecoversSmallVarianceWithinLargeSpread) {
  // The floor is relative to the data's variance (~30 here) and must not swamp a 0.01 component.
  const Matrix samples = draw(paper_noise(), 10000, 23);
  MixtureFitOptions options;
  options.components = 2;
  options.covariance_floor = 1e-6;
  const MixtureFit fit = fit_mixture(samples, options);
  EXPECT_NEAR(fit.mixture.components[0].covariance(0, 0), 0.01, 0.001);
}

// The floor is per axis: a range of spread 1e3 beside a bearing of spread 1e-3 (variances 1e6 and
// 1e-6) fits each as it is; a floor from the mean variance would add 5e-4 to the bearing's.
TEST(MixtureFit, AxesInDifferentUnitsKeepTheirOwnSpread) {
  Matrix R = Matrix::Zero(2, 2);
  R.diagonal() << 1e6, 1e-6;
  const Matrix samples = draw(GaussianMixture::single(Vector::Zero(2), R), 5000, 17);
  const MixtureFit fit = fit_mixture(samples, with_components(1));
  // One component's fit is the sample covariance, plus the floor: 1e-9 of each axis's own variance.
  const Matrix centred = samples.rowwise() - samples.colwise().mean();
  const Matrix S = centred.transpose() * centred / static_cast<double>(samples.rows());
  for (Eigen::Index a = 0; a < 2; ++a)
    EXPECT_NEAR(fit.mixture.components[0].covariance(a, a), S(a, a), 1e-8 * S(a, a)) << "axis " << a;
  EXPECT_NEAR(S(1, 1), 1e-6, 0.1e-6);
}

TEST(MixtureFit, DegenerateSamplesGiveValidMixtures) {
  // Three distinct values, four components asked for: some component has no support of its own.
  Matrix samples(30, 1);
  for (Eigen::Index n = 0; n < 30; ++n) samples(n, 0) = static_cast<double>(n % 3);
  MixtureFitOptions options;
  options.components = 4;
  const MixtureFit fit = fit_mixture(samples, options);
  ASSERT_NO_THROW(fit.mixture.validate());
  EXPECT_TRUE(std::isfinite(fit.log_likelihood));
  EXPECT_TRUE(std::isfinite(fit.bic));
  EXPECT_LE(fit.mixture.size(), 4u);
  ASSERT_EQ(fit.kept_by_components.size(), 1u);
  EXPECT_EQ(fit.kept_by_components[0], fit.mixture.size());

  // One axis without spread: its variance is the floor relative to the other axis's.
  Matrix flat(40, 2);
  for (Eigen::Index n = 0; n < 40; ++n) flat.row(n) << static_cast<double>(n % 5), 3.0;
  const MixtureFit line = fit_mixture(flat, with_components(1));
  ASSERT_NO_THROW(line.mixture.validate());
  EXPECT_EQ(line.mixture.components[0].mean[1], 3.0);
  // The floor is 1e-9 times the mean variance of the axes (2 on the first, 0 on the second).
  EXPECT_NEAR(line.mixture.components[0].covariance(1, 1), 1e-9 * (2.0 + 0.0) / 2.0, 1e-15);
  EXPECT_TRUE(std::isfinite(line.log_likelihood));
}

// Regression: samples all equal (0.1, whose mean is not exactly 0.1) seemed to spread by a
// rounding step, and gave exit 0 with a log-likelihood of -1.3e10 for one of +8392 and, from 2000
// samples, three identical components. No Gaussian fits a point: it is an error.
TEST(MixtureFit, SamplesWithoutSpreadAreAClearError) {
  for (const double value : {0.1, 3.0, 5e6, 1e30, 1e-50}) {
    for (const bool zero_mean : {false, true}) {
      if (zero_mean && value != 0.1) continue;
      MixtureFitOptions options;
      options.zero_mean = zero_mean;
      const Matrix same = Matrix::Constant(100, 2, zero_mean ? 0.0 : value);
      try {
        fit_mixture(same, options);
        FAIL() << "a point was fitted: " << value;
      } catch (const InvalidArgument& e) {
        EXPECT_NE(std::string(e.what()).find("no spread"), std::string::npos) << e.what();
      }
    }
  }
}

// Regression: EM worked on the raw samples, whose whitened residuals lose the digits of x / sigma:
// the paper's noise offset by 1e12 fitted 12 nats below the fit of the same samples about 0, and
// by 1e14 its core of variance 0.01 came out as 6.4. The fit is about the samples' mean now.
TEST(MixtureFit, AnOffsetMovesOnlyTheMeans) {
  const Matrix samples = draw(paper_noise(), 5000, 17);
  const MixtureFit about_zero = fit_mixture(samples, with_components(2));
  for (const double offset : {5e6, 1e12, 1e14}) {
    const Matrix shifted = samples.array() + offset;
    const MixtureFit fit = fit_mixture(shifted, with_components(2));
    ASSERT_EQ(fit.mixture.size(), 2u);
    EXPECT_TRUE(fit.converged) << offset;
    // The shifted samples keep their values only to a rounding step of the offset.
    const double step = offset * std::numeric_limits<double>::epsilon();
    for (std::size_t l = 0; l < 2; ++l) {
      const auto& a = fit.mixture.components[l];
      const auto& b = about_zero.mixture.components[l];
      EXPECT_NEAR(a.weight, b.weight, 1e-3) << offset;
      EXPECT_NEAR(a.covariance(0, 0) / b.covariance(0, 0), 1.0, 1e-3 + 10.0 * step / b.covariance(0, 0))
          << offset;
      EXPECT_NEAR(a.mean[0] - offset, b.mean[0], 1e-3 + 10.0 * step) << offset;
    }
    // Its log-likelihood is the samples' under the returned mixture where the returned means can
    // hold the fit's to far below the core's sigma of 0.1 (at 5e6 a rounding step is 1e-9; at 1e14
    // it is 0.016, and the means themselves move the log-likelihood).
    if (offset < 1e7) {
      const double ll = sample_log_likelihood(fit.mixture, shifted);
      EXPECT_NEAR(fit.log_likelihood, ll, 1e-9 * std::abs(ll)) << offset;
    }
  }
}

// Regression: samples below the normal doubles were scaled by 2^-e, which itself overflows for e
// below -1022 (the samples became NaN, "every component lost its support"): the documented error.
TEST(MixtureFit, SubnormalSamplesAreTheTooSmallError) {
  Matrix samples(4, 1);
  samples << 1e-310, 2e-310, 3e-310, 5e-310;
  try {
    fit_mixture(samples, with_components(1));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("too small"), std::string::npos) << e.what();
  }
}

TEST(MixtureFit, RejectsBadInput) {
  Matrix samples = draw(paper_noise(), 100, 1);
  MixtureFitOptions options;
  EXPECT_NO_THROW(fit_mixture(samples, options));

  Matrix with_nan = samples;
  with_nan(17, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fit_mixture(with_nan, options), InvalidArgument);
  Matrix with_inf = samples;
  with_inf(3, 0) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(fit_mixture(with_inf, options), InvalidArgument);

  EXPECT_THROW(fit_mixture(Matrix(100, 0), options), InvalidArgument);  // d = 0
  EXPECT_THROW(fit_mixture(Matrix(0, 2), options), InvalidArgument);    // N = 0
  // A fixed L of 2 in 2-D needs at least 6 samples; BIC tries only the L the samples support
  // (11 samples: L <= 3), and even L = 1 needs d + 1 = 3.
  const MixtureFit eleven = fit_mixture(samples.topRows(11), options);
  ASSERT_EQ(eleven.bic_by_components.size(), 3u);
  EXPECT_EQ(eleven.bic_by_components.back().first, 3u);
  EXPECT_THROW(fit_mixture(samples.topRows(2), options), InvalidArgument);
  EXPECT_NO_THROW(fit_mixture(samples.topRows(3), options));
  EXPECT_NO_THROW(fit_mixture(samples.topRows(6), with_components(2)));
  EXPECT_THROW(fit_mixture(samples.topRows(5), with_components(2)), InvalidArgument);

  EXPECT_THROW(fit_mixture(samples, with_components(0)), InvalidArgument);
  MixtureFitOptions bad = options;
  bad.max_components = 0;
  EXPECT_THROW(fit_mixture(samples, bad), InvalidArgument);
  bad = options;
  bad.restarts = 0;
  EXPECT_THROW(fit_mixture(samples, bad), InvalidArgument);
  bad = options;
  bad.covariance_floor = 0.0;
  EXPECT_THROW(fit_mixture(samples, bad), InvalidArgument);
  bad = options;
  bad.tolerance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(fit_mixture(samples, bad), InvalidArgument);
  bad = options;
  bad.max_iterations = 0;
  EXPECT_THROW(fit_mixture(samples, bad), InvalidArgument);
}

// The fit is equivariant under scaling: samples 2^500 times larger and 2^500 times smaller than
// the same draw (sums of their squares overflow and underflow double) give the same weights, and
// means and covariances 2^1000 and 2^2000 apart, exactly.
TEST(MixtureFit, ExtremeMagnitudesAreFittedAsTheSameShape) {
  const Matrix samples = draw(paper_noise(), 2000, 9);
  const MixtureFit large = fit_mixture(samples * std::ldexp(1.0, 500), with_components(2));
  const MixtureFit small = fit_mixture(samples * std::ldexp(1.0, -500), with_components(2));
  ASSERT_NO_THROW(large.mixture.validate());
  ASSERT_NO_THROW(small.mixture.validate());
  ASSERT_EQ(large.mixture.size(), 2u);
  ASSERT_EQ(small.mixture.size(), 2u);
  for (std::size_t l = 0; l < 2; ++l) {
    const auto& a = large.mixture.components[l];
    const auto& b = small.mixture.components[l];
    EXPECT_EQ(a.weight, b.weight);
    EXPECT_EQ(a.mean, b.mean * std::ldexp(1.0, 1000));
    EXPECT_EQ(a.covariance, b.covariance * std::ldexp(1.0, 1000) * std::ldexp(1.0, 1000));
  }
  // Each sample's log-density differs by d log 2^1000 between the two.
  const double shift = 2000.0 * 2.0 * 1000.0 * std::log(2.0);
  EXPECT_NEAR(small.log_likelihood - large.log_likelihood, shift, 1e-9 * shift);
  // And the shape is the paper's: 0.7 of the weight on the narrow component.
  EXPECT_NEAR(large.mixture.components[0].weight, 0.7, 0.03);
  const double narrow = large.mixture.components[0].covariance(0, 0) * std::ldexp(1.0, -1000);
  EXPECT_NEAR(narrow, 0.01, 0.002);
  // Its log-likelihood is the data's under the fitted mixture, at the large scale too.
  const double ll = sample_log_likelihood(large.mixture, samples * std::ldexp(1.0, 500));
  EXPECT_NEAR(large.log_likelihood, ll, 1e-8 * std::abs(ll));
}

// Convergence is judged per sample, so the fit in other units is the same fit, scaled (judged
// relative to |logL|, which grows by N d log(unit), samples in units of 1e-20 and 1e20 stopped
// early: weights 0.508 / 0.297 / 0.195 against 0.478 / 0.333 / 0.189, 1.1 nats lower).
TEST(MixtureFit, TheFitInOtherUnitsIsTheSameFitScaled) {
  const GaussianMixture truth{{{0.5, Vector::Zero(2), Matrix::Identity(2, 2)},
                               {0.3, Vector{{0.8, 0.3}}, Vector{{1.5, 0.7}}.asDiagonal()},
                               {0.2, Vector{{-0.5, 0.6}}, Vector{{0.6, 2.0}}.asDiagonal()}}};
  const Matrix samples = draw(truth, 20000, 11);
  const MixtureFit base = fit_mixture(samples, with_components(3));
  for (const double unit : {1e-20, 1e20, 1000.0}) {
    const MixtureFit scaled = fit_mixture(samples * unit, with_components(3));
    ASSERT_EQ(scaled.mixture.size(), base.mixture.size()) << unit;
    EXPECT_EQ(scaled.converged, base.converged) << unit;
    EXPECT_NEAR(static_cast<double>(scaled.iterations), static_cast<double>(base.iterations), 1.0) << unit;
    for (std::size_t l = 0; l < base.mixture.size(); ++l) {
      EXPECT_NEAR(scaled.mixture.components[l].weight, base.mixture.components[l].weight, 1e-6) << unit;
      EXPECT_LT((scaled.mixture.components[l].mean / unit - base.mixture.components[l].mean).norm(), 1e-5)
          << unit;
    }
    const double shift = 20000.0 * 2.0 * std::log(unit);
    EXPECT_NEAR(scaled.log_likelihood + shift, base.log_likelihood, 1e-4) << unit;
  }
}

// An axis whose spread is far below the other's leaves a variance EM cannot hold: a clear error,
// InvalidArgument, never a subnormal variance returned as a fit nor another exception type (a
// subnormal Ryy passed at 1e-156; 1e80 beside 1e-80 threw std::logic_error).
TEST(MixtureFit, AnAxisFarBelowTheOtherIsAClearError) {
  const Matrix base = draw(paper_noise(), 500, 3);
  for (const auto& [x_scale, y_scale] : {std::pair{1.0, 1e-156}, std::pair{1e80, 1e-80}}) {
    Matrix samples = base;
    samples.col(0) *= x_scale;
    samples.col(1) *= y_scale;
    try {
      const MixtureFit fit = fit_mixture(samples, with_components(1));
      // A fit is returned only where every variance is a normal double.
      for (const auto& c : fit.mixture.components)
        EXPECT_GE(c.covariance.diagonal().minCoeff(), std::numeric_limits<double>::min()) << y_scale;
    } catch (const InvalidArgument& e) {
      SUCCEED() << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not InvalidArgument: " << e.what();
    }
  }
}

TEST(MixtureFit, SamplesWhoseCovarianceOverflowsAreAClearError) {
  Matrix samples(4, 1);
  samples << 1e200, 2e200, 3e200, 5e200;
  try {
    fit_mixture(samples, with_components(1));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  // Just inside double: the variance of samples near 1e150 is about 1e300.
  samples << 1e150, 2e150, 3e150, 5e150;
  const MixtureFit fit = fit_mixture(samples, with_components(1));
  ASSERT_NO_THROW(fit.mixture.validate());
  EXPECT_NEAR(fit.mixture.components[0].mean[0], 2.75e150, 1e140);
  EXPECT_NEAR(fit.mixture.components[0].covariance(0, 0), 2.1875e300, 1e292);  // plus the 1e-9 floor
  EXPECT_TRUE(std::isfinite(fit.log_likelihood));
}

// Regression: samples near 1e-200 were fitted at a power-of-two scale and scaled back to a variance
// of 0 (near 1e-160, to a subnormal one), printed as a valid fit.
TEST(MixtureFit, SamplesWhoseVarianceUnderflowsAreAClearError) {
  Matrix samples(4, 1);
  for (const double scale : {1e-200, 1e-160}) {
    samples << 1.0 * scale, 2.0 * scale, 3.0 * scale, 5.0 * scale;
    try {
      fit_mixture(samples, with_components(1));
      FAIL() << "expected InvalidArgument at scale " << scale;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("too small"), std::string::npos) << e.what();
    }
  }
  samples << 1e-150, 2e-150, 3e-150, 5e-150;  // a variance near 1e-300 is still a double
  const MixtureFit fit = fit_mixture(samples, with_components(1));
  ASSERT_NO_THROW(fit.mixture.validate());
  EXPECT_NEAR(fit.mixture.components[0].covariance(0, 0) / 2.1875e-300, 1.0, 1e-6);
}

// Regression: on one-dimensional noise shaped like the paper's (a narrow core and a wide part
// about one centre), every k-means++ restart could split the samples left and right of the centre
// and EM stayed there, so BIC chose three components. The co-centred start separates them by spread.
TEST(MixtureFit, ScaleMixtureAboutOneCentreIsFoundForEverySeedOfTheSamples) {
  const GaussianMixture noise{{{0.7, Vector::Zero(1), 0.01 * Matrix::Identity(1, 1)},
                               {0.3, Vector::Zero(1), 100.0 * Matrix::Identity(1, 1)}}};
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const Matrix samples = draw(noise, 300, seed);
    const MixtureFit fit = fit_mixture(samples, MixtureFitOptions{});
    ASSERT_EQ(fit.mixture.size(), 2u) << "samples seed " << seed;
    const auto& narrow = fit.mixture.components[0];
    const auto& wide = fit.mixture.components[1];
    EXPECT_NEAR(narrow.weight, 0.7, 0.1) << "samples seed " << seed;
    EXPECT_NEAR(narrow.covariance(0, 0), 0.01, 0.005) << "samples seed " << seed;
    EXPECT_NEAR(wide.covariance(0, 0), 100.0, 50.0) << "samples seed " << seed;
  }
}

// Regression: a zero-mean fit of two components to a narrow core (0.01) beside shifted and wide
// parts, whose second moment (about 11) the wide parts dominate. Every k-means++ restart and the
// co-centred start at 1/10 to 10 times that spread ended at a local optimum without the core
// (weights 0.87 and 0.13, 3,570 nats below the optimum on the verifier's 20,000 samples); the
// second ladder, 1/1000 to 1 times the spread, starts near the core.
TEST(MixtureFit, ZeroMeanFitFindsANarrowCoreUnderAWideSpread) {
  const Matrix I = Matrix::Identity(3, 3);
  const GaussianMixture noise{{{0.4, Vector::Zero(3), 0.01 * I},
                               {0.3, Vector{{1.0, 0.0, 0.0}}, I},
                               {0.2, Vector{{0.0, 0.0, 3.0}}, 0.1 * I},
                               {0.1, Vector::Zero(3), 100.0 * I}}};
  MixtureFitOptions options = with_components(2);
  options.zero_mean = true;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const MixtureFit fit = fit_mixture(draw(noise, 20000, seed), options);
    ASSERT_EQ(fit.mixture.size(), 2u);
    const auto& core =
        fit.mixture.components[1].covariance.trace() < fit.mixture.components[0].covariance.trace()
            ? fit.mixture.components[1]
            : fit.mixture.components[0];
    EXPECT_NEAR(core.weight, 0.4, 0.03) << "samples seed " << seed;
    EXPECT_LT(core.covariance.trace(), 0.05) << "samples seed " << seed;
  }
}

TEST(MixtureFit, ErrorMessagesNameTheProblem) {
  Matrix samples = draw(paper_noise(), 100, 1);
  samples(17, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    fit_mixture(samples, MixtureFitOptions{});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("sample 18"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace imfphd
