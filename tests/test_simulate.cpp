#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

TEST(Simulate, ScenarioShortenedBelowATargetsLifeIsRejectedNotOverrun) {
  Scenario s = paper_scenario();
  s.scans = 60;  // targets 2-4 live until scan 100
  EXPECT_THROW(generate_truth(s), InvalidArgument);
  EXPECT_THROW(simulate_run(s, 1, 0), InvalidArgument);
}

// x0 and F are finite, but F^k x0 can overflow: the truth then names the target and the scan
// (run failed later in the filter, "measurement 8 has a non-finite coordinate", naming neither).
TEST(Simulate, TruthThatOverflowsNamesTheTargetAndTheScan) {
  Scenario s = paper_scenario();
  s.targets.resize(1);
  s.targets[0].initial_state << 1.7e308, 1e308, 20.0, 1.0;
  try {
    (void)simulate_run(s, 1, 0);
    FAIL() << "an overflowing truth was simulated";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(
        std::string(e.what()).find("target " + std::to_string(s.targets[0].id) + ": its true state at scan " +
                                   std::to_string(s.targets[0].born + 1) + " is not finite"),
        std::string::npos)
        << e.what();
  }
}

// Regression: a box from -1.5e308 to 1.5e308 is valid (finite bounds, upper > lower), but its
// width overflows to inf, so lower + u * width drew clutter at +-inf and simulate failed writing meas.csv.
TEST(Simulate, ClutterOnABoxWiderThanTheLargestDoubleIsFiniteAndInsideIt) {
  Scenario s = paper_scenario();
  s.scans = 5;
  s.targets.clear();
  s.model.clutter.rate = 50.0;
  const Box box{Vector{{-1.5e308, -1.5e308}}, Vector{{1.5e308, 1.5e308}}};
  s.model.clutter.region.boxes = {box};
  const auto run = simulate_run(s, 4, 0);
  Eigen::Index points = 0;
  for (const MeasurementSet& Z : run.measurements.scans) {
    points += Z.cols();
    for (Eigen::Index j = 0; j < Z.cols(); ++j) {
      ASSERT_TRUE(Z.col(j).allFinite()) << Z.col(j).transpose();
      EXPECT_TRUE(box.contains(Z.col(j))) << Z.col(j).transpose();
    }
  }
  EXPECT_GT(points, 100);
}

// Regression: two boxes of volume 1e400 summed to inf, so every clutter point was drawn as if at
// the end of the cumulative volumes: all of them in the last box, here a unit square, where
// nearly none belong.
TEST(Simulate, ClutterBoxIsChosenByVolumeWhenTheTotalVolumeOverflows) {
  Scenario s = paper_scenario();
  s.scans = 5;
  s.targets.clear();
  s.model.clutter.rate = 50.0;
  const Box huge{Vector{{0.0, 0.0}}, Vector{{1e200, 1e200}}};
  const Box unit{Vector{{-2.0, -2.0}}, Vector{{-1.0, -1.0}}};
  s.model.clutter.region.boxes = {huge, unit};
  const auto run = simulate_run(s, 4, 0);
  Eigen::Index points = 0, in_unit = 0;
  for (const MeasurementSet& Z : run.measurements.scans)
    for (Eigen::Index j = 0; j < Z.cols(); ++j) {
      ++points;
      in_unit += unit.contains(Z.col(j)) ? 1 : 0;
      EXPECT_TRUE(huge.contains(Z.col(j)) || unit.contains(Z.col(j))) << Z.col(j).transpose();
    }
  EXPECT_GT(points, 100);
  EXPECT_EQ(in_unit, 0);
}

// The clutter density of a region whose volume overflows (or underflows) a double is rate over
// the volume all the same: 1e100 / 2e400, where rate / inf gave 0; and 1e-300 / 1e-400, where
// rate / 0 gave the largest double.
TEST(ClutterModel, IntensityIsRightWhenTheVolumeOverflowsOrUnderflows) {
  ClutterModel big;
  big.rate = 1e100;
  big.region.boxes = {Box{Vector{{0.0, 0.0}}, Vector{{1e200, 1e200}}},
                      Box{Vector{{-1e200, 0.0}}, Vector{{0.0, 1e200}}}};
  EXPECT_NEAR(big.intensity() / 5e-301, 1.0, 1e-12);
  ClutterModel small;
  small.rate = 1e-300;
  small.region.boxes = {Box{Vector{{0.0, 0.0}}, Vector{{1e-200, 1e-200}}}};
  EXPECT_NEAR(small.intensity() / 1e100, 1.0, 1e-12);
  ClutterModel paper = paper_scenario().model.clutter;
  EXPECT_EQ(paper.intensity(), 10.0 / 40000.0);  // the plain quotient where the volume is a double
}

