// Numerical extremes in every filter, through the public interface only (make_filter, step,
// intensity): long silences, floods of clutter, coordinates near 1e9, noise covariances from
// 1e-10 to 1e10, a measurement exactly on a component's mean, identical measurements repeated,
// and absurd coordinates. After every scan: no NaN, every covariance symmetric positive definite,
// the component count within J_max (GM) or the particle cap (SMC), and the mass the update adds
// bounded by the number of measurements (each measurement contributes at most one target).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/random.hpp"
#include "imfphd/sim/scenario.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

// The paper's model with a particle budget small enough for unit tests.
TrackingModel test_model(TrackingModel model = paper_scenario().model) {
  model.smc.particles_per_target = 200;
  model.smc.birth_particles_per_component = 100;
  model.smc.max_particles = 4000;
  return model;
}

::testing::AssertionResult symmetric_positive_definite(const Matrix& P) {
  if (P.rows() != P.cols() || P.rows() == 0)
    return ::testing::AssertionFailure() << "not square: " << P.rows() << "x" << P.cols();
  if (!P.allFinite()) return ::testing::AssertionFailure() << "not finite:\n" << P;
  const double scale = P.cwiseAbs().maxCoeff();
  const double asymmetry = (P - P.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > 1e-9 * scale)
    return ::testing::AssertionFailure() << "asymmetric by " << asymmetry << ":\n" << P;
  const Eigen::LLT<Matrix> llt(0.5 * (P + P.transpose()));
  if (llt.info() != Eigen::Success) return ::testing::AssertionFailure() << "not positive definite:\n" << P;
  return ::testing::AssertionSuccess();
}

// Every invariant of the filter's state after a scan; `what` names the scan in failures.
void check_state(const PhdFilter& filter, const TrackingModel& model, const std::string& what) {
  const double mass = filter.expected_target_count();
  ASSERT_TRUE(std::isfinite(mass)) << what;
  ASSERT_GE(mass, 0.0) << what;
  for (const auto& e : filter.extract()) {
    ASSERT_TRUE(e.x.allFinite()) << what;
    ASSERT_TRUE(std::isfinite(e.w)) << what;
  }
  const auto* gm = dynamic_cast<const GmPhdFilter*>(&filter);
  if (gm == nullptr) {
    ASSERT_LE(filter.size(), model.smc.max_particles) << what;
    return;
  }
  const auto components = gm->intensity();
  ASSERT_EQ(components.size(), filter.size()) << what;
  ASSERT_LE(components.size(), model.reduction.max_components) << what << ": J_max";
  for (std::size_t i = 0; i < components.size(); ++i) {
    const auto& c = components[i];
    ASSERT_TRUE(std::isfinite(c.w) && c.w >= 0.0) << what << " component " << i << " w=" << c.w;
    ASSERT_TRUE(c.m.allFinite()) << what << " component " << i;
    ASSERT_TRUE(symmetric_positive_definite(c.P)) << what << " component " << i;
    for (const auto& u : c.models) {
      ASSERT_TRUE(std::isfinite(u.theta) && u.theta >= 0.0 && u.theta <= 1.0 + 1e-12) << what;
      ASSERT_TRUE(u.m.allFinite()) << what;
      ASSERT_TRUE(symmetric_positive_definite(u.P)) << what << " component " << i << " model";
    }
  }
}

// One scan with the checks, and the PHD update's bound: after the update the mass is at most
// |Z| (each measurement adds at most one target) plus the predicted mass (the missed-detection
// term keeps at most all of it).
void step_and_check(PhdFilter& filter, const TrackingModel& model, const MeasurementSet& Z,
                    const std::string& what) {
  filter.predict();
  const double predicted = filter.expected_target_count();
  ASSERT_TRUE(std::isfinite(predicted)) << what << " predict";
  filter.update(Z);
  const double updated = filter.expected_target_count();
  ASSERT_TRUE(std::isfinite(updated)) << what << " update";
  // SMC-PHD adds its birth particles in the update, so the birth mass is allowed on top.
  EXPECT_LE(updated, static_cast<double>(Z.cols()) + predicted + model.birth.mass() + 1e-6) << what;
  filter.reduce();
  check_state(filter, model, what);
}

MeasurementSet no_measurements() {
  return MeasurementSet(2, 0);
}

class NumericalExtremes : public ::testing::TestWithParam<FilterKind> {};

