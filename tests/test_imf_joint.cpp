// IMF-GM-PHD with the joint normaliser (ALGORITHMS.md section 3b): the properties that section lists.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

// Three noise models with different means and correlated covariances, the default transition
// matrix, no gate and T = 0, so that every term is built and their order is known.
GmModel<4, 2> three_model_engine_model() {
  GmModel<4, 2> model = GmModel<4, 2>::from(paper_scenario().model);
  model.noise.clear();
  const double delta[3] = {0.5, 0.3, 0.2};
  const double mu[3][2] = {{0.0, 0.0}, {1.5, -0.5}, {-3.0, 2.0}};
  const double variance[3] = {1.0, 4.0, 25.0};
  for (int u = 0; u < 3; ++u) {
    NoiseTerm<4, 2> n;
    n.delta = delta[u];
    n.mu << mu[u][0], mu[u][1];
    n.R = variance[u] * MeasurementCovariance<2>::Identity();
    n.R(0, 1) = n.R(1, 0) = 0.3 * variance[u];
    model.noise.push_back(n);
  }
  model.transition = Matrix(3, 3);
  for (int l = 0; l < 3; ++l)
    for (int u = 0; u < 3; ++u) model.transition(l, u) = delta[u];
  model.kappa = 1e-4;
  model.reduction.prune_threshold = 0.0;
  model.gate_threshold = std::numeric_limits<double>::infinity();
  model.brute_force = true;
  return model;
}

std::vector<GmComponent<4>> three_priors() {
  std::vector<GmComponent<4>> prior(3);
  const double w[3] = {0.9, 0.05, 2e-3};
  const double x[3][4] = {{20.0, 1.0, 30.0, -1.0}, {24.0, 0.0, 28.0, 0.5}, {60.0, -2.0, 10.0, 0.0}};
  for (std::size_t j = 0; j < 3; ++j) {
    prior[j].w = w[j];
    prior[j].m << x[j][0], x[j][1], x[j][2], x[j][3];
    StateCovariance<4> P = StateCovariance<4>::Identity() * (4.0 + 3.0 * static_cast<double>(j));
    P(0, 1) = P(1, 0) = P(2, 3) = P(3, 2) = 0.5;
    prior[j].P = P;
    prior[j].label = static_cast<Label>(j + 1);
  }
  return prior;
}

MeasurementColumns<2> four_measurements() {
  MeasurementColumns<2> Z(2, 4);
  Z << 21.0, 25.0, 58.0, 100.0, 29.0, 27.5, 11.0, 150.0;
  return Z;
}

// Under the default matrix the joint IMF is the exact mixture update (section 4) with each
// (component, measurement) pair's L terms merged at once: its weight is their sum, its mean and
// covariance their moment match. The joint IMF builds one term per pair, the exact filter L.
TEST(ImfGmPhdJoint, DefaultMatrixGivesTheExactUpdateWithEachPairsModelTermsMerged) {
  const GmModel<4, 2> model = three_model_engine_model();
  const std::size_t L = model.noise.size();
  GmPhdEngine<4, 2> joint(model, GmUpdateRule::kImfJoint);
  GmPhdEngine<4, 2> exact(model, GmUpdateRule::kMixture);
  joint.components() = three_priors();
  exact.components() = three_priors();
  const MeasurementColumns<2> Z = four_measurements();
  joint.update(Z);
  exact.update(Z);

  const std::size_t J = 3, M = 4;
  const auto& a = joint.components();
  const auto& b = exact.components();
  ASSERT_EQ(a.size(), J * (1 + M));
  ASSERT_EQ(b.size(), J * (1 + M * L));
  std::size_t ia = 0, ib = 0;
  for (std::size_t j = 0; j < J; ++j) {
    // The missed-detection terms are the same term.
    EXPECT_DOUBLE_EQ(a[ia].w, b[ib].w);
    EXPECT_LT((a[ia].m - b[ib].m).norm(), 1e-12);
    ++ia;
    ++ib;
    for (std::size_t i = 0; i < M; ++i, ++ia) {
      double w = 0.0;
      StateVector<4> m = StateVector<4>::Zero();
      for (std::size_t u = 0; u < L; ++u) {
        w += b[ib + u].w;
        m += b[ib + u].w * b[ib + u].m;
      }
      m /= w;
      StateCovariance<4> P = StateCovariance<4>::Zero();
      for (std::size_t u = 0; u < L; ++u) {
        const StateVector<4> d = b[ib + u].m - m;
        P += b[ib + u].w / w * (b[ib + u].P + d * d.transpose());
      }
      ib += L;
      EXPECT_NEAR(a[ia].w, w, 1e-12 * w + 1e-300) << "component " << j << " measurement " << i;
      EXPECT_LT((a[ia].m - m).norm(), 1e-9 * std::max(1.0, m.norm()))
          << "component " << j << " measurement " << i;
      EXPECT_LT((a[ia].P - P).norm(), 1e-9 * std::max(1.0, P.norm()))
          << "component " << j << " measurement " << i;
      EXPECT_EQ(a[ia].label, static_cast<Label>(j + 1));
    }
  }
  // Hence the same expected number of targets after the update.
  EXPECT_NEAR(joint.total_mass(), exact.total_mass(), 1e-12 * exact.total_mass());
}

