#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/smc_phd.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/gaussian/random.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd {
namespace {

// One target, no births, no clutter, p_D = p_S = 1: the PHD is then the Bayes posterior of the
// single target, so the particle estimate must follow the Kalman filter.
TrackingModel kalman_case_model(const Matrix& R) {
  TrackingModel model = paper_scenario().model;
  model.birth.components.clear();
  model.motion.p_S = 1.0;
  model.measurement.p_D = 1.0;
  model.measurement.noise = GaussianMixture::single(Vector::Zero(R.rows()), R);
  model.clutter.rate = 0.0;
  return model;
}

// A constant-velocity model with one position coordinate: runs the dynamic-size path.
TrackingModel one_dimensional_model() {
  TrackingModel model;
  model.motion.F = Matrix{{1.0, 1.0}, {0.0, 1.0}};
  model.motion.Q = Vector{{0.01, 0.1}}.asDiagonal();
  model.motion.p_S = 1.0;
  model.measurement.H = Matrix{{1.0, 0.0}};
  model.measurement.p_D = 1.0;
  model.measurement.noise = GaussianMixture::single(Vector::Zero(1), Matrix::Identity(1, 1));
  model.clutter.rate = 0.0;
  model.clutter.region.boxes = {Box{Vector{{-1000.0}}, Vector{{1000.0}}}};
  return model;
}

ParticleSet gaussian_particles(const Vector& m, const Matrix& P, double mass, std::size_t n, Rng& rng) {
  const Matrix L = P.llt().matrixL();
  ParticleSet p;
  p.x.resize(m.size(), static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < p.x.cols(); ++i) p.x.col(i) = sample_gaussian(rng, m, L);
  p.w.assign(n, mass / static_cast<double>(n));
  return p;
}

// Runs the particle filter and a Kalman filter side by side on one target's measurements and
// checks the extracted estimate against the Kalman mean. Tolerance: 0.1 posterior standard
// deviations per coordinate plus 0.02 (absolute); with 20000 resampled particles over 10 scans
// the observed Monte Carlo errors stay below 0.05 posterior standard deviations.
void expect_matches_kalman(const TrackingModel& base, const Vector& m0, const Matrix& P0) {
  TrackingModel model = base;
  const std::size_t N = 20000;
  model.smc.particles_per_target = N;
  model.smc.seed = 5;
  auto filter = make_smc_phd_filter(model);
  Rng rng(17);
  filter->set_particles(gaussian_particles(m0, P0, 1.0, N, rng));

  const Matrix& F = model.motion.F;
  const Matrix& Q = model.motion.Q;
  const Matrix& H = model.measurement.H;
  const Matrix& R = model.measurement.noise.components[0].covariance;
  const Matrix R_root = R.llt().matrixL();
  Vector m = m0, truth = m0;
  Matrix P = P0;
  for (int k = 1; k <= 10; ++k) {
    truth = F * truth;
    const MeasurementSet Z = sample_gaussian(rng, H * truth, R_root);
    m = F * m;
    P = F * P * F.transpose() + Q;
    const Matrix S = H * P * H.transpose() + R;
    const Matrix K = P * H.transpose() * S.inverse();
    m += K * (Z.col(0) - H * m);
    P = (Matrix::Identity(P.rows(), P.cols()) - K * H) * P;

    filter->predict();
    filter->update(Z);
    EXPECT_NEAR(filter->expected_target_count(), 1.0, 1e-9) << "scan " << k;
    const auto estimates = filter->extract();
    ASSERT_EQ(estimates.size(), 1u) << "scan " << k;
    EXPECT_NEAR(estimates[0].w, 1.0, 1e-9);
    for (Eigen::Index i = 0; i < m.size(); ++i)
      EXPECT_NEAR(estimates[0].x[i], m[i], 0.1 * std::sqrt(P(i, i)) + 0.02)
          << "scan " << k << " coordinate " << i;
    filter->reduce();
    EXPECT_EQ(filter->size(), N);
  }
}

TEST(SmcPhd, SingleTargetEstimateMatchesKalmanFilter) {
  const TrackingModel model = kalman_case_model(Matrix::Identity(2, 2));
  expect_matches_kalman(model, Vector{{20.0, 1.0, 30.0, -0.5}}, Vector{{4.0, 1.0, 4.0, 1.0}}.asDiagonal());
}

TEST(SmcPhd, DynamicSizePathMatchesKalmanFilter) {
  expect_matches_kalman(one_dimensional_model(), Vector{{5.0, 1.0}}, Vector{{4.0, 1.0}}.asDiagonal());
}

// Mixture likelihood: one update of a Gaussian prior under a two-model noise with a non-zero
// mean; the exact posterior is the mixture-likelihood GM-PHD's (ALGORITHMS.md section 4).
TEST(SmcPhd, MixtureLikelihoodUpdateMatchesExactGaussianMixturePosterior) {
  TrackingModel model = kalman_case_model(Matrix::Identity(2, 2));
  model.measurement.noise.components = {{0.7, Vector::Zero(2), Matrix::Identity(2, 2)},
                                        {0.3, Vector{{3.0, 0.0}}, 9.0 * Matrix::Identity(2, 2)}};
  model.gating.enabled = false;
  model.reduction.prune_threshold = 0.0;
  const Vector m0{{50.0, 1.0, 50.0, 0.0}};
  const Matrix P0 = Vector{{9.0, 1.0, 9.0, 1.0}}.asDiagonal();
  MeasurementSet Z(2, 1);
  Z << 54.0, 49.0;

  auto gm = make_gm_filter(FilterKind::kMixtureGmPhd, model);
  IntensityComponent prior;
  prior.w = 1.0;
  prior.m = m0;
  prior.P = P0;
  gm->set_intensity({prior});
  gm->update(Z);
  Vector exact = Vector::Zero(4);
  double mass = 0.0;
  for (const auto& c : gm->intensity()) {
    exact += c.w * c.m;
    mass += c.w;
  }
  exact /= mass;

  const std::size_t N = 200000;
  model.smc.particles_per_target = N;
  auto smc = make_smc_phd_filter(model);
  Rng rng(3);
  smc->set_particles(gaussian_particles(m0, P0, 1.0, N, rng));
  smc->update(Z);
  const auto estimates = smc->extract();
  ASSERT_EQ(estimates.size(), 1u);
  // Tolerance 0.1 (observed Monte Carlo errors with 200000 particles are below 0.02).
  for (Eigen::Index i = 0; i < 4; ++i) EXPECT_NEAR(estimates[0].x[i], exact[i], 0.1) << "coordinate " << i;
  EXPECT_NEAR(smc->expected_target_count(), 1.0, 1e-12);
  // The test can tell the mixture from its first model alone: that Kalman answer is far off.
  const Matrix& H = model.measurement.H;
  const Matrix S = H * P0 * H.transpose() + Matrix::Identity(2, 2);
  const Vector first_model_only = m0 + P0 * H.transpose() * S.inverse() * (Z.col(0) - H * m0);
  EXPECT_GT((first_model_only - exact).norm(), 0.5);
}

TEST(SmcPhd, TotalMassTracksTargetCountFromBirth) {
  // One target starting on a birth component, Gaussian noise sigma = 1, no clutter.
  TrackingModel model = paper_scenario().model;
  model.birth.components.resize(1);
  model.measurement.noise = GaussianMixture::single(Vector::Zero(2), Matrix::Identity(2, 2));
  model.clutter.rate = 0.0;
  model.smc.particles_per_target = 2000;
  model.smc.birth_particles_per_component = 1000;
  auto filter = make_filter(FilterKind::kSmcPhd, model);
  Rng rng(8);
  Vector truth{{20.0, 1.5, 20.0, 1.0}};
  for (int k = 1; k <= 20; ++k) {
    if (k > 1) truth = model.motion.F * truth;
    MeasurementSet Z(2, 0);
    if (uniform01(rng) < model.measurement.p_D)
      Z = model.measurement.H * truth + Vector{{standard_normal(rng), standard_normal(rng)}};
    const auto estimates = filter->step(Z);
    // Without clutter a scan without detection leaves only (1 - p_D) of the mass (the PHD's
    // known reaction to a missed detection), so the count is checked on detected scans.
    if (k < 5 || Z.cols() == 0) continue;
    // Expected target count 1; the mass is 1 plus the birth and missed-detection terms.
    EXPECT_GT(filter->expected_target_count(), 0.9) << "scan " << k;
    EXPECT_LT(filter->expected_target_count(), 1.2) << "scan " << k;
    ASSERT_EQ(estimates.size(), 1u) << "scan " << k;
    EXPECT_LT((model.measurement.H * (estimates[0].x - truth)).norm(), 2.0) << "scan " << k;
    EXPECT_NE(estimates[0].label, kNoLabel);
  }
}

// Probability that N(mean, sd^2) falls in [lo, hi].
double normal_interval(double mean, double sd, double lo, double hi) {
  return 0.5 *
         (std::erf((hi - mean) / (sd * std::sqrt(2.0))) - std::erf((lo - mean) / (sd * std::sqrt(2.0))));
}

TEST(SmcPhd, BirthProposalKeepsBirthIntensity) {
  // The paper's birth intensity and peaked mixture noise: one measurement 3 / -2 away from
  // birth component 1's mean (gated), one near component 2, one far from every component.
  TrackingModel model = paper_scenario().model;
  model.smc.birth_particles_per_component = 500;
  MeasurementSet Z(2, 3);
  Z << 23.0, 181.0, 100.0, 18.0, 31.0, 120.0;
  const double half = 0.2;  // the box A = z_1 +- 0.2 in position, where the prior rarely lands
  const auto in_box = [&](const auto& x) {
    return std::abs(x[0] - Z(0, 0)) < half && std::abs(x[2] - Z(1, 0)) < half;
  };

  // Per draw: total mass, weighted mean (state), mass in A.
  const int draws = 400;
  std::vector<double> mass(draws), box(draws);
  std::vector<Vector> first_moment(draws);
  double box_particle_fraction = 0.0;
  Rng rng(21);
  for (int d = 0; d < draws; ++d) {
    const ParticleSet p = draw_birth_particles(model, Z, rng);
    ASSERT_EQ(p.size(), 4u * 500u);
    first_moment[d] = Vector::Zero(4);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto x = p.x.col(static_cast<Eigen::Index>(i));
      mass[d] += p.w[i];
      first_moment[d] += p.w[i] * x;
      if (in_box(x)) {
        box[d] += p.w[i];
        box_particle_fraction += 1.0 / static_cast<double>(p.size() * draws);
      }
    }
  }
  const auto mean_and_error = [&](const std::vector<double>& v) {
    double mean = 0.0, var = 0.0;
    for (double x : v) mean += x / draws;
    for (double x : v) var += (x - mean) * (x - mean) / (draws - 1);
    return std::pair{mean, std::sqrt(var / draws)};
  };

