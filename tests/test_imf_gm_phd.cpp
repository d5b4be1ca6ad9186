#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/sim/simulate.hpp"
#include "three_model_world.hpp"

namespace imfphd {
namespace {

void expect_same_components(const std::vector<IntensityComponent>& a,
                            const std::vector<IntensityComponent>& b, double rel, int k) {
  ASSERT_EQ(a.size(), b.size()) << "scan " << k;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].w, b[i].w, rel * std::max(1.0, std::abs(b[i].w))) << "scan " << k << " component " << i;
    EXPECT_LT((a[i].m - b[i].m).norm(), rel * std::max(1.0, b[i].m.norm())) << "scan " << k;
    EXPECT_LT((a[i].P - b[i].P).norm(), rel * std::max(1.0, b[i].P.norm())) << "scan " << k;
    EXPECT_EQ(a[i].label, b[i].label) << "scan " << k;
  }
}

// IMF-GM-PHD with either normaliser (sections 3 and 3b): the properties both must have.
constexpr FilterKind kImfKinds[] = {FilterKind::kImfGmPhd, FilterKind::kImfGmPhdJoint};

// Sections 3 and 3b: with L = 1 the IMF fusion (either normaliser) and the mixture update are the
// GM-PHD update.
TEST(ImfGmPhd, WithOneModelEqualsGmPhdOverAWholeRun) {
  Scenario s = paper_scenario();
  s.model.measurement.noise = GaussianMixture::single(Vector::Zero(2), 30.007 * Matrix::Identity(2, 2));
  const auto sim = simulate_run(s, 5, 0);
  auto gm = make_gm_filter(FilterKind::kGmPhdMatched, s.model);
  auto imf = make_gm_filter(FilterKind::kImfGmPhd, s.model);
  auto joint = make_gm_filter(FilterKind::kImfGmPhdJoint, s.model);
  auto mix = make_gm_filter(FilterKind::kMixtureGmPhd, s.model);
  for (int k = 1; k <= s.scans; ++k) {
    gm->step(sim.measurements.at(k));
    imf->step(sim.measurements.at(k));
    joint->step(sim.measurements.at(k));
    mix->step(sim.measurements.at(k));
    expect_same_components(imf->intensity(), gm->intensity(), 1e-9, k);
    expect_same_components(joint->intensity(), gm->intensity(), 1e-9, k);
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
  for (const FilterKind kind : kImfKinds) {
    SCOPED_TRACE(filter_name(kind));
    auto a = make_gm_filter(kind, s.model);
    auto b = make_gm_filter(kind, general);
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
  s.noise_fit.oracle = true;  // the matrix names the scenario's own noise components
  const auto sim = simulate_run(s, 5, 2);
  for (const FilterKind kind : kImfKinds) {
    SCOPED_TRACE(filter_name(kind));
    auto f = make_gm_filter(kind, s.model);
    for (int k = 1; k <= s.scans; ++k) {
      f->step(sim.measurements.at(k));
      for (const auto& c : f->intensity()) {
        ASSERT_EQ(c.models.size(), 2u);
        EXPECT_NEAR(c.models[0].theta + c.models[1].theta, 1.0, 1e-9);
        EXPECT_TRUE(std::isfinite(c.w));
      }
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
  for (const FilterKind kind : kImfKinds)
    for (bool general : {false, true}) {
      SCOPED_TRACE(std::string(filter_name(kind)) + (general ? ", general matrix" : ", default matrix"));
      TrackingModel m = model;
      if (general) m.imf.transition = T;
      auto f = make_gm_filter(kind, m);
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

// The engine's IMF update, built in the log domain, with terms skipped below T and the peak's
// exp left out, against section 3 steps 3-5 written out directly for three noise models: each
// (component, measurement) term's weight sum_u theta^u w^u and mean sum_u theta^u m^u.
TEST(ImfGmPhd, UpdateOfThreeModelsEqualsTheSectionThreeFormulas) {
  const GmModel<4, 2> model = testing::three_model_engine_model();
  GmPhdEngine<4, 2> engine(model, GmUpdateRule::kImf);
  const std::vector<GmComponent<4>> prior = testing::three_priors();
  const double* delta = testing::kThreeDelta;
  const double* w = testing::kThreeWeights;
  engine.components() = prior;
  const MeasurementColumns<2> Z = testing::four_measurements();
  engine.update(Z);

  // q[j][i][u] = N(z_i; H m_j + mu_u, H P_j H' + R_u), from the library's own Gaussian density.
  const Matrix H = model.H;
  double q[3][4][3];
  double den[4][3];
  for (int i = 0; i < 4; ++i)
    for (int u = 0; u < 3; ++u) den[i][u] = model.kappa;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 4; ++i)
      for (int u = 0; u < 3; ++u) {
        const auto& c = prior[static_cast<std::size_t>(j)];
        const auto& n = model.noise[static_cast<std::size_t>(u)];
        const Vector eta = H * Vector(c.m) + Vector(n.mu);
        const Matrix S = H * Matrix(c.P) * H.transpose() + Matrix(n.R);
        q[j][i][u] = std::exp(log_gaussian_pdf(Vector(Z.col(i)), eta, S));
        den[i][u] += model.p_D * w[j] * q[j][i][u];
      }

  const auto& out = engine.components();
  ASSERT_EQ(out.size(), 3u * (1 + 4));
  std::size_t k = 0;
  for (int j = 0; j < 3; ++j) {
    const auto& c = prior[static_cast<std::size_t>(j)];
    EXPECT_NEAR(out[k].w, (1.0 - model.p_D) * w[j], 1e-15) << "missed detection of " << j;
    EXPECT_LT((out[k].m - c.m).norm(), 1e-12);
    ++k;
    for (int i = 0; i < 4; ++i, ++k) {
      double lambda_total = 0.0;
      for (int u = 0; u < 3; ++u) lambda_total += delta[u] * q[j][i][u];
      double expected_w = 0.0;
      StateVector<4> expected_m = StateVector<4>::Zero();
      for (int u = 0; u < 3; ++u) {
        const auto& n = model.noise[static_cast<std::size_t>(u)];
        const double theta = delta[u] * q[j][i][u] / lambda_total;
        expected_w += theta * model.p_D * w[j] * q[j][i][u] / den[i][u];
        const Matrix S = H * Matrix(c.P) * H.transpose() + Matrix(n.R);
        const Matrix K = Matrix(c.P) * H.transpose() * S.inverse();
        const Vector eta = H * Vector(c.m) + Vector(n.mu);
        expected_m += theta * StateVector<4>(Vector(c.m) + K * (Vector(Z.col(i)) - eta));
      }
      EXPECT_NEAR(out[k].w, expected_w, 1e-9 * expected_w + 1e-300)
          << "component " << j << " measurement " << i;
      EXPECT_LT((out[k].m - expected_m).norm(), 1e-9 * std::max(1.0, expected_m.norm()))
          << "component " << j << " measurement " << i;
      EXPECT_EQ(out[k].label, c.label);
    }
  }
}

}  // namespace
}  // namespace imfphd