// Under a non-default matrix the normaliser and the weights take each component's own prior model
// probabilities c^t_u (carried in its per-model moments): w_j(z) = p_D w_j sum_u c^j_u q^u_j(z) /
// (kappa + p_D sum_t w_t sum_u c^t_u q^u_t(z)), with q^u_j from the model-conditioned moments. So
// the detection mass a measurement gives is below 1, which the per-model normaliser does not ensure.
TEST(ImfGmPhdJoint, NonDefaultMatrixWeighsEachComponentWithItsOwnModelProbabilities) {
  GmModel<4, 2> model = three_model_engine_model();
  model.default_transition = false;
  model.transition = Matrix{{0.8, 0.1, 0.1}, {0.2, 0.7, 0.1}, {0.1, 0.3, 0.6}};
  const std::size_t L = 3, J = 3, M = 4;
  const double c[3][3] = {{0.9, 0.05, 0.05}, {0.1, 0.6, 0.3}, {0.2, 0.2, 0.6}};
  std::vector<GmComponent<4>> prior = three_priors();
  for (std::size_t j = 0; j < J; ++j) {
    prior[j].models.resize(L);
    for (std::size_t u = 0; u < L; ++u) {
      StateVector<4> shift = StateVector<4>::Zero();
      shift << 0.5 * static_cast<double>(u), 0.0, -0.3 * static_cast<double>(u), 0.0;
      prior[j].models[u] = {c[j][u], prior[j].m + shift, prior[j].P * (1.0 + 0.2 * static_cast<double>(u))};
    }
  }
  GmPhdEngine<4, 2> joint(model, GmUpdateRule::kImfJoint);
  ASSERT_TRUE(joint.tracks_models());
  joint.components() = prior;  // update without predict: the carried theta are the c^j_u
  const MeasurementColumns<2> Z = four_measurements();
  joint.update(Z);

  const Matrix H = model.H;
  double q[3][4][3];
  double den[4];
  for (std::size_t i = 0; i < M; ++i) den[i] = model.kappa;
  for (std::size_t j = 0; j < J; ++j)
    for (std::size_t i = 0; i < M; ++i)
      for (std::size_t u = 0; u < L; ++u) {
        const auto& mu = prior[j].models[u];
        const auto& n = model.noise[u];
        const Matrix S = H * Matrix(mu.P) * H.transpose() + Matrix(n.R);
        q[j][i][u] = std::exp(log_gaussian_pdf(Vector(Z.col(static_cast<Eigen::Index>(i))),
                                               H * Vector(mu.m) + Vector(n.mu), S));
        den[i] += model.p_D * prior[j].w * c[j][u] * q[j][i][u];
      }
  const auto& out = joint.components();
  ASSERT_EQ(out.size(), J * (1 + M));
  double mass[4] = {0.0, 0.0, 0.0, 0.0};
  std::size_t k = 0;
  for (std::size_t j = 0; j < J; ++j) {
    ++k;  // the missed-detection term
    for (std::size_t i = 0; i < M; ++i, ++k) {
      double lambda = 0.0;
      for (std::size_t u = 0; u < L; ++u) lambda += c[j][u] * q[j][i][u];
      const double expected = model.p_D * prior[j].w * lambda / den[i];
      EXPECT_NEAR(out[k].w, expected, 1e-10 * expected + 1e-300) << "component " << j << " measurement " << i;
      ASSERT_EQ(out[k].models.size(), L);
      for (std::size_t u = 0; u < L; ++u)
        EXPECT_NEAR(out[k].models[u].theta, c[j][u] * q[j][i][u] / lambda, 1e-10)
            << "component " << j << " measurement " << i << " model " << u;
      mass[i] += out[k].w;
    }
  }
  for (std::size_t i = 0; i < M; ++i) EXPECT_LT(mass[i], 1.0) << "measurement " << i;
}

// The joint normaliser differs from the paper's per-model one: with the same inputs, IMF's
// weights are not the exact filter's sums (this is what the ablation measures).
TEST(ImfGmPhdJoint, DiffersFromThePerModelNormaliserOfSectionThree) {
  const GmModel<4, 2> model = three_model_engine_model();
  GmPhdEngine<4, 2> joint(model, GmUpdateRule::kImfJoint);
  GmPhdEngine<4, 2> imf(model, GmUpdateRule::kImf);
  joint.components() = three_priors();
  imf.components() = three_priors();
  joint.update(four_measurements());
  imf.update(four_measurements());
  ASSERT_EQ(joint.components().size(), imf.components().size());  // one fused term per pair in both
  EXPECT_GT(std::abs(joint.total_mass() - imf.total_mass()), 1e-3);
}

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