  // Tolerance: 4 standard errors of the mean over the draws (and the relative bounds below).
  const double true_mass = model.birth.mass();
  const auto [m_mass, se_mass] = mean_and_error(mass);
  EXPECT_NEAR(m_mass, true_mass, 4.0 * se_mass);
  EXPECT_NEAR(m_mass, true_mass, 0.01 * true_mass);

  Vector true_moment = Vector::Zero(4);
  for (const auto& b : model.birth.components) true_moment += b.weight * b.mean;
  for (Eigen::Index i = 0; i < 4; ++i) {
    std::vector<double> coordinate(draws);
    for (int d = 0; d < draws; ++d) coordinate[d] = first_moment[d][i];
    const auto [m_c, se_c] = mean_and_error(coordinate);
    EXPECT_NEAR(m_c, true_moment[i], 4.0 * se_c + 1e-9) << "coordinate " << i;
    // Weighted mean of the births against the birth mixture's mean, in units of the birth sigma (10).
    EXPECT_NEAR(m_c / m_mass, true_moment[i] / true_mass, 0.5) << "coordinate " << i;
  }

  // gamma(A): only component 1 contributes noticeably (the others are >= 8 sigma away).
  double true_box = 0.0;
  for (const auto& b : model.birth.components)
    true_box += b.weight *
                normal_interval(b.mean[0], std::sqrt(b.covariance(0, 0)), Z(0, 0) - half, Z(0, 0) + half) *
                normal_interval(b.mean[2], std::sqrt(b.covariance(2, 2)), Z(1, 0) - half, Z(1, 0) + half);
  const auto [m_box, se_box] = mean_and_error(box);
  EXPECT_NEAR(m_box, true_box, 4.0 * se_box);
  EXPECT_NEAR(m_box, true_box, 0.05 * true_box);
  // The proposal is what makes this estimable: far more particles land in A than the prior's
  // share gamma(A) / |gamma| (about 4e-4) would put there.
  EXPECT_GT(box_particle_fraction, 100.0 * true_box / true_mass);
}

