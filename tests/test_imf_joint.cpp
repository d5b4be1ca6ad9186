// IMF-GM-PHD with the joint normaliser (ALGORITHMS.md section 3b): the properties of its own; those
// it shares with the per-model rule are in test_imf_gm_phd.cpp, run for both.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/sim/simulate.hpp"
#include "three_model_world.hpp"

namespace imfphd {
namespace {

using testing::four_measurements;
using testing::three_model_engine_model;
using testing::three_priors;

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

}  // namespace
}  // namespace imfphd