std::string kind_name(const ::testing::TestParamInfo<FilterKind>& info) {
  std::string name(filter_name(info.param));
  for (char& c : name)
    if (c == '-') c = '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(AllFilters, NumericalExtremes, ::testing::ValuesIn(all_filter_kinds()), kind_name);

TEST_P(NumericalExtremes, ThousandScansWithoutMeasurementsStayFiniteAndNearlyEmpty) {
  const TrackingModel model = test_model();
  auto filter = make_filter(GetParam(), model);
  for (int k = 1; k <= 1000; ++k) {
    step_and_check(*filter, model, no_measurements(), "scan " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  // Births 0.12 a scan, each kept only with 1 - p_D = 0.02 when undetected: the mass stays tiny.
  EXPECT_LT(filter->expected_target_count(), 0.05);
}

TEST_P(NumericalExtremes, HundredThousandClutterPointsInOneScan) {
  const Scenario scenario = paper_scenario();
  const TrackingModel model = test_model();
  const auto run = simulate_run(scenario, 11, 0);
  auto filter = make_filter(GetParam(), model);
  for (int k = 1; k <= 5; ++k)
    step_and_check(*filter, model, run.measurements.at(k), "scan " + std::to_string(k));
  Rng rng(5);
  const MeasurementSet& real = run.measurements.at(6);
  MeasurementSet flood(2, 100000 + real.cols());
  flood.leftCols(real.cols()) = real;
  for (Eigen::Index j = real.cols(); j < flood.cols(); ++j) {
    flood(0, j) = 200.0 * uniform01(rng);
    flood(1, j) = 200.0 * uniform01(rng);
  }
  step_and_check(*filter, model, flood, "flood scan");
  for (int k = 7; k <= 9; ++k)
    step_and_check(*filter, model, run.measurements.at(k), "scan " + std::to_string(k));
}

// The paper scenario shifted by `offset` in both position axes: births, clutter region, targets.
Scenario shifted_paper(double offset) {
  Scenario s = paper_scenario();
  for (auto& b : s.model.birth.components) {
    b.mean[0] += offset;
    b.mean[2] += offset;
  }
  for (auto& box : s.model.clutter.region.boxes) {
    box.lower.array() += offset;
    box.upper.array() += offset;
  }
  for (auto& t : s.targets) {
    t.initial_state[0] += offset;
    t.initial_state[2] += offset;
  }
  s.model = test_model(s.model);
  return s;
}

TEST_P(NumericalExtremes, CoordinatesNearOneBillionTrackLikeCoordinatesNearZero) {
  const Scenario near = shifted_paper(0.0), far = shifted_paper(1e9);
  // The same random draws: the far run's measurements are the near ones shifted (up to rounding).
  const auto near_run = simulate_run(near, 3, 0), far_run = simulate_run(far, 3, 0);
  auto a = make_filter(GetParam(), near.model), b = make_filter(GetParam(), far.model);
  for (int k = 1; k <= 40; ++k) {
    step_and_check(*a, near.model, near_run.measurements.at(k), "near scan " + std::to_string(k));
    step_and_check(*b, far.model, far_run.measurements.at(k), "far scan " + std::to_string(k));
    if (HasFatalFailure()) return;
    EXPECT_NEAR(b->expected_target_count(), a->expected_target_count(), 0.25) << "scan " << k;
  }
  auto near_est = a->extract(), far_est = b->extract();
  ASSERT_EQ(far_est.size(), near_est.size());
  // Particles are resampled from slightly different weights, so only the GM filters' estimates
  // are compared one by one: the far ones are the near ones shifted by 1e9.
  if (GetParam() == FilterKind::kSmcPhd) return;
  const auto by_px = [](const TargetEstimate& l, const TargetEstimate& r) { return l.x[0] < r.x[0]; };
  std::sort(near_est.begin(), near_est.end(), by_px);
  std::sort(far_est.begin(), far_est.end(), by_px);
  for (std::size_t i = 0; i < near_est.size(); ++i) {
    EXPECT_NEAR(far_est[i].x[0] - 1e9, near_est[i].x[0], 1e-3) << i;
    EXPECT_NEAR(far_est[i].x[2] - 1e9, near_est[i].x[2], 1e-3) << i;
    EXPECT_NEAR(far_est[i].x[1], near_est[i].x[1], 1e-3) << i;
  }
}

TEST_P(NumericalExtremes, MeasurementsFarOutsideTheModelAreHarmless) {
  const TrackingModel model = test_model();
  auto filter = make_filter(GetParam(), model);
  // Each scan's points span at most 2e300 (a spread beyond DBL_MAX is the next test).
  const double values[] = {1e9, -1e9, 1e154, 1e300, -1e300, std::numeric_limits<double>::denorm_min()};
  int k = 0;
  for (const double v : values) {
    MeasurementSet Z(2, 3);
    Z << v, v, 100.0, v, -v, 100.0;
    step_and_check(*filter, model, Z, "value " + std::to_string(v) + " scan " + std::to_string(++k));
    if (HasFatalFailure()) return;
  }
}

// Regression: when one scan holds DBL_MAX and -DBL_MAX (both finite, both accepted by the CSV
// reader) the grid index's extent hi - lo overflowed to infinity, inf / inf = NaN was cast to
// size_t and the cell-doubling loop never ended: update() hung. The scan runs in a child process
// with a 10 s alarm so a relapse fails this test instead of hanging the suite.
// Runs in the death-test child: exit 0 when the scan completes with a finite mass.
[[noreturn]] void step_on_a_scan_spanning_more_than_dbl_max(FilterKind kind) {
  ::alarm(10);
  const TrackingModel model = test_model();
  const double huge = std::numeric_limits<double>::max();
  auto filter = make_filter(kind, model);
  MeasurementSet Z(2, 3);
  Z << huge, huge, 100.0, huge, -huge, 100.0;
  filter->step(Z);
  std::exit(std::isfinite(filter->expected_target_count()) ? 0 : 3);
}

TEST_P(NumericalExtremes, MeasurementsSpanningMoreThanDblMaxDoNotHang) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(step_on_a_scan_spanning_more_than_dbl_max(GetParam()), ::testing::ExitedWithCode(0), "")
      << "BUG: a scan holding DBL_MAX and -DBL_MAX hangs (or breaks) the update";
}

// Regression: a region 1e-200 wide is valid, but its volume underflows to 0, so kappa = rate / |V| was
// inf (NaN with rate 0). log kappa = inf gave the Gaussian-mixture filters infinite weights (track
// failed writing est.csv), and NaN made SMC-PHD drop every particle. Without clutter kappa is 0 on
// any region, so the tiny region then tracks exactly like the paper's.
TEST_P(NumericalExtremes, RegionTooSmallForItsVolumeToBeADouble) {
  for (const double rate : {10.0, 0.0}) {
    Scenario tiny = paper_scenario();
    tiny.model = test_model(tiny.model);
    tiny.model.clutter.rate = rate;
    tiny.model.clutter.region.boxes = {Box{Vector{{0.0, 0.0}}, Vector{{1e-200, 1e-200}}}};
    Scenario paper = tiny;
    paper.model.clutter.region = paper_scenario().model.clutter.region;
    const auto run = simulate_run(tiny, 9, 0);
    auto a = make_filter(GetParam(), tiny.model), b = make_filter(GetParam(), paper.model);
    const std::string what = "rate " + std::to_string(rate) + " scan ";
    for (int k = 1; k <= 30; ++k) {
      step_and_check(*a, tiny.model, run.measurements.at(k), what + std::to_string(k));
      if (HasFatalFailure()) return;
      if (rate > 0.0) continue;
      b->step(run.measurements.at(k));
      const auto ea = a->extract(), eb = b->extract();
      ASSERT_EQ(ea.size(), eb.size()) << what << k;
      for (std::size_t i = 0; i < ea.size(); ++i) {
        EXPECT_TRUE(ea[i].x == eb[i].x)
            << what << k << ": " << ea[i].x.transpose() << " vs " << eb[i].x.transpose();
      }
    }
    if (rate == 0.0) {
      EXPECT_GT(a->extract().size(), 0u) << "no clutter: the targets should be tracked";
    }
  }
}

// Measurement noise scaled to s R for each component; the scenario's measurements use it too.
TEST_P(NumericalExtremes, NoiseCovariancesFromTenToTheMinusTenToTenToTheTen) {
  GaussianMixture spread;  // both ends of the range in one mixture
  spread.components = {{0.7, Vector::Zero(2), 1e-10 * Matrix::Identity(2, 2)},
                       {0.3, Vector::Zero(2), 1e10 * Matrix::Identity(2, 2)}};
  std::vector<std::pair<std::string, GaussianMixture>> noises;
  for (const double s : {1e-10, 1e-5, 1.0, 1e5, 1e10})
    noises.emplace_back("single " + std::to_string(s),
                        GaussianMixture::single(Vector::Zero(2), s * Matrix::Identity(2, 2)));
  noises.emplace_back("1e-10 and 1e10", spread);
  for (const auto& [name, noise] : noises) {
    Scenario scenario = paper_scenario();
    scenario.model.measurement.noise = noise;
    scenario.model = test_model(scenario.model);
    const auto run = simulate_run(scenario, 17, 0);
    auto filter = make_filter(GetParam(), scenario.model);
    for (int k = 1; k <= 25; ++k) {
      step_and_check(*filter, scenario.model, run.measurements.at(k), name + " scan " + std::to_string(k));
      if (HasFatalFailure()) return;
    }
  }
}

TEST_P(NumericalExtremes, MeasurementExactlyOnTheBirthMeansAndRepeated) {
  const TrackingModel model = test_model();
  const auto& births = model.birth.components;
  MeasurementSet Z(2, static_cast<Eigen::Index>(births.size()));
  for (std::size_t b = 0; b < births.size(); ++b)
    Z.col(static_cast<Eigen::Index>(b)) = model.measurement.H * births[b].mean;
  // Identical measurements: every birth mean 25 times in each scan, for 15 scans.
  MeasurementSet repeated(2, 25 * Z.cols());
  for (int r = 0; r < 25; ++r) repeated.middleCols(r * Z.cols(), Z.cols()) = Z;
  auto filter = make_filter(GetParam(), model);
  for (int k = 1; k <= 15; ++k) {
    step_and_check(*filter, model, k <= 5 ? Z : repeated, "scan " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
}

// A step refused for a bad measurement leaves the filter as it was: it used to predict first, so
// a caller retrying with the cleaned scan predicted twice.
TEST_P(NumericalExtremes, ARefusedStepChangesNothing) {
  const TrackingModel model = test_model();
  const auto& births = model.birth.components;
  MeasurementSet Z(2, static_cast<Eigen::Index>(births.size()));
  for (std::size_t b = 0; b < births.size(); ++b)
    Z.col(static_cast<Eigen::Index>(b)) = model.measurement.H * births[b].mean;
  auto filter = make_filter(GetParam(), model);
  for (int k = 1; k <= 5; ++k) filter->step(Z);
  const auto untouched = filter->clone();
  MeasurementSet bad = Z;
  bad(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(filter->step(bad), InvalidArgument);
  EXPECT_THROW(filter->step(MeasurementSet::Zero(3, 2)), InvalidArgument);
  EXPECT_EQ(filter->size(), untouched->size());
  EXPECT_EQ(filter->expected_target_count(), untouched->expected_target_count());
  const auto after = filter->step(Z);
  const auto expected = untouched->step(Z);
  ASSERT_EQ(after.size(), expected.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].x, expected[i].x);
    EXPECT_EQ(after[i].label, expected[i].label);
  }
}

TEST_P(NumericalExtremes, MeasurementExactlyOnAComponentsPredictedMean) {
  if (GetParam() == FilterKind::kSmcPhd) GTEST_SKIP() << "SMC-PHD has no Gaussian intensity to place";
  const TrackingModel model = test_model();
  auto filter = make_gm_filter(GetParam(), model);
  IntensityComponent c;
  c.w = 1.0;
  c.m = (Vector(4) << 50.0, 1.0, 60.0, -1.0).finished();
  c.P = Vector::Constant(4, 1e-3).asDiagonal();
  filter->set_intensity({c});
  Vector m = c.m;
  for (int k = 1; k <= 20; ++k) {
    m = model.motion.F * m;
    const MeasurementSet Z = model.measurement.H * m;  // zero innovation for the tracked component
    step_and_check(*filter, model, Z, "scan " + std::to_string(k));
    if (HasFatalFailure()) return;
  }
  const auto est = filter->extract();
  ASSERT_EQ(est.size(), 1u);
  EXPECT_NEAR(est[0].x[0], m[0], 1e-6);
  EXPECT_NEAR(est[0].x[2], m[2], 1e-6);
}

}  // namespace
}  // namespace imfphd