TEST(SmcPhd, ResamplingKeepsTotalMassAndCopiesEachParticleFloorOrCeil) {
  TrackingModel model = paper_scenario().model;
  model.smc.particles_per_target = 100;
  auto filter = make_smc_phd_filter(model);
  Rng rng(4);
  const std::size_t n = 1000;
  ParticleSet p;
  p.x = Matrix::Zero(4, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    p.w.push_back(std::pow(uniform01(rng), 3.0));
    p.label.push_back(static_cast<Label>(i));
  }
  const double W0 = p.mass();
  for (auto& w : p.w) w *= 2.7 / W0;
  const double W = p.mass();
  filter->set_particles(p);
  filter->reduce();
  const std::size_t expected = static_cast<std::size_t>(std::ceil(100.0 * W));
  ASSERT_EQ(filter->size(), expected);
  EXPECT_NEAR(filter->expected_target_count(), W, 1e-12 * W);
  const ParticleSet out = filter->particles();
  std::vector<int> copies(n, 0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_DOUBLE_EQ(out.w[i], W / static_cast<double>(expected));
    ++copies[static_cast<std::size_t>(out.label[i])];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double share = static_cast<double>(expected) * p.w[i] / W;
    EXPECT_GE(copies[i], static_cast<int>(std::floor(share - 1e-9))) << i;
    EXPECT_LE(copies[i], static_cast<int>(std::ceil(share + 1e-9))) << i;
  }

  // The cap N_max.
  model.smc.max_particles = 50;
  auto capped = make_smc_phd_filter(model);
  capped->set_particles(p);
  capped->reduce();
  EXPECT_EQ(capped->size(), 50u);
  EXPECT_NEAR(capped->expected_target_count(), W, 1e-12 * W);
}