TEST(PaperScenario, TruthMatchesTheTableOfAlgorithmsSection8) {
  const Scenario s = paper_scenario();
  const Truth truth = generate_truth(s);
  ASSERT_EQ(truth.scan_count(), 100);
  struct Row {
    int id, born, dies;
    double px, vx, py, vy;
  };
  const Row table[] = {{1, 1, 70, 20, 1.5, 20, 1.0},
                       {2, 1, 100, 180, -1.0, 30, 1.4},
                       {3, 20, 100, 30, 1.3, 170, -1.2},
                       {4, 40, 100, 100, 0.2, 20, 1.5}};
  for (int k = 1; k <= 100; ++k) {
    std::size_t live = 0;
    for (const auto& r : table) {
      if (k < r.born || k > r.dies) continue;
      ++live;
      const double t = k - r.born;
      bool found = false;
      for (const auto& target : truth.at(k)) {
        if (target.id != r.id) continue;
        found = true;
        EXPECT_NEAR(target.x[0], r.px + r.vx * t, 1e-9);
        EXPECT_NEAR(target.x[1], r.vx, 1e-12);
        EXPECT_NEAR(target.x[2], r.py + r.vy * t, 1e-9);
        EXPECT_NEAR(target.x[3], r.vy, 1e-12);
      }
      EXPECT_TRUE(found) << "target " << r.id << " at scan " << k;
    }
    EXPECT_EQ(truth.at(k).size(), live) << "scan " << k;
  }
}

TEST(PaperScenario, MeanMeasurementCountIsDetectedTargetsPlusClutter) {
  const Scenario s = paper_scenario();
  const int runs = 200;
  double total = 0.0;
  double expected = 0.0;
  for (int run = 0; run < runs; ++run) {
    const auto sim = simulate_run(s, 99, static_cast<std::uint64_t>(run));
    for (int k = 1; k <= s.scans; ++k) {
      total += static_cast<double>(sim.measurements.at(k).cols());
      expected +=
          s.model.measurement.p_D * static_cast<double>(sim.truth.at(k).size()) + s.model.clutter.rate;
    }
  }
  // Per scan the count has variance ~ 10 (Poisson clutter) + n p(1-p); over 20,000 scans the
  // mean's standard error is about sqrt(10.1 / 20000) = 0.022 per scan; allow 5 sigma.
  const double scans = runs * s.scans;
  EXPECT_NEAR(total / scans, expected / scans, 5.0 * std::sqrt(10.1 / scans));
}

TEST(PaperScenario, SameSeedAndRunGiveTheSameMeasurementsAndRunsDiffer) {
  const Scenario s = paper_scenario();
  const auto a = simulate_run(s, 7, 3), b = simulate_run(s, 7, 3), c = simulate_run(s, 7, 4);
  ASSERT_EQ(a.measurements.scan_count(), 100);
  bool differs = false;
  for (int k = 1; k <= 100; ++k) {
    EXPECT_EQ(a.measurements.at(k), b.measurements.at(k));
    differs = differs || a.measurements.at(k).cols() != c.measurements.at(k).cols() ||
              a.measurements.at(k) != c.measurements.at(k);
  }
  EXPECT_TRUE(differs);
}

TEST(PaperScenario, NoiseModesAreSharedByBothCoordinates) {
  Scenario s = paper_scenario();
  s.model.clutter.rate = 0.0;
  s.model.measurement.p_D = 1.0;
  int small = 0, both_small = 0;
  for (int run = 0; run < 20; ++run) {
    const auto sim = simulate_run(s, 1, static_cast<std::uint64_t>(run));
    for (int k = 1; k <= s.scans; ++k)
      for (Eigen::Index i = 0; i < sim.measurements.at(k).cols(); ++i) {
        // The scan's measurements come in a random order: each is paired with the nearest target
        // (the paper's targets lie far apart next to the noise).
        const Vector z = sim.measurements.at(k).col(i);
        Vector r = z - s.model.measurement.H * sim.truth.at(k).front().x;
        for (const auto& target : sim.truth.at(k)) {
          const Vector d = z - s.model.measurement.H * target.x;
          if (d.squaredNorm() < r.squaredNorm()) r = d;
        }
        const bool sx = std::abs(r[0]) < 0.5, sy = std::abs(r[1]) < 0.5;
        small += sx;
        both_small += sx && sy;
      }
  }
  // Joint mode: a small x-noise (inlier) almost always comes with a small y-noise.
  EXPECT_GT(both_small, 0.95 * small);
}

