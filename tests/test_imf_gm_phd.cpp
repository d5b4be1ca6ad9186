#include <gtest/gtest.h>

#include <cmath>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

void expect_same_components(const std::vector<IntensityComponent>& a, const std::vector<IntensityComponent>& b,
                            double rel, int k) {
  ASSERT_EQ(a.size(), b.size()) << "scan " << k;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].w, b[i].w, rel * std::max(1.0, std::abs(b[i].w))) << "scan " << k << " component " << i;
    EXPECT_LT((a[i].m - b[i].m).norm(), rel * std::max(1.0, b[i].m.norm())) << "scan " << k;
    EXPECT_LT((a[i].P - b[i].P).norm(), rel * std::max(1.0, b[i].P.norm())) << "scan " << k;
    EXPECT_EQ(a[i].label, b[i].label) << "scan " << k;
  }
}

// Section 3: with L = 1 the IMF fusion and the mixture update are the GM-PHD update.
TEST(ImfGmPhd, WithOneModelEqualsGmPhdOverAWholeRun) {
  Scenario s = paper_scenario();
  s.model.measurement.noise = GaussianMixture::single(Vector::Zero(2), 30.007 * Matrix::Identity(2, 2));
  const auto sim = simulate_run(s, 5, 0);
  auto gm = make_gm_filter(FilterKind::kGmPhdMatched, s.model);
  auto imf = make_gm_filter(FilterKind::kImfGmPhd, s.model);
  auto mix = make_gm_filter(FilterKind::kMixtureGmPhd, s.model);
  for (int k = 1; k <= s.scans; ++k) {
    gm->step(sim.measurements.at(k));
    imf->step(sim.measurements.at(k));
    mix->step(sim.measurements.at(k));
    expect_same_components(imf->intensity(), gm->intensity(), 1e-9, k);
    expect_same_components(mix->intensity(), gm->intensity(), 1e-9, k);
  }
}

// A general transition matrix whose rows all equal the weights is the paper's default: the
// filter that carries per-model moments must give the default filter's output.
TEST(ImfGmPhd, GeneralMatrixWithRowsEqualToWeightsGivesTheDefaultOutput) {
  Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 5, 1);
  TrackingModel general = s.model;
  Matrix T(2, 2);
  T << 0.7, 0.3, 0.7, 0.3;
  general.imf.transition = T;  // a given matrix always takes the general, model-carrying path
  auto a = make_gm_filter(FilterKind::kImfGmPhd, s.model);
  auto b = make_gm_filter(FilterKind::kImfGmPhd, general);
  for (int k = 1; k <= s.scans; ++k) {
    a->step(sim.measurements.at(k));
    b->step(sim.measurements.at(k));
    const auto ca = a->intensity(), cb = b->intensity();
    ASSERT_EQ(ca.size(), cb.size()) << "scan " << k;
    EXPECT_FALSE(cb.empty() || cb.front().models.empty()) << "the general path carries model moments";
    for (std::size_t i = 0; i < ca.size(); ++i) {
      EXPECT_NEAR(ca[i].w, cb[i].w, 1e-8 * std::max(1.0, ca[i].w));
      EXPECT_LT((ca[i].m - cb[i].m).norm(), 1e-6);
    }
  }
}

// Under the default matrix the interaction is the identity: the code predicts once per
// component (no per-model moments) and computes L update terms per component.
TEST(ImfGmPhd, DefaultMatrixPredictsOncePerComponent) {
  const Scenario s = paper_scenario();
  GmPhdEngine<4, 2> engine(GmModel<4, 2>::from(s.model), GmUpdateRule::kImf);
  EXPECT_FALSE(engine.tracks_models());
  engine.predict();
  for (const auto& c : engine.components()) EXPECT_TRUE(c.models.empty());
  MeasurementColumns<2> Z(2, 1);
  Z << 20.0, 20.0;
  engine.update(Z);
  for (const auto& c : engine.components()) EXPECT_TRUE(c.models.empty());
}

TEST(ImfGmPhd, PersistentRegimeMatrixCarriesNormalisedModelProbabilities) {
  Scenario s = paper_scenario();
  Matrix T(2, 2);
  T << 0.95, 0.05, 0.1, 0.9;
  s.model.imf.transition = T;
  const auto sim = simulate_run(s, 5, 2);
  auto f = make_gm_filter(FilterKind::kImfGmPhd, s.model);
  for (int k = 1; k <= s.scans; ++k) {
    f->step(sim.measurements.at(k));
    for (const auto& c : f->intensity()) {
      ASSERT_EQ(c.models.size(), 2u);
      EXPECT_NEAR(c.models[0].theta + c.models[1].theta, 1.0, 1e-9);
      EXPECT_TRUE(std::isfinite(c.w));
    }
  }
}

TEST(ImfGmPhd, TinyCovariancesAndFarOutliersGiveFiniteWeightsAndProbabilities) {
  TrackingModel model = paper_scenario().model;
  model.measurement.noise.components = {{0.7, Vector::Zero(2), 1e-8 * Matrix::Identity(2, 2)},
                                        {0.3, Vector::Zero(2), 1e-8 * Matrix::Identity(2, 2) * 4.0}};
  model.gating.enabled = false;
  Matrix T(2, 2);
  T << 0.9, 0.1, 0.2, 0.8;
  for (bool general : {false, true}) {
    TrackingModel m = model;
    if (general) m.imf.transition = T;
    auto f = make_gm_filter(FilterKind::kImfGmPhd, m);
    IntensityComponent prior;
    prior.w = 1.0;
    prior.m = Vector{{0.0, 0.0, 0.0, 0.0}};
    prior.P = 1e-8 * Matrix::Identity(4, 4);
    f->set_intensity({prior});
    MeasurementSet Z(2, 3);
    Z << 1e6, 0.0, -1e6, 1e6, 0.0, 3.0;
    for (int scan = 0; scan < 3; ++scan) {
      f->predict();
      f->update(Z);
      for (const auto& c : f->intensity()) {
        EXPECT_TRUE(std::isfinite(c.w));
        EXPECT_TRUE(c.m.allFinite());
        EXPECT_TRUE(c.P.allFinite());
        for (const auto& mu : c.models) EXPECT_TRUE(std::isfinite(mu.theta));
      }
      f->reduce();
    }
  }
}

}  // namespace
}  // namespace imfphd
