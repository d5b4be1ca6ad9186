#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/sim/scenario.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

// A model with no births, so the intensity is exactly the prior we set.
TrackingModel single_target_model(double p_D, double kappa_rate) {
  TrackingModel model = paper_scenario().model;
  model.birth.components.clear();
  model.measurement.p_D = p_D;
  model.measurement.noise = GaussianMixture::single(Vector::Zero(2), Matrix::Identity(2, 2) * 4.0);
  model.clutter.rate = kappa_rate;
  model.reduction.prune_threshold = 0.0;
  model.reduction.merge_threshold = 0.0;
  model.gating.enabled = false;
  return model;
}

// The normaliser's log-sum-exp: exact for finite terms, +inf once a term (or kappa) is +inf, -inf
// for no terms.
TEST(LogSumAccumulator, SumsInTheLogDomainAndKeepsInfinities) {
  const double inf = std::numeric_limits<double>::infinity();
  LogSumAccumulator finite(std::log(2.0));
  finite.add(std::log(3.0));
  finite.add(-inf);
  EXPECT_NEAR(finite.value(), std::log(5.0), 1e-15);
  LogSumAccumulator infinite_first(inf);
  infinite_first.add(0.0);
  EXPECT_EQ(infinite_first.value(), inf);
  LogSumAccumulator infinite_term;
  infinite_term.add(1.0);
  infinite_term.add(inf);
  infinite_term.add(inf);
  infinite_term.add(2.0);
  EXPECT_EQ(infinite_term.value(), inf);
  EXPECT_EQ(LogSumAccumulator().value(), -inf);
  LogSumAccumulator huge(700.0);
  huge.add(700.0);
  EXPECT_NEAR(huge.value(), 700.0 + std::log(2.0), 1e-12);
}

TEST(GmPhd, OneComponentOneMeasurementUpdateMatchesClosedForm) {
  const TrackingModel model = single_target_model(0.9, 5.0);
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  IntensityComponent prior;
  prior.w = 0.7;
  prior.m = Vector{{10.0, 1.0, 20.0, -1.0}};
  prior.P = Vector{{9.0, 1.0, 16.0, 2.0}}.asDiagonal();
  prior.P(0, 1) = prior.P(1, 0) = 0.5;
  filter->set_intensity({prior});
  MeasurementSet Z(2, 1);
  Z << 12.5, 17.0;
  filter->update(Z);
  const auto post = filter->intensity();
  ASSERT_EQ(post.size(), 2u);

  // Independent closed form, written out with inverses rather than the library's Cholesky path.
  const Matrix& H = model.measurement.H;
  const Matrix R = 4.0 * Matrix::Identity(2, 2);
  const Matrix S = H * prior.P * H.transpose() + R;
  const Matrix K = prior.P * H.transpose() * S.inverse();
  const Vector nu = Z.col(0) - H * prior.m;
  const double q = std::exp(-0.5 * nu.dot(S.inverse() * nu)) / (2.0 * M_PI * std::sqrt(S.determinant()));
  const double kappa = 5.0 / (200.0 * 200.0);
  const double w = 0.9 * 0.7 * q / (kappa + 0.9 * 0.7 * q);
  const Vector m = prior.m + K * nu;
  const Matrix P = (Matrix::Identity(4, 4) - K * H) * prior.P;

  EXPECT_NEAR(post[0].w, 0.1 * 0.7, 1e-15) << "missed-detection term";
  EXPECT_LT((post[0].m - prior.m).norm(), 1e-15);
  EXPECT_NEAR(post[1].w, w, 1e-12 * w);
  EXPECT_LT((post[1].m - m).norm(), 1e-10);
  EXPECT_LT((post[1].P - P).norm(), 1e-10);
  EXPECT_EQ(post[1].label, post[0].label);
}

TEST(GmPhd, GatingDropsPairsOutsideTheChiSquareGate) {
  TrackingModel model = single_target_model(0.9, 5.0);
  model.gating.enabled = true;
  model.gating.probability = 0.999;
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  IntensityComponent prior;
  prior.w = 1.0;
  prior.m = Vector::Zero(4);
  prior.P = Matrix::Identity(4, 4);
  filter->set_intensity({prior});
  // S = I + 4 I = 5 I; gate 13.8155 -> radius sqrt(5 * 13.8155) = 8.31.
  MeasurementSet Z(2, 2);
  Z << 8.2, 8.5, 0.0, 0.0;
  filter->update(Z);
  EXPECT_EQ(filter->intensity().size(), 2u) << "missed term plus the one gated pair";
  EXPECT_NEAR(chi2_inverse_cdf(0.999, 2), 13.815510557964274, 1e-9);
  EXPECT_NEAR(chi2_inverse_cdf(0.999, 3), 16.266236196238129, 1e-7);
}

