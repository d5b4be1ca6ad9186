#pragma once
// A sweep: the Monte Carlo experiment of monte_carlo.hpp at every point of a grid of one or two
// scenario keys (scenario_edit.hpp), with the same options, seed included, at every point. So two
// points differ only by the keys varied: with a key that changes no draw (a filter's tuning, say)
// every point sees the same truth and measurements.
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd {

// One key of the grid and its values, in the order given.
struct SweepAxis {
  std::string key;  // as scenario_edit.hpp writes keys: "clutter.rate", "noise[2].R*"
  std::vector<double> values;
};

// "KEY=V1,V2,...": values are decimal numbers (1, 0.5, 1e-3), spaces around them ignored. Throws
// InvalidArgument naming the text for a missing '=', an empty key, an empty list or item, a value
// that is not a finite number, or a value listed twice (numerically: 10 and 10.0 are one value).
SweepAxis parse_sweep_axis(std::string_view text);

struct SweepPoint {
  std::vector<double> values;      // one per axis
  Scenario scenario;               // the base scenario with the axes' keys set to `values`
  std::vector<std::string> notes;  // what else the edit changed (EditedScenario::notes)
};

struct SweepGrid {
  std::vector<SweepAxis> axes;
  std::vector<SweepPoint> points;  // every combination, the first axis slowest
};

// Builds every point's scenario, so that nothing runs unless all are valid. Throws InvalidArgument
// for no axis or more than two, two axes naming the same value (the same key twice, R* and R_diag*,
// a vector and one of its entries), two noise weights (setting one rescales the other), and any
// edit_scenario error, which names the axis's key and the value (`clutter.rate=-1: ...`).
SweepGrid make_sweep_grid(const Scenario& base, const std::vector<SweepAxis>& axes);

// "clutter.rate=10, measurement.p_D=0.9": a point as messages name it.
std::string point_label(const SweepGrid& grid, std::size_t point);

struct SweepPointResult {
  std::size_t point = 0;  // index into SweepGrid::points
  ExperimentResult result;
  double wall_seconds = 0.0;  // the point's experiment, noise fit included (differs between executions)
};

struct SweepResult {
  std::size_t points_requested = 0;
  // The points that completed every run, in grid order: 0..points.size()-1. A point the cancel
  // stopped part way is dropped, so that every point kept covers the same runs.
  std::vector<SweepPointResult> points;
  bool cancelled = false;  // fewer points than requested
};

// After each completed run: the points completed so far and the runs completed over the whole
// sweep (points_done * options.runs + the runs of the point in progress). Calls never overlap.
using SweepProgress = std::function<void(std::size_t points_done, std::size_t runs_done)>;

// Runs run_experiment(point.scenario, options) for every point in order; options.progress is not
// called (`progress` is). When *options.cancel becomes true, the point in progress stops after its
// runs in progress (and is dropped), and no other point starts. Exceptions of run_experiment
// propagate (the finished points are then lost, as an experiment's finished runs are).
SweepResult run_sweep(const SweepGrid& grid, const ExperimentOptions& options,
                      const SweepProgress& progress = {});

// make_sweep_grid, then run_sweep.
SweepResult run_sweep(const Scenario& base, const std::vector<SweepAxis>& axes,
                      const ExperimentOptions& options, const SweepProgress& progress = {});

}  // namespace imfphd