// The rows of a scan do not give the detections away: they come in a random order.
TEST(PaperScenario, MeasurementsOfAScanComeInARandomOrderOfTheSameDraws) {
  Scenario s = paper_scenario();
  s.model.clutter.rate = 20.0;
  s.model.measurement.p_D = 1.0;
  const auto sim = simulate_run(s, 3, 0);
  int detections_first = 0, scans = 0;
  for (int k = 1; k <= s.scans; ++k) {
    const auto& Z = sim.measurements.at(k);
    const auto& live = sim.truth.at(k);
    if (live.empty() || Z.cols() <= static_cast<Eigen::Index>(live.size())) continue;
    ++scans;
    // Were the rows in drawing order, the first |live| would be the detections, each within four
    // sigmas of the wider noise mode (10) of its target.
    bool first_are_detections = true;
    for (std::size_t i = 0; i < live.size(); ++i) {
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& target : live)
        nearest = std::min(nearest,
                           (Z.col(static_cast<Eigen::Index>(i)) - s.model.measurement.H * target.x).norm());
      first_are_detections = first_are_detections && nearest < 40.0;
    }
    detections_first += first_are_detections;
  }
  ASSERT_GT(scans, 50);
  // 20 clutter points on 200 x 200 against 2-4 targets: shuffled, the first rows all lie that near
  // a target in well under half of the scans.
  EXPECT_LT(detections_first, scans / 2);
}

TEST(Tiling, CopiesTargetsBirthsAndClutterAcrossANearSquareGrid) {
  const Scenario base = paper_scenario();
  const Scenario tiled = tile_scenario(base, 10);
  EXPECT_EQ(tiled.targets.size(), 40u);
  EXPECT_EQ(tiled.model.birth.components.size(), 40u);
  EXPECT_EQ(tiled.model.clutter.region.boxes.size(), 10u);
  EXPECT_DOUBLE_EQ(tiled.model.clutter.rate, 100.0);
  EXPECT_EQ(tiled.model.reduction.max_components, 1000u);
  EXPECT_DOUBLE_EQ(tiled.model.clutter.intensity(), base.model.clutter.intensity());
  // 4 columns: tile 5 sits in column 1, row 1, so its first target is shifted by (200, 200).
  EXPECT_DOUBLE_EQ(tiled.targets[20].initial_state[0], base.targets[0].initial_state[0] + 200.0);
  EXPECT_DOUBLE_EQ(tiled.targets[20].initial_state[2], base.targets[0].initial_state[2] + 200.0);
  EXPECT_DOUBLE_EQ(tiled.targets[20].initial_state[1], base.targets[0].initial_state[1]);
  tiled.validate();
}

// Tiles shift the ids by their span, whatever the first id: ids from 0 met the next tile's (0..3
// then 3..6), and the tiled world failed its own validation. Ids that would overflow are refused.
TEST(Tiling, TargetIdsStayUniqueFromAnyFirstIdAndNeverOverflow) {
  Scenario base = paper_scenario();
  for (std::size_t i = 0; i < base.targets.size(); ++i) base.targets[i].id = static_cast<int>(i);  // 0..3
  const Scenario tiled = tile_scenario(base, 9);
  std::set<int> ids;
  for (const auto& t : tiled.targets) ids.insert(t.id);
  EXPECT_EQ(ids.size(), tiled.targets.size());
  EXPECT_EQ(*ids.begin(), 0);
  EXPECT_EQ(*ids.rbegin(), 35);
  tiled.validate();
  // Paper ids 1..4: tile 1 holds 5..8, as before.
  const Scenario paper_tiled = tile_scenario(paper_scenario(), 2);
  EXPECT_EQ(paper_tiled.targets[4].id, 5);
  EXPECT_EQ(paper_tiled.targets[7].id, 8);

  base.targets[3].id = std::numeric_limits<int>::max() / 4;
  EXPECT_NO_THROW(tile_scenario(base, 3));
  EXPECT_THROW(tile_scenario(base, 5), InvalidArgument);
}

}  // namespace
}  // namespace imfphd
