#pragma once
// Everything a filter assumes about the world: motion, births, sensor, clutter, and tuning.
#include <vector>

#include "imfphd/models/birth_model.hpp"
#include "imfphd/models/clutter_model.hpp"
#include "imfphd/models/filter_parameters.hpp"
#include "imfphd/models/measurement_model.hpp"
#include "imfphd/models/motion_model.hpp"

namespace imfphd {

struct TrackingModel {
  MotionModel motion;
  std::vector<SpawnModel> spawns;
  BirthModel birth;
  MeasurementModel measurement;
  ClutterModel clutter;
  ReductionParameters reduction;
  GatingParameters gating;
  ExtractionParameters extraction;
  ImfParameters imf;
  SmcParameters smc;
  ExecutionParameters execution;

  Eigen::Index state_dim() const { return motion.dim(); }
  Eigen::Index measurement_dim() const { return measurement.dim(); }
  // Throws InvalidArgument naming the first inconsistent or out-of-range part.
  void validate() const;
};

}  // namespace imfphd