TEST(SmcPhd, NoNanWhenEveryLikelihoodUnderflows) {
  for (double clutter_rate : {10.0, 0.0}) {
    TrackingModel model = kalman_case_model(1e-10 * Matrix::Identity(2, 2));
    model.measurement.p_D = 0.9;
    model.clutter.rate = clutter_rate;
    model.smc.particles_per_target = 500;
    auto filter = make_smc_phd_filter(model);
    Rng rng(2);
    filter->set_particles(gaussian_particles(Vector::Zero(4), Matrix::Identity(4, 4), 1.0, 500, rng));
    MeasurementSet Z(2, 1);
    Z << 1e6, -1e6;
    filter->update(Z);
    for (double w : filter->particles().w) ASSERT_TRUE(std::isfinite(w));
    if (clutter_rate > 0.0) {
      EXPECT_NEAR(filter->expected_target_count(), 0.1, 1e-12) << "only the missed-detection mass remains";
      EXPECT_TRUE(filter->extract().empty());
    } else {
      // Without clutter the measurement must be explained: all of W_z = 1 goes to the nearest particle.
      EXPECT_NEAR(filter->expected_target_count(), 1.1, 1e-12);
      const auto estimates = filter->extract();
      ASSERT_EQ(estimates.size(), 1u);
      EXPECT_TRUE(estimates[0].x.allFinite());
    }
    filter->reduce();
    EXPECT_TRUE(std::isfinite(filter->expected_target_count()));
  }
}

