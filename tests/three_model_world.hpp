#pragma once
// A small world for checking an update against its formulas written out: three noise models with
// different means and correlated covariances under the default transition matrix, three predicted
// components and four measurements; no gate and T = 0, so every term is built in a known order.
#include <limits>
#include <vector>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd::testing {

inline constexpr double kThreeDelta[3] = {0.5, 0.3, 0.2};      // the models' weights
inline constexpr double kThreeWeights[3] = {0.9, 0.05, 2e-3};  // the components' weights

inline GmModel<4, 2> three_model_engine_model() {
  GmModel<4, 2> model = GmModel<4, 2>::from(paper_scenario().model);
  model.noise.clear();
  const double mu[3][2] = {{0.0, 0.0}, {1.5, -0.5}, {-3.0, 2.0}};
  const double variance[3] = {1.0, 4.0, 25.0};
  for (int u = 0; u < 3; ++u) {
    NoiseTerm<4, 2> n;
    n.delta = kThreeDelta[u];
    n.mu << mu[u][0], mu[u][1];
    n.R = variance[u] * MeasurementCovariance<2>::Identity();
    n.R(0, 1) = n.R(1, 0) = 0.3 * variance[u];
    model.noise.push_back(n);
  }
  model.transition = Matrix(3, 3);
  for (int l = 0; l < 3; ++l)
    for (int u = 0; u < 3; ++u) model.transition(l, u) = kThreeDelta[u];
  model.kappa = 1e-4;
  model.reduction.prune_threshold = 0.0;
  model.gate_threshold = std::numeric_limits<double>::infinity();
  model.brute_force = true;
  return model;
}

inline std::vector<GmComponent<4>> three_priors() {
  std::vector<GmComponent<4>> prior(3);
  const double x[3][4] = {{20.0, 1.0, 30.0, -1.0}, {24.0, 0.0, 28.0, 0.5}, {60.0, -2.0, 10.0, 0.0}};
  for (std::size_t j = 0; j < 3; ++j) {
    prior[j].w = kThreeWeights[j];
    prior[j].m << x[j][0], x[j][1], x[j][2], x[j][3];
    StateCovariance<4> P = StateCovariance<4>::Identity() * (4.0 + 3.0 * static_cast<double>(j));
    P(0, 1) = P(1, 0) = P(2, 3) = P(3, 2) = 0.5;
    prior[j].P = P;
    prior[j].label = static_cast<Label>(j + 1);
  }
  return prior;
}

inline MeasurementColumns<2> four_measurements() {
  MeasurementColumns<2> Z(2, 4);
  Z << 21.0, 25.0, 58.0, 100.0, 29.0, 27.5, 11.0, 150.0;
  return Z;
}

}  // namespace imfphd::testing
