#pragma once
// The particle PHD filter (Vo, Singh & Doucet 2005) with the exact mixture likelihood
// g(z|x) = sum_u delta_u N(z; H x + mu_u, R_u), a measurement-driven defensive birth proposal,
// systematic resampling and the extraction of Ristic, Clark & Vo 2010 (ALGORITHMS.md section 5).
//
// Scan order: predict() moves the particles (and spawns, if the model has spawn terms);
// update(Z) first draws this scan's birth particles, because the birth proposal needs Z, then
// weights every particle by the PHD update; reduce() resamples to min(ceil(rho W), N_max)
// particles of equal weight, keeping the total mass W; extract() returns the estimates computed
// by the last update (empty between predict() and update()).
//
// Labels: each particle carries a label inherited through prediction and resampling. Birth
// particles drawn from the prior part of the proposal get one fresh label per birth component,
// those drawn from the Kalman-conditioned part one fresh label per measurement of their scan;
// spawned particles one fresh label per spawn term and scan. An estimate's label is the label
// holding the largest share of W_z, so a target keeps the label of the births that started it.
// When one cluster explains two measurements, the heavier estimate keeps the label and the other
// takes a fresh one, as do the particles whose largest share went to it: the estimates of one
// scan carry distinct labels, and the fresh label stays with its part of the cluster.
//
// Random numbers come from Rng(model.smc.seed) owned by the filter; clone() copies its state.
// The filter is single-threaded, so results do not depend on the thread count.
#include <memory>
#include <vector>

#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {

// Weighted particles: the intensity is sum_i w_i delta(x - x_i).
struct ParticleSet {
  Matrix x;                  // nx x N, one particle per column
  std::vector<double> w;     // N weights
  std::vector<Label> label;  // N labels (may be empty: kNoLabel for every particle)

  std::size_t size() const { return w.size(); }
  double mass() const;
};

class SmcPhdFilter : public PhdFilter {
 public:
  virtual ParticleSet particles() const = 0;
  // Replaces the intensity (for example a prior); births for the next update are drawn only
  // after the next predict(). Throws InvalidArgument on mismatched sizes or non-finite values.
  virtual void set_particles(const ParticleSet& particles) = 0;
};

// Throws InvalidArgument if the model is invalid or model.smc has rho = 0 or N_max = 0.
// Spawning is supported: one spawned particle per (particle, spawn term) per predict.
std::unique_ptr<SmcPhdFilter> make_smc_phd_filter(const TrackingModel& model);

// The birth particles one update(Z) of a filter for `model` draws (N_b per birth component in
// all, from the defensive proposal of section 5 with importance weights gamma / (N q)), with
// labels starting at 1. Exposed so the proposal can be tested on its own.
ParticleSet draw_birth_particles(const TrackingModel& model, const MeasurementSet& Z, Rng& rng);

}  // namespace imfphd