// The likelihoods' scale is the largest weighted term: a particle without weight sitting on the
// measurement set it, every weighted likelihood (e^-1250 of it here) fell below the skip bound,
// and the measurement counted for nothing (w_B stayed 0.1, with no estimate).
TEST(SmcPhd, AParticleWithoutWeightDoesNotHideAMeasurement) {
  TrackingModel model = kalman_case_model(0.01 * Matrix::Identity(2, 2));
  model.measurement.p_D = 0.9;
  auto filter = make_smc_phd_filter(model);
  ParticleSet p;
  p.x = Matrix::Zero(4, 2);
  p.x(0, 1) = 5.0;  // B, 5 from the measurement; A, without weight, on it
  p.w = {0.0, 1.0};
  filter->set_particles(p);
  MeasurementSet Z(2, 1);
  Z << 0.0, 0.0;
  filter->update(Z);
  // No clutter: B explains the measurement, w_B = (1 - p_D) + p_D g / (p_D g) = 1.1.
  EXPECT_EQ(filter->particles().w[0], 0.0);
  EXPECT_NEAR(filter->particles().w[1], 1.1, 1e-12);
  const auto estimates = filter->extract();
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_NEAR(estimates[0].x[0], 5.0, 1e-12);
}

TrackingModel small_paper_model(std::uint64_t seed) {
  TrackingModel model = paper_scenario().model;
  model.smc.particles_per_target = 300;
  model.smc.birth_particles_per_component = 300;
  model.smc.seed = seed;
  model.clutter.rate = 1.0;  // lets the few particles initiate tracks within a few scans
  return model;
}

MeasurementSet paper_like_scan(Rng& rng, int k) {
  // Two targets from the paper plus a few clutter points.
  MeasurementSet Z(2, 5);
  Z.col(0) = Vector{{20.0 + 1.5 * (k - 1), 20.0 + 1.0 * (k - 1)}} +
             0.1 * Vector{{standard_normal(rng), standard_normal(rng)}};
  Z.col(1) = Vector{{180.0 - 1.0 * (k - 1), 30.0 + 1.4 * (k - 1)}} +
             0.1 * Vector{{standard_normal(rng), standard_normal(rng)}};
  for (Eigen::Index i = 2; i < 5; ++i) Z.col(i) = Vector{{200.0 * uniform01(rng), 200.0 * uniform01(rng)}};
  return Z;
}

void expect_same_state(const PhdFilter& a, const PhdFilter& b) {
  const ParticleSet pa = dynamic_cast<const SmcPhdFilter&>(a).particles();
  const ParticleSet pb = dynamic_cast<const SmcPhdFilter&>(b).particles();
  ASSERT_EQ(pa.size(), pb.size());
  EXPECT_EQ(pa.x, pb.x);
  EXPECT_EQ(pa.w, pb.w);
  EXPECT_EQ(pa.label, pb.label);
}

TEST(SmcPhd, SameSeedGivesSameOutput) {
  auto a = make_filter(FilterKind::kSmcPhd, small_paper_model(9));
  auto b = make_filter(FilterKind::kSmcPhd, small_paper_model(9));
  auto c = make_filter(FilterKind::kSmcPhd, small_paper_model(10));
  Rng rng(1);
  for (int k = 1; k <= 8; ++k) {
    const MeasurementSet Z = paper_like_scan(rng, k);
    const auto ea = a->step(Z);
    const auto eb = b->step(Z);
    c->step(Z);
    ASSERT_EQ(ea.size(), eb.size());
    for (std::size_t i = 0; i < ea.size(); ++i) {
      EXPECT_EQ(ea[i].x, eb[i].x);
      EXPECT_EQ(ea[i].label, eb[i].label);
    }
  }
  expect_same_state(*a, *b);
  const ParticleSet pa = dynamic_cast<const SmcPhdFilter&>(*a).particles();
  const ParticleSet pc = dynamic_cast<const SmcPhdFilter&>(*c).particles();
  EXPECT_TRUE(pa.size() != pc.size() || pa.x != pc.x) << "a different seed draws different particles";
}

TEST(SmcPhd, CloneContinuesIdentically) {
  auto a = make_filter(FilterKind::kSmcPhd, small_paper_model(3));
  Rng rng(6);
  for (int k = 1; k <= 5; ++k) a->step(paper_like_scan(rng, k));
  auto b = a->clone();
  EXPECT_EQ(b->kind(), FilterKind::kSmcPhd);
  for (int k = 6; k <= 10; ++k) {
    const MeasurementSet Z = paper_like_scan(rng, k);
    const auto ea = a->step(Z);
    const auto eb = b->step(Z);
    ASSERT_EQ(ea.size(), eb.size());
    for (std::size_t i = 0; i < ea.size(); ++i) EXPECT_EQ(ea[i].x, eb[i].x);
  }
  expect_same_state(*a, *b);
  EXPECT_GE(a->extract().size(), 1u) << "the run should have initiated a track";
}

