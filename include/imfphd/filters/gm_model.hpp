#pragma once
// The tracking model converted once to the sizes the filter engine runs on (fixed 4/2 for the
// paper's model, dynamic otherwise), with the derived constants every scan needs.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>
#include <vector>

#include "imfphd/gaussian/gm_component.hpp"
#include "imfphd/models/tracking_model.hpp"

namespace imfphd {

template <int NX, int NZ>
struct NoiseTerm {
  double delta = 1.0;
  MeasurementVector<NZ> mu;
  MeasurementCovariance<NZ> R;
};

template <int NX>
struct SpawnTerm {
  double w = 0.0;
  StateCovariance<NX> F;
  StateVector<NX> d;
  StateCovariance<NX> Q;
};

template <int NX, int NZ>
struct GmModel {
  StateCovariance<NX> F, Q;
  double p_S = 1.0;
  std::vector<SpawnTerm<NX>> spawns;
  std::vector<GmComponent<NX>> births;  // labels are assigned when they enter
  MeasurementMatrix<NZ, NX> H;
  // The axes H reads when it is a position sensor's (measurement_axes), set by from(): the update
  // then picks coefficients instead of multiplying by H. Whoever changes H resets it.
  std::optional<MeasurementAxes<NZ>> axes;
  double p_D = 1.0;
  std::vector<NoiseTerm<NX, NZ>> noise;  // the filter's noise mixture (L terms)
  double kappa = 0.0;                    // clutter intensity lambda_c / |V|
  ReductionParameters reduction;
  double gate_threshold = std::numeric_limits<double>::infinity();  // chi2inv(P_G, nz), inf when off
  double extraction_threshold = 0.5;
  Matrix transition;  // IMF model transition matrix P~ (L x L)
  bool default_transition = true;
  std::size_t threads = 1;      // ExecutionParameters::threads
  bool brute_force = false;     // gate and merge by brute force (the exactness oracle)
  int merge_axes[2] = {0, -1};  // the state axes the bucketed merge indexes (H's position axes)

  static GmModel from(const TrackingModel& model) {
    model.validate();
    GmModel g;
    g.F = model.motion.F;
    g.Q = model.motion.Q;
    g.p_S = model.motion.p_S;
    for (const auto& s : model.spawns) g.spawns.push_back({s.w, s.F, s.d, s.Q});
    for (const auto& b : model.birth.components) {
      GmComponent<NX> c;
      c.w = b.weight;
      c.m = b.mean;
      c.P = b.covariance;
      g.births.push_back(std::move(c));
    }
    g.H = model.measurement.H;
    g.axes = measurement_axes<NZ, NX>(g.H);
    g.p_D = model.measurement.p_D;
    for (const auto& n : model.measurement.noise.components)
      g.noise.push_back({n.weight, n.mean, n.covariance});
    g.kappa = model.clutter.intensity();
    g.reduction = model.reduction;
    if (model.gating.enabled)
      g.gate_threshold =
          chi2_inverse_cdf(model.gating.probability, static_cast<int>(model.measurement_dim()));
    g.extraction_threshold = model.extraction.weight_threshold;
    g.threads = model.execution.threads;
    if (g.threads == 0) g.threads = std::max(1u, std::thread::hardware_concurrency());
    // The state axis each of the first two measurement coordinates mostly reads.
    for (Eigen::Index k = 0; k < std::min<Eigen::Index>(2, g.H.rows()); ++k) {
      Eigen::Index best = 0;
      g.H.row(k).cwiseAbs().maxCoeff(&best);
      g.merge_axes[k] = static_cast<int>(best);
    }
    if (g.merge_axes[1] == g.merge_axes[0]) g.merge_axes[1] = -1;
    const auto L = static_cast<Eigen::Index>(g.noise.size());
    g.transition.resize(L, L);
    for (Eigen::Index l = 0; l < L; ++l)
      for (Eigen::Index u = 0; u < L; ++u) g.transition(l, u) = g.noise[static_cast<std::size_t>(u)].delta;
    // A matrix the user gives always runs the general path (per-model moments carried over
    // scans), even if it equals the default: that is how the default path is checked.
    if (model.imf.transition) {
      g.default_transition = false;
      g.transition = *model.imf.transition;
    }
    return g;
  }

  // A single-Gaussian copy of this model with noise (mu, R): the GM-PHD baselines' view.
  GmModel with_single_noise(const NoiseTerm<NX, NZ>& term) const {
    GmModel g = *this;
    g.noise = {NoiseTerm<NX, NZ>{1.0, term.mu, term.R}};
    g.transition = Matrix::Ones(1, 1);
    g.default_transition = true;
    return g;
  }
};

}  // namespace imfphd