// L = 1: the joint IMF is the GM-PHD of section 2, over a whole run of the paper world.
TEST(ImfGmPhdJoint, WithOneModelEqualsGmPhdOverAWholeRun) {
  Scenario s = paper_scenario();
  s.model.measurement.noise = GaussianMixture::single(Vector::Zero(2), 30.007 * Matrix::Identity(2, 2));
  const auto sim = simulate_run(s, 5, 0);
  auto gm = make_gm_filter(FilterKind::kGmPhdMatched, s.model);
  auto joint = make_gm_filter(FilterKind::kImfGmPhdJoint, s.model);
  for (int k = 1; k <= s.scans; ++k) {
    gm->step(sim.measurements.at(k));
    joint->step(sim.measurements.at(k));
    expect_same_components(joint->intensity(), gm->intensity(), 1e-9, k);
  }
}

// Over a whole run of the paper world, reduced every scan, the joint IMF keeps the exact filter's
// expected number of targets after each update (the reduction merges them differently, so the
// check is on the mass before the reduction of the same prior).
TEST(ImfGmPhdJoint, UpdateKeepsTheExactFiltersMassOnThePaperWorld) {
  Scenario s = paper_scenario();
  s.noise_fit.oracle = true;
  s.model.reduction.prune_threshold = 0.0;  // nothing dropped before the comparison
  const auto sim = simulate_run(s, 9, 0);
  auto joint = make_gm_filter(FilterKind::kImfGmPhdJoint, s.model);
  auto exact = make_gm_filter(FilterKind::kMixtureGmPhd, s.model);
  for (int k = 1; k <= 30; ++k) {
    exact->set_intensity(joint->intensity());
    joint->predict();
    exact->predict();
    joint->update(sim.measurements.at(k));
    exact->update(sim.measurements.at(k));
    EXPECT_NEAR(joint->expected_target_count(), exact->expected_target_count(),
                1e-9 * std::max(1.0, exact->expected_target_count()))
        << "scan " << k;
    joint->reduce();
    (void)joint->extract();
  }
}

// Under a persistent-regime transition matrix the joint IMF carries per-model moments (steps 1,
// 2, 5 and 6 as in section 3): model probabilities that sum to 1, finite weights.
TEST(ImfGmPhdJoint, PersistentRegimeMatrixCarriesNormalisedModelProbabilities) {
  Scenario s = paper_scenario();
  Matrix T(2, 2);
  T << 0.95, 0.05, 0.1, 0.9;
  s.model.imf.transition = T;
  s.noise_fit.oracle = true;
  const auto sim = simulate_run(s, 5, 2);
  auto f = make_gm_filter(FilterKind::kImfGmPhdJoint, s.model);
  for (int k = 1; k <= s.scans; ++k) {
    f->step(sim.measurements.at(k));
    for (const auto& c : f->intensity()) {
      ASSERT_EQ(c.models.size(), 2u);
      EXPECT_NEAR(c.models[0].theta + c.models[1].theta, 1.0, 1e-9);
      EXPECT_TRUE(std::isfinite(c.w));
    }
  }
}

// A general matrix whose rows all equal the weights is the default: the model-carrying path gives
// the default path's output.
TEST(ImfGmPhdJoint, GeneralMatrixWithRowsEqualToWeightsGivesTheDefaultOutput) {
  Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 5, 1);
  TrackingModel general = s.model;
  Matrix T(2, 2);
  T << 0.7, 0.3, 0.7, 0.3;
  general.imf.transition = T;
  auto a = make_gm_filter(FilterKind::kImfGmPhdJoint, s.model);
  auto b = make_gm_filter(FilterKind::kImfGmPhdJoint, general);
  for (int k = 1; k <= s.scans; ++k) {
    a->step(sim.measurements.at(k));
    b->step(sim.measurements.at(k));
    const auto ca = a->intensity(), cb = b->intensity();
    ASSERT_EQ(ca.size(), cb.size()) << "scan " << k;
    for (std::size_t i = 0; i < ca.size(); ++i) {
      EXPECT_NEAR(ca[i].w, cb[i].w, 1e-8 * std::max(1.0, ca[i].w));
      EXPECT_LT((ca[i].m - cb[i].m).norm(), 1e-6);
    }
  }
}

// Log-domain sums: a measurement a million units away under covariances of 1e-8 gives finite
// weights and model probabilities, not 0/0.
TEST(ImfGmPhdJoint, TinyCovariancesAndFarOutliersGiveFiniteWeights) {
  TrackingModel model = paper_scenario().model;
  model.measurement.noise.components = {{0.7, Vector::Zero(2), 1e-8 * Matrix::Identity(2, 2)},
                                        {0.3, Vector::Zero(2), 4e-8 * Matrix::Identity(2, 2)}};
  model.gating.enabled = false;
  auto f = make_gm_filter(FilterKind::kImfGmPhdJoint, model);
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
    }
    f->reduce();
  }
}

}  // namespace
}  // namespace imfphd