TEST(SmcPhd, ParticlesPerTargetControlsResampledCount) {
  TrackingModel model = small_paper_model(1);
  model.smc.particles_per_target = 777;
  auto filter = make_filter(FilterKind::kSmcPhd, model);
  Rng rng(5);
  filter->step(paper_like_scan(rng, 1));
  EXPECT_EQ(filter->size(), static_cast<std::size_t>(std::ceil(777.0 * filter->expected_target_count())));
}

TEST(SmcPhd, SpawningAddsSpawnMassOnPredict) {
  TrackingModel model = kalman_case_model(Matrix::Identity(2, 2));
  model.motion.p_S = 0.9;
  model.spawns.push_back(
      {0.25, Matrix::Identity(4, 4), Vector{{5.0, 0.0, 0.0, 0.0}}, Matrix::Identity(4, 4)});
  auto filter = make_smc_phd_filter(model);
  Rng rng(7);
  filter->set_particles(gaussian_particles(Vector::Zero(4), Matrix::Identity(4, 4), 2.0, 1000, rng));
  filter->predict();
  EXPECT_EQ(filter->size(), 2000u);
  EXPECT_NEAR(filter->expected_target_count(), 2.0 * (0.9 + 0.25), 1e-12);
  const ParticleSet p = filter->particles();
  double spawned_mean = 0.0;
  for (Eigen::Index i = 1000; i < 2000; ++i) spawned_mean += p.x(0, i) / 1000.0;
  EXPECT_NEAR(spawned_mean, 5.0, 0.3);
}

// A cloud of mass 2 with one label explains two measurements 2 apart: both W_z pass the
// threshold and the majority label of both is the cloud's. The estimates must carry distinct
// labels, and the fresh one must stay with its half of the cloud on the next scan.
TEST(SmcPhd, OneScansEstimatesCarryDistinctLabelsThatPersist) {
  TrackingModel model = kalman_case_model(0.01 * Matrix::Identity(2, 2));
  model.motion.Q = 1e-4 * Matrix::Identity(4, 4);
  model.smc.particles_per_target = 4000;
  model.smc.seed = 3;
  auto filter = make_smc_phd_filter(model);
  Rng rng(11);
  ParticleSet cloud = gaussian_particles(Vector{{50.0, 0.0, 50.0, 0.0}},
                                         Vector{{1.0, 1e-4, 1.0, 1e-4}}.asDiagonal(), 2.0, 8000, rng);
  cloud.label.assign(cloud.size(), 7);
  filter->set_particles(cloud);
  const MeasurementSet Z{{49.0, 51.0}, {50.0, 50.0}};
  std::vector<Label> first;
  for (int scan = 0; scan < 3; ++scan) {
    filter->predict();
    filter->update(Z);
    const auto estimates = filter->extract();
    filter->reduce();
    ASSERT_EQ(estimates.size(), 2u) << "scan " << scan;
    EXPECT_NE(estimates[0].label, estimates[1].label) << "scan " << scan;
    // In measurement order: the estimate of the first measurement lies left of the other's.
    ASSERT_LT(estimates[0].x[0], estimates[1].x[0]);
    if (scan == 0) {
      first = {estimates[0].label, estimates[1].label};
      EXPECT_TRUE(first[0] == 7 || first[1] == 7);
    } else {
      EXPECT_EQ(estimates[0].label, first[0]) << "scan " << scan;
      EXPECT_EQ(estimates[1].label, first[1]) << "scan " << scan;
    }
  }
}

