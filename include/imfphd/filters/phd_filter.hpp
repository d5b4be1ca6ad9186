#pragma once
// The filters' common interface: a PHD filter is a value-like object holding its intensity
// between scans. The steps can be called one by one or together through step().
#include <memory>
#include <vector>

#include "imfphd/core/estimate.hpp"
#include "imfphd/filters/filter_kind.hpp"
#include "imfphd/gaussian/gm_component.hpp"
#include "imfphd/models/tracking_model.hpp"
#include "imfphd/core/truth.hpp"

namespace imfphd {

class PhdFilter {
 public:
  virtual ~PhdFilter() = default;

  virtual FilterKind kind() const = 0;
  virtual void predict() = 0;
  // GM filters do not build the terms whose weight is below the prune threshold T: reduce()
  // would drop them first, so the reduced intensity is the same. Throws InvalidArgument when Z
  // has columns but not measurement_dim() rows, or a measurement has a NaN or infinite coordinate.
  virtual void update(const MeasurementSet& Z) = 0;
  // Throws InvalidArgument as update(Z) would for a Z it refuses, and changes nothing.
  virtual void check_measurements(const MeasurementSet& Z) const { (void)Z; }
  // GM filters: prune, merge, cap. Particle filters: resample.
  virtual void reduce() = 0;
  virtual std::vector<TargetEstimate> extract() const = 0;
  // Expected number of targets: the intensity's total mass.
  virtual double expected_target_count() const = 0;
  // Number of Gaussian components or particles held.
  virtual std::size_t size() const = 0;
  // An independent copy of the whole filter state (a snapshot).
  virtual std::unique_ptr<PhdFilter> clone() const = 0;

  // One scan: predict, update with Z, reduce, extract. A Z that update() would refuse is refused
  // before the prediction, so a failed step leaves the filter as it was.
  std::vector<TargetEstimate> step(const MeasurementSet& Z) {
    check_measurements(Z);
    predict();
    update(Z);
    reduce();
    return extract();
  }
};

// The Gaussian-mixture filters also expose their intensity.
class GmPhdFilter : public PhdFilter {
 public:
  virtual std::vector<IntensityComponent> intensity() const = 0;
  // Replaces the intensity (for example a prior); components without a label get fresh ones.
  // Components may share a label (one track's mixture): extract() reports them as they are until
  // the next reduce() (or step()) gives the lighter reported ones fresh labels.
  // Throws InvalidArgument, leaving the intensity as it was, unless every component has a finite
  // weight >= 0, a finite mean of the state dimension and a symmetric positive-definite covariance,
  // and its per-model moments are empty or, where the filter carries them (IMF-GM-PHD under a
  // non-default transition matrix), one per noise model with theta in [0, 1] summing to 1 (within
  // 1e-6) and valid moments.
  virtual void set_intensity(const std::vector<IntensityComponent>& components) = 0;
};

// Builds a filter for `model`, whose measurement noise is the mixture the filter assumes
// (GM-PHD baselines reduce it to one Gaussian as ALGORITHMS.md section 2 says). The engine runs
// on fixed-size matrices when the model has 4 states and 2 measurement dimensions.
std::unique_ptr<PhdFilter> make_filter(FilterKind kind, const TrackingModel& model);
std::unique_ptr<GmPhdFilter> make_gm_filter(FilterKind kind, const TrackingModel& model);

// Runs the filter over every scan and collects the estimates.
EstimateHistory run_filter(PhdFilter& filter, const MeasurementHistory& measurements);

}  // namespace imfphd