TEST(GmPhd, BirthsGetFreshLabelsAndUpdatesInheritThem) {
  TrackingModel model = paper_scenario().model;
  model.measurement.noise = GaussianMixture::single(Vector::Zero(2), Matrix::Identity(2, 2));
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  filter->predict();
  auto predicted = filter->intensity();
  ASSERT_EQ(predicted.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(predicted[i].label, static_cast<Label>(i + 1));
  MeasurementSet Z(2, 1);
  Z << 20.0, 20.0;
  filter->update(Z);
  for (const auto& c : filter->intensity()) EXPECT_GE(c.label, 1);
  filter->reduce();
  // A birth weight of 0.03 needs a few consistent detections before it is extracted.
  std::vector<TargetEstimate> estimates;
  for (int scan = 0; scan < 4; ++scan) estimates = filter->step(Z);
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_EQ(estimates[0].label, 1) << "the track keeps the label of the birth that started it";
  filter->predict();
  const auto next = filter->intensity();
  EXPECT_EQ(next.back().label, 24) << "every scan's births get new labels (6 scans x 4)";
}

TEST(GmPhd, ExtractionGivesRoundedCopies) {
  TrackingModel model = single_target_model(0.9, 5.0);
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  IntensityComponent a, b, c;
  a.w = 2.4;
  b.w = 0.51;
  c.w = 0.5;
  for (auto* x : {&a, &b, &c}) {
    x->m = Vector::Zero(4);
    x->P = Matrix::Identity(4, 4);
  }
  filter->set_intensity({a, b, c});
  EXPECT_EQ(filter->extract().size(), 3u);
}

// A weight that has run away gives a bounded number of copies, not one (lround of a weight past
// 2^63 overflows) nor 1e8 copies of one mean; a weight of 37 still gives 37.
TEST(GmPhd, ExtractionOfARunawayWeightIsBounded) {
  TrackingModel model = single_target_model(0.9, 5.0);
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  for (const auto& [w, copies] : std::vector<std::pair<double, std::size_t>>{
           {37.0, 37}, {1e8, 10000}, {7.8e294, 10000}, {std::numeric_limits<double>::max(), 10000}}) {
    IntensityComponent a;
    a.w = w;
    a.m = Vector::Zero(4);
    a.P = Matrix::Identity(4, 4);
    filter->set_intensity({a});
    EXPECT_EQ(filter->extract().size(), copies) << "w = " << w;
  }
}

// A threshold below 0.5 reports each component above it at least once (docs/ALGORITHMS.md): as
// round(w) copies, the components between the threshold and 0.5 would give none.
TEST(GmPhd, ExtractionBelowOneHalfGivesOneCopy) {
  TrackingModel model = single_target_model(0.9, 5.0);
  model.extraction.weight_threshold = 0.4;
  auto filter = make_gm_filter(FilterKind::kImfGmPhd, model);
  IntensityComponent a, b;
  a.w = 0.45;
  b.w = 0.35;
  for (auto* x : {&a, &b}) {
    x->m = Vector::Zero(4);
    x->P = Matrix::Identity(4, 4);
  }
  filter->set_intensity({a, b});
  const auto estimates = filter->extract();
  ASSERT_EQ(estimates.size(), 1u);
  EXPECT_EQ(estimates[0].w, 0.45);
}

// Two reported components with one inherited label (a track's detection term and its missed-detection
// term both kept, say): after reduce() the heavier keeps the label, the lighter takes a fresh one,
// and the fresh one stays with it in the next scan. Copies of one component share its label.
TEST(GmPhd, OneScansEstimatesCarryDistinctLabels) {
  for (const FilterKind kind :
       {FilterKind::kGmPhdMatched, FilterKind::kImfGmPhd, FilterKind::kMixtureGmPhd}) {
    TrackingModel model = single_target_model(0.9, 5.0);
    model.birth.components.clear();
    auto filter = make_gm_filter(kind, model);
    IntensityComponent light, heavy, other, copies;
    light.w = 0.8;
    heavy.w = 0.9;
    other.w = 0.7;
    copies.w = 2.2;
    light.label = heavy.label = 7;
    other.label = 3;
    copies.label = 5;
    const double xs[4] = {0.0, 100.0, 50.0, 150.0};
    IntensityComponent* all[4] = {&light, &heavy, &other, &copies};
    for (int i = 0; i < 4; ++i) {
      all[i]->m = Vector::Zero(4);
      all[i]->m[0] = xs[i];  // far apart: nothing merges
      all[i]->P = Matrix::Identity(4, 4);
    }
    filter->set_intensity({light, heavy, other, copies});
    filter->reduce();
    const auto estimates = filter->extract();
    ASSERT_EQ(estimates.size(), 5u) << filter_name(kind);
    // Heaviest first: the two copies (label 5), heavy (keeps 7), light (fresh: 8), other (3).
    EXPECT_EQ(estimates[0].label, 5);
    EXPECT_EQ(estimates[1].label, 5);
    EXPECT_EQ(estimates[2].label, 7);
    EXPECT_EQ(estimates[2].x[0], 100.0);
    EXPECT_EQ(estimates[3].label, 8) << filter_name(kind);
    EXPECT_EQ(estimates[3].x[0], 0.0);
    EXPECT_EQ(estimates[4].label, 3);
    // The fresh label is the component's from now on.
    filter->predict();
    std::vector<Label> at_origin;
    for (const auto& c : filter->intensity())
      if (c.m[0] == 0.0) at_origin.push_back(c.label);
    EXPECT_EQ(at_origin, std::vector<Label>{8});
  }
}

TEST(GmPhd, ZeroClutterAndFarMeasurementGiveNoNaN) {
  TrackingModel model = single_target_model(1.0, 0.0);
  model.measurement.noise = GaussianMixture::single(Vector::Zero(2), 1e-10 * Matrix::Identity(2, 2));
  auto filter = make_gm_filter(FilterKind::kGmPhdMatched, model);
  IntensityComponent prior;
  prior.w = 1.0;
  prior.m = Vector::Zero(4);
  prior.P = 1e-8 * Matrix::Identity(4, 4);
  filter->set_intensity({prior});
  MeasurementSet Z(2, 1);
  Z << 1e6, -1e6;
  filter->update(Z);
  for (const auto& comp : filter->intensity()) {
    EXPECT_TRUE(std::isfinite(comp.w));
    EXPECT_TRUE(comp.m.allFinite());
  }
}

// reduce() prunes whatever did not come straight from update(): a mixture set by the caller,
// and weights that prediction (p_S) took below T. After update() every weight is already at least
// T and the prune pass is skipped; the result must be the same.
TEST(GmPhd, ReducePrunesTheMixtureSetByTheCallerAndAfterPrediction) {
  TrackingModel model = paper_scenario().model;
  model.birth.components.clear();
  model.reduction.prune_threshold = 1e-3;
  for (FilterKind kind : {FilterKind::kGmPhdMatched, FilterKind::kImfGmPhd, FilterKind::kMixtureGmPhd}) {
    SCOPED_TRACE(filter_name(kind));
    auto filter = make_gm_filter(kind, model);
    IntensityComponent light, heavy;
    light.w = 5e-4;  // below T as set
    light.m = Vector{{10.0, 1.0, 20.0, -1.0}};
    light.P = Matrix::Identity(4, 4);
    heavy = light;
    heavy.w = 1.0;
    heavy.m = Vector{{150.0, 1.0, 150.0, -1.0}};
    filter->set_intensity({light, heavy});
    filter->reduce();
    ASSERT_EQ(filter->intensity().size(), 1u);
    EXPECT_EQ(filter->intensity()[0].w, 1.0);

    light.w = 1.001e-3;  // above T, but p_S = 0.99 takes it below
    filter->set_intensity({light, heavy});
    filter->predict();
    filter->reduce();
    ASSERT_EQ(filter->intensity().size(), 1u);

    // update() builds no term below T: its reduce() keeps exactly what a prune would keep.
    filter->set_intensity({light, heavy});
    filter->predict();
    MeasurementSet Z(2, 1);
    Z << 151.0, 149.0;
    filter->update(Z);
    for (const auto& c : filter->intensity()) EXPECT_GE(c.w, 1e-3);
    filter->reduce();
    EXPECT_FALSE(filter->intensity().empty());
    for (const auto& c : filter->intensity()) EXPECT_GE(c.w, 1e-3);
  }
}

// A NaN or infinite measurement would fall outside every gate and vanish without a word.
TEST(GmPhd, UpdateRejectsNonFiniteMeasurementsNamingTheMeasurement) {
  TrackingModel cv3 = single_target_model(0.9, 1.0);  // and a 6-state, 3-D model (the dynamic path)
  cv3.motion.F = Matrix::Identity(6, 6);
  cv3.motion.Q = 0.01 * Matrix::Identity(6, 6);
  cv3.measurement.H = Matrix::Identity(3, 6);
  cv3.measurement.noise = GaussianMixture::single(Vector::Zero(3), Matrix::Identity(3, 3));
  cv3.clutter.region.boxes = {Box{Vector::Zero(3), Vector::Constant(3, 100.0)}};
  for (const TrackingModel& model : {paper_scenario().model, cv3})
    for (FilterKind kind : {FilterKind::kGmPhdNominal, FilterKind::kImfGmPhd, FilterKind::kMixtureGmPhd})
      for (double bad :
           {std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
        MeasurementSet Z = MeasurementSet::Constant(model.measurement_dim(), 3, 50.0);
        Z(0, 2) = bad;
        auto filter = make_filter(kind, model);
        try {
          filter->step(Z);
          ADD_FAILURE() << filter_name(kind) << " accepted a measurement with " << bad;
        } catch (const InvalidArgument& e) {
          EXPECT_STREQ(e.what(), "update: measurement 3 has a non-finite coordinate");
        }
      }
}

// The engine reads every component's per-model moments for every noise model: a prior with too
// few of them, or of another dimension, was read out of bounds (and crashed).
TEST(GmPhd, SetIntensityRejectsInvalidComponentsAndKeepsTheIntensity) {
  TrackingModel model = paper_scenario().model;
  model.imf.transition = Matrix::Constant(2, 2, 0.5);
  IntensityComponent good;
  good.w = 0.7;
  good.m = Vector{{20.0, 1.0, 20.0, 1.0}};
  good.P = Matrix::Identity(4, 4);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    FilterKind kind;
    std::string expected;
    IntensityComponent c;
  };
  std::vector<Case> cases(9, Case{FilterKind::kImfGmPhd, "", good});
  cases[0].c.w = nan;
  cases[0].expected = "set_intensity: component 2: weight must be finite and >= 0";
  cases[1].c.m(1) = nan;
  cases[1].expected = "set_intensity: component 2 mean is not finite";
  cases[2].c.P(0, 0) = -1.0;
  cases[2].expected = "set_intensity: component 2 covariance is not symmetric positive definite";
  cases[3].c.models = {{1.0, good.m, good.P}};
  cases[3].expected =
      "set_intensity: component 2: has per-model moments for 1 of the model's 2 noise components";
  cases[4].c.models.assign(2, {0.5, Vector::Zero(3), Matrix::Identity(3, 3)});
  cases[4].expected = "set_intensity: component 2 model 1 must have state dimension 4";
  cases[5].c.models.assign(2, {nan, good.m, good.P});
  cases[5].expected = "set_intensity: component 2 model 1: theta must be in [0, 1]";
  cases[6].kind = FilterKind::kMixtureGmPhd;
  cases[6].c.models.assign(2, {0.5, good.m, good.P});
  cases[6].expected =
      "set_intensity: component 2: has per-model moments, which only IMF-GM-PHD (either normaliser) under "
      "a non-default transition matrix carries";
  // Model probabilities that do not sum to 1: (0, 0) fused to a NaN mean a scan later.
  cases[7].c.models.assign(2, {0.0, good.m, good.P});
  cases[7].expected = "set_intensity: component 2: the models' theta sum to 0, not 1";
  cases[8].c.models.assign(2, {1.0, good.m, good.P});
  cases[8].expected = "set_intensity: component 2: the models' theta sum to 2, not 1";
  for (const auto& [kind, expected, c] : cases) {
    auto filter = make_gm_filter(kind, model);
    filter->set_intensity({good});
    try {
      filter->set_intensity({good, c});
      ADD_FAILURE() << "accepted, expected: " << expected;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()), expected);
    }
    ASSERT_EQ(filter->intensity().size(), 1u) << expected;
    EXPECT_EQ(filter->intensity()[0].w, good.w);
  }
}

// What intensity() hands out passes set_intensity's checks, per-model moments included.
TEST(GmPhd, SetIntensityAcceptsTheFiltersOwnIntensity) {
  Scenario scenario = paper_scenario();
  scenario.model.imf.transition = (Matrix(2, 2) << 0.9, 0.1, 0.2, 0.8).finished();
  scenario.noise_fit.oracle = true;
  const SimulatedRun run = simulate_run(scenario, 3, 0);
  for (FilterKind kind : {FilterKind::kImfGmPhd, FilterKind::kMixtureGmPhd}) {
    auto filter = make_gm_filter(kind, scenario.model);
    auto copy = make_gm_filter(kind, scenario.model);
    for (int k = 1; k <= 60; ++k) {
      filter->step(run.measurements.at(k));
      ASSERT_NO_THROW(copy->set_intensity(filter->intensity())) << filter_name(kind) << " scan " << k;
    }
  }
}

}  // namespace
}  // namespace imfphd
