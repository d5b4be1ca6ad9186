#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/models/tracking_model.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd {
namespace {

// The validation message of `model`, or "" when it is valid.
std::string validation_error(const TrackingModel& model) {
  try {
    model.validate();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

TEST(TrackingModel, SpawnWeightMustBeFinite) {
  TrackingModel model = paper_scenario().model;
  model.spawns.push_back({std::numeric_limits<double>::infinity(), Matrix::Identity(4, 4), Vector::Zero(4),
                          Matrix::Identity(4, 4)});
  EXPECT_EQ(validation_error(model), "spawn 1: weight must be finite and >= 0");
  model.spawns[0].w = 0.1;
  EXPECT_EQ(validation_error(model), "");
}

// An infinite prune or extraction threshold passed and left every filter silently empty.
TEST(TrackingModel, PruneAndExtractionThresholdsMustBeFinite) {
  const double inf = std::numeric_limits<double>::infinity();
  TrackingModel model = paper_scenario().model;
  model.reduction.prune_threshold = inf;
  EXPECT_EQ(validation_error(model), "reduction.prune_threshold must be finite and >= 0");
  model = paper_scenario().model;
  model.extraction.weight_threshold = inf;
  EXPECT_EQ(validation_error(model), "extraction.weight_threshold must be finite and >= 0");
}

}  // namespace
}  // namespace imfphd