// A scan with more (particle, measurement) pairs than the filter keeps likelihoods for at once
// (it takes the measurements in blocks): the updated weights and the estimates must still be the
// PHD update's, computed here directly for every pair.
TEST(SmcPhd, AScanLargerThanOneBlockGivesTheExactUpdate) {
  TrackingModel model = kalman_case_model(Matrix::Identity(2, 2));
  model.measurement.p_D = 0.98;
  model.clutter.rate = 2000.0;  // kappa = 0.05 on the 200 x 200 region
  auto filter = make_smc_phd_filter(model);
  Rng rng(21);
  const std::vector<Vector> targets = {Vector{{40.0, 0.0, 60.0, 0.0}}, Vector{{120.0, 0.0, 150.0, 0.0}},
                                       Vector{{170.0, 0.0, 30.0, 0.0}}};
  ParticleSet p;
  p.x.resize(4, 2100);
  for (std::size_t t = 0; t < targets.size(); ++t) {
    const ParticleSet cluster =
        gaussian_particles(targets[t], Vector{{0.25, 0.01, 0.25, 0.01}}.asDiagonal(), 1.0, 700, rng);
    p.x.middleCols(static_cast<Eigen::Index>(700 * t), 700) = cluster.x;
    p.w.insert(p.w.end(), cluster.w.begin(), cluster.w.end());
  }
  p.label.assign(p.w.size(), 1);
  for (std::size_t i = 700; i < 2100; ++i) p.label[i] = i < 1400 ? 2 : 3;
  filter->set_particles(p);
  MeasurementSet Z(2, 2000);  // 4.2 million pairs
  for (Eigen::Index j = 0; j < Z.cols(); ++j)
    Z.col(j) = Vector{{200.0 * uniform01(rng), 200.0 * uniform01(rng)}};
  // The detections, spread among the clutter: the last is in the last, short block.
  const std::vector<Eigen::Index> detections = {100, 1000, 1999};
  for (std::size_t t = 0; t < targets.size(); ++t) Z.col(detections[t]) = model.measurement.H * targets[t];
  filter->update(Z);

  const double kappa = model.clutter.intensity(), pD = model.measurement.p_D;
  const Matrix R = Matrix::Identity(2, 2);
  Matrix g(p.x.cols(), Z.cols());
  for (Eigen::Index i = 0; i < g.rows(); ++i)
    for (Eigen::Index j = 0; j < g.cols(); ++j)
      g(i, j) = std::exp(log_gaussian_pdf(Z.col(j), model.measurement.H * p.x.col(i), R));
  const Vector w = Eigen::Map<const Vector>(p.w.data(), static_cast<Eigen::Index>(p.w.size()));
  const Vector D = (kappa + pD * (g.transpose() * w).array()).matrix();
  const ParticleSet updated = filter->particles();
  ASSERT_EQ(updated.size(), p.size());
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    const double expected = w[i] * (1.0 - pD + pD * (g.row(i).transpose().array() / D.array()).sum());
    EXPECT_NEAR(updated.w[static_cast<std::size_t>(i)], expected, 1e-9 * expected) << "particle " << i;
  }
  std::vector<Eigen::Index> explained;  // W_z > 0.5
  for (Eigen::Index j = 0; j < Z.cols(); ++j)
    if (pD * g.col(j).dot(w) / D[j] > 0.5) explained.push_back(j);
  const auto estimates = filter->extract();
  ASSERT_EQ(estimates.size(), explained.size());
  ASSERT_EQ(estimates.size(), targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t) {
    EXPECT_EQ(explained[t], detections[t]);
    EXPECT_LT((estimates[t].x - targets[t]).head<1>().norm(), 0.5);
    EXPECT_EQ(estimates[t].label, static_cast<Label>(t + 1));
  }
}

TEST(SmcPhd, RejectsMeasurementsOfTheWrongDimension) {
  auto filter = make_smc_phd_filter(small_paper_model(1));
  filter->predict();
  EXPECT_THROW(filter->update(MeasurementSet::Zero(3, 2)), InvalidArgument);
}

TEST(SmcPhd, RejectsNonFiniteMeasurements) {
  const TrackingModel model = small_paper_model(1);
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    MeasurementSet Z = MeasurementSet::Constant(2, 3, 50.0);
    Z(1, 1) = bad;
    auto filter = make_smc_phd_filter(model);
    filter->predict();
    try {
      filter->update(Z);
      ADD_FAILURE() << "update accepted a measurement with " << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_STREQ(e.what(), "update: measurement 2 has a non-finite coordinate");
    }
    Rng rng(1);
    EXPECT_THROW(draw_birth_particles(model, Z, rng), InvalidArgument);
  }
}

}  // namespace
}  // namespace imfphd
