#include "imfphd/sim/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "imfphd/core/error.hpp"

namespace imfphd {

Truth generate_truth(const Scenario& scenario) {
  scenario.validate();  // a target living past the last scan would index past the truth table
  Truth truth;
  truth.scans.resize(static_cast<std::size_t>(scenario.scans));
  const Matrix& F = scenario.model.motion.F;
  for (const auto& target : scenario.targets) {
    Vector x = target.initial_state;
    for (int k = target.born; k <= target.dies; ++k) {
      // x0 and F are finite (validate), but F^k x0 can overflow: that truth cannot be measured nor scored.
      if (!x.allFinite())
        throw InvalidArgument("target " + std::to_string(target.id) + ": its true state at scan " +
                              std::to_string(k) +
                              " is not finite (motion.F carries x0 beyond the largest double)");
      truth.scans[static_cast<std::size_t>(k - 1)].push_back({target.id, x});
      x = F * x;
    }
  }
  return truth;
}

MeasurementHistory generate_measurements(const Scenario& scenario, const Truth& truth, Rng& rng) {
  const auto& sensor = scenario.model.measurement;
  const auto& clutter = scenario.model.clutter;
  const MixtureSampler noise(sensor.noise);
  const Eigen::Index nz = sensor.dim();

  // A clutter point's box is drawn with probability proportional to its volume: relative
  // volumes where the volumes themselves overflow or underflow a double.
  std::vector<double> box_cumulative;
  double volume = 0.0;
  bool representable = true;  // every volume, and their sum, a positive finite double
  for (const auto& box : clutter.region.boxes) {
    const double v = box.volume();
    representable = representable && v > 0.0 && v < std::numeric_limits<double>::infinity();
    box_cumulative.push_back(volume += v);
  }
  if (!representable || !(volume < std::numeric_limits<double>::infinity())) {
    box_cumulative.clear();
    volume = 0.0;
    for (double v : clutter.region.relative_volumes()) box_cumulative.push_back(volume += v);
  }

  // The order of a scan's measurements is drawn from a stream of its own, seeded from a copy of
  // rng, so the measurements are the same draws whatever the order: shuffled, a file does not
  // tell which rows are detections (they would all come first, in target order).
  Rng order(mix_seed(Rng(rng)() ^ 0x6d6561732d6f7264ULL));

  MeasurementHistory history;
  history.scans.reserve(truth.scans.size());
  for (std::size_t k = 0; k < truth.scans.size(); ++k) {
    std::vector<Vector> Z;
    for (const auto& target : truth.scans[k])
      if (uniform01(rng) < sensor.p_D) {
        Z.push_back(sensor.H * target.x + noise(rng));
        if (!Z.back().allFinite())
          throw InvalidArgument("target " + std::to_string(target.id) + ": its measurement at scan " +
                                std::to_string(k + 1) +
                                " is not finite (H x + noise beyond the largest double)");
      }
    std::poisson_distribution<long> count(clutter.rate);
    const long clutter_count = clutter.rate > 0.0 ? count(rng) : 0;
    for (long c = 0; c < clutter_count; ++c) {
      const double pick = uniform01(rng) * volume;
      const auto b = std::min<std::size_t>(
          static_cast<std::size_t>(std::upper_bound(box_cumulative.begin(), box_cumulative.end(), pick) -
                                   box_cumulative.begin()),
          box_cumulative.size() - 1);
      const Box& box = clutter.region.boxes[b];
      Vector z(nz);
      for (Eigen::Index i = 0; i < nz; ++i) {
        const double u = uniform01(rng);
        const double width = box.upper[i] - box.lower[i];
        // A box wider than the largest double (bounds near +-DBL_MAX): interpolate without the width.
        z[i] = std::isfinite(width) ? box.lower[i] + u * width : (1.0 - u) * box.lower[i] + u * box.upper[i];
      }
      Z.push_back(z);
    }
    // Fisher-Yates, written out: std::shuffle's draws differ between standard libraries.
    for (std::size_t i = Z.size(); i > 1; --i)
      std::swap(Z[i - 1],
                Z[std::min(static_cast<std::size_t>(uniform01(order) * static_cast<double>(i)), i - 1)]);
    MeasurementSet scan(nz, static_cast<Eigen::Index>(Z.size()));
    for (std::size_t j = 0; j < Z.size(); ++j) scan.col(static_cast<Eigen::Index>(j)) = Z[j];
    history.scans.push_back(std::move(scan));
  }
  return history;
}

SimulatedRun simulate_run(const Scenario& scenario, std::uint64_t master_seed, std::uint64_t run) {
  Rng rng(derive_seed(master_seed, run));
  SimulatedRun out;
  out.truth = generate_truth(scenario);
  out.measurements = generate_measurements(scenario, out.truth, rng);
  return out;
}

}  // namespace imfphd
