// The indexed gate and the bucketed merge against the brute-force oracle: the paper scenario run
// through both paths must give the same components, bit for bit, after every scan, and the same
// again on two threads.
#include <gtest/gtest.h>

#include <algorithm>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

using Engine = GmPhdEngine<4, 2>;

MeasurementColumns<2> columns(const MeasurementSet& Z) {
  MeasurementColumns<2> out(2, Z.cols());
  if (Z.cols() > 0) out = Z;
  return out;
}

void expect_same(const Engine& a, const Engine& b, int k) {
  ASSERT_EQ(a.components().size(), b.components().size()) << "scan " << k;
  for (std::size_t j = 0; j < a.components().size(); ++j) {
    const auto& x = a.components()[j];
    const auto& y = b.components()[j];
    ASSERT_EQ(x.w, y.w) << "scan " << k << " component " << j;
    ASSERT_EQ(x.label, y.label) << "scan " << k << " component " << j;
    ASSERT_TRUE(x.m == y.m) << "scan " << k << " component " << j;
    ASSERT_TRUE(x.P == y.P) << "scan " << k << " component " << j;
    ASSERT_EQ(x.models.size(), y.models.size());
    for (std::size_t u = 0; u < x.models.size(); ++u) {
      ASSERT_EQ(x.models[u].theta, y.models[u].theta);
      ASSERT_TRUE(x.models[u].m == y.models[u].m);
      ASSERT_TRUE(x.models[u].P == y.models[u].P);
    }
  }
}

void run_both(GmModel<4, 2> model, GmUpdateRule rule, int scans = 100, const Scenario& s = paper_scenario()) {
  const auto sim = simulate_run(s, 7, 3);
  model.brute_force = true;
  model.threads = 1;
  Engine oracle(model, rule);
  model.brute_force = false;
  Engine fast(model, rule);
  model.threads = 2;
  Engine fast2(model, rule);
  std::size_t merged_somewhere = 0;
  for (int k = 1; k <= scans; ++k) {
    const auto Z = columns(sim.measurements.at(k));
    for (Engine* e : {&oracle, &fast, &fast2}) {
      e->predict();
      e->update(Z);
    }
    expect_same(oracle, fast, k);
    expect_same(oracle, fast2, k);
    const std::size_t before = oracle.components().size();
    for (Engine* e : {&oracle, &fast, &fast2}) e->reduce();
    merged_somewhere += before - oracle.components().size();
    expect_same(oracle, fast, k);
    expect_same(oracle, fast2, k);
    const auto a = oracle.extract();
    const auto b = fast.extract();
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_TRUE(a[i].x == b[i].x);
      EXPECT_EQ(a[i].label, b[i].label);
      // Heaviest first, though the mixture is kept in spatial order.
      if (i > 0) {
        EXPECT_GE(a[i - 1].w, a[i].w) << "scan " << k;
      }
    }
  }
  EXPECT_GT(merged_somewhere, 0u);  // the reduction had work to do
}

GmModel<4, 2> paper_model() {
  return GmModel<4, 2>::from(paper_scenario().model);
}

TEST(EngineExactness, IndexedImfGmPhdEqualsBruteForceOnPaperScenario) {
  run_both(paper_model(), GmUpdateRule::kImf);
}

TEST(EngineExactness, IndexedJointImfEqualsBruteForceOnPaperScenario) {
  run_both(paper_model(), GmUpdateRule::kImfJoint);
  TrackingModel m = paper_scenario().model;
  m.imf.transition = Matrix{{0.9, 0.1}, {0.2, 0.8}};
  run_both(GmModel<4, 2>::from(m), GmUpdateRule::kImfJoint, 40);
}

TEST(EngineExactness, IndexedMixtureGmPhdEqualsBruteForceOnPaperScenario) {
  run_both(paper_model(), GmUpdateRule::kMixture);
}

TEST(EngineExactness, IndexedGmPhdEqualsBruteForceOnPaperScenario) {
  const auto full = paper_model();
  run_both(full.with_single_noise(full.noise[0]), GmUpdateRule::kMixture);
  run_both(full.with_single_noise(full.noise[1]), GmUpdateRule::kMixture);
}

// The paper's scans hold fewer measurements than kIndexMeasurementsFrom, so they are gated
// without the measurement grid. A world of nine tiles has more in every scan: its gating looks the
// measurements up in the grid, and its pairs name their slots there.
TEST(EngineExactness, IndexedEqualsBruteForceOnATiledWorldGatedThroughTheGrid) {
  const Scenario s = tile_scenario(paper_scenario(), 9);
  const auto sim = simulate_run(s, 7, 3);
  for (int k = 1; k <= 40; ++k)
    ASSERT_GE(static_cast<std::size_t>(sim.measurements.at(k).cols()), kIndexMeasurementsFrom);
  TrackingModel with_transition = s.model;
  with_transition.imf.transition = Matrix{{0.9, 0.1}, {0.2, 0.8}};
  run_both(GmModel<4, 2>::from(s.model), GmUpdateRule::kImf, 40, s);
  run_both(GmModel<4, 2>::from(s.model), GmUpdateRule::kMixture, 40, s);
  run_both(GmModel<4, 2>::from(with_transition), GmUpdateRule::kImf, 25, s);
  run_both(GmModel<4, 2>::from(s.model), GmUpdateRule::kImfJoint, 40, s);
}

TEST(EngineExactness, IndexedImfWithTransitionMatrixEqualsBruteForce) {
  TrackingModel m = paper_scenario().model;
  m.imf.transition = Matrix{{0.9, 0.1}, {0.2, 0.8}};
  run_both(GmModel<4, 2>::from(m), GmUpdateRule::kImf, 40);
}

// update() does not build the terms below the prune threshold T. Against an engine that builds
// every term (T = 0) and is pruned at T by hand before reducing, the components must be the
// same, bit for bit, after every scan.
void expect_early_prune_is_exact(GmUpdateRule rule) {
  const Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 5, 1);
  GmModel<4, 2> model = paper_model();
  const double T = model.reduction.prune_threshold;
  ASSERT_GT(T, 0.0);
  Engine early(model, rule);
  model.reduction.prune_threshold = 0.0;
  Engine late(model, rule);
  std::size_t dropped = 0;
  for (int k = 1; k <= 60; ++k) {
    const auto Z = columns(sim.measurements.at(k));
    early.predict();
    late.predict();
    early.update(Z);
    late.update(Z);
    for (const auto& c : early.components()) ASSERT_GE(c.w, T) << "scan " << k;
    const std::size_t all = late.components().size();
    prune(late.components(), T);
    dropped += all - late.components().size();
    expect_same(late, early, k);
    early.reduce();
    late.reduce();
    expect_same(late, early, k);
  }
  EXPECT_GT(dropped, 0u);  // there were terms below T to skip
}

TEST(EngineExactness, UpdateSkipsExactlyTheTermsPruneWouldDrop) {
  expect_early_prune_is_exact(GmUpdateRule::kImf);
  expect_early_prune_is_exact(GmUpdateRule::kImfJoint);
  expect_early_prune_is_exact(GmUpdateRule::kMixture);
}

// On a tiled world every step runs in many chunks (several per thread, handed out as threads
// come free); the components must not depend on the thread count.
TEST(EngineExactness, TiledWorldGivesTheSameComponentsOnAnyThreadCount) {
  const Scenario s = tile_scenario(paper_scenario(), 9);
  const auto sim = simulate_run(s, 4, 0);
  for (GmUpdateRule rule : {GmUpdateRule::kImf, GmUpdateRule::kImfJoint, GmUpdateRule::kMixture}) {
    GmModel<4, 2> model = GmModel<4, 2>::from(s.model);
    model.threads = 1;
    Engine one(model, rule);
    model.threads = 2;
    Engine two(model, rule);
    model.threads = 5;
    Engine five(model, rule);
    model.threads = std::size_t{1} << 61;  // times the chunks per thread, it wrapped to 0 chunks
    Engine huge(model, rule);
    std::size_t largest = 0;
    for (int k = 1; k <= 30; ++k) {
      const auto Z = columns(sim.measurements.at(k));
      for (Engine* e : {&one, &two, &five, &huge}) {
        e->predict();
        e->update(Z);
      }
      largest = std::max(largest, one.components().size());
      expect_same(one, two, k);
      expect_same(one, five, k);
      expect_same(one, huge, k);
      for (Engine* e : {&one, &two, &five, &huge}) e->reduce();
      expect_same(one, two, k);
      expect_same(one, five, k);
      expect_same(one, huge, k);
    }
    EXPECT_GT(largest, 16u * 64u);  // enough components for 16 chunks of 64
  }
}

// A copy carries the state (mixture, labels, the model's moments under a transition matrix) but
// none of the scratch: copied mid-run, on one thread and on two, it must go on exactly as the
// original does, and stepping the copy must leave the original alone.
TEST(EngineExactness, CopyMidRunContinuesExactlyAsTheOriginal) {
  const Scenario s = tile_scenario(paper_scenario(), 4);
  const auto sim = simulate_run(s, 9, 0);
  TrackingModel with_transition = s.model;
  with_transition.imf.transition = Matrix{{0.9, 0.1}, {0.2, 0.8}};
  for (const TrackingModel& m : {s.model, with_transition})
    for (std::size_t threads : {1u, 2u}) {
      GmModel<4, 2> model = GmModel<4, 2>::from(m);
      model.threads = threads;
      Engine original(model, GmUpdateRule::kImf);
      const auto scan = [&](Engine& e, int k) {
        e.predict();
        e.update(columns(sim.measurements.at(k)));
        e.reduce();
      };
      for (int k = 1; k <= 25; ++k) scan(original, k);
      const std::vector<Engine::Component> at_copy = original.components();
      Engine copy(original);
      Engine assigned(model, GmUpdateRule::kMixture);
      scan(assigned, 1);  // state of its own, which the assignment must replace
      assigned = original;
      expect_same(original, copy, 25);
      EXPECT_EQ(copy.next_label(), original.next_label());
      scan(copy, 26);
      ASSERT_EQ(original.components().size(), at_copy.size());
      for (std::size_t j = 0; j < at_copy.size(); ++j)
        ASSERT_TRUE(original.components()[j].m == at_copy[j].m);
      for (int k = 26; k <= 40; ++k) {
        scan(original, k);
        if (k > 26) scan(copy, k);
        scan(assigned, k);
        expect_same(original, copy, k);
        expect_same(original, assigned, k);
      }
      EXPECT_GT(original.components().size(), 100u);
    }
}

// The engine on dynamic sizes (the path of every model but 4/2) against the fixed 4/2 one on the
// paper scenario: the same components, to round-off, and the same labels after every scan, also
// under a general IMF transition matrix (per-model moments carried over scans).
TEST(EngineExactness, DynamicSizeEngineMatchesTheFixedSizeOneOnThePaperScenario) {
  using DynamicEngine = GmPhdEngine<Eigen::Dynamic, Eigen::Dynamic>;
  Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 7, 0);
  TrackingModel general = s.model;
  general.imf.transition = (Matrix(2, 2) << 0.9, 0.1, 0.2, 0.8).finished();
  for (const TrackingModel& model : {s.model, general})
    for (GmUpdateRule rule : {GmUpdateRule::kMixture, GmUpdateRule::kImf}) {
      Engine fixed(GmModel<4, 2>::from(model), rule);
      DynamicEngine dynamic(GmModel<Eigen::Dynamic, Eigen::Dynamic>::from(model), rule);
      for (int k = 1; k <= 60; ++k) {
        const MeasurementSet& Z = sim.measurements.at(k);
        fixed.predict();
        fixed.update(columns(Z));
        fixed.reduce();
        dynamic.predict();
        dynamic.update(MeasurementColumns<Eigen::Dynamic>(Z));
        dynamic.reduce();
        ASSERT_EQ(fixed.components().size(), dynamic.components().size()) << "scan " << k;
        for (std::size_t j = 0; j < fixed.components().size(); ++j) {
          const auto& x = fixed.components()[j];
          const auto& y = dynamic.components()[j];
          ASSERT_NEAR(x.w, y.w, 1e-9 * std::max(1.0, x.w)) << "scan " << k << " component " << j;
          ASSERT_EQ(x.label, y.label) << "scan " << k << " component " << j;
          ASSERT_LT((x.m - y.m).norm(), 1e-9 * std::max(1.0, x.m.norm())) << "scan " << k;
          ASSERT_LT((x.P - y.P).norm(), 1e-9 * std::max(1.0, x.P.norm())) << "scan " << k;
          ASSERT_EQ(x.models.size(), y.models.size()) << "scan " << k;
        }
      }
    }
}

// The position-sensor path (H of unit rows, measurement_axes) against the general products with H,
// through the whole filter on the paper scenario: the same components to round-off, the same
// labels, for each update rule and under a transition matrix. from() sets the axes; the general
// engine has them reset.
TEST(EngineExactness, PositionSensorPathMatchesTheGeneralProductsWithH) {
  Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 11, 0);
  TrackingModel general = s.model;
  general.imf.transition = (Matrix(2, 2) << 0.9, 0.1, 0.2, 0.8).finished();
  for (const TrackingModel& model : {s.model, general})
    for (GmUpdateRule rule : {GmUpdateRule::kMixture, GmUpdateRule::kImf}) {
      GmModel<4, 2> picks = GmModel<4, 2>::from(model);
      ASSERT_TRUE(picks.axes.has_value());
      GmModel<4, 2> products = picks;
      products.axes.reset();
      Engine on_axes(picks, rule), with_H(products, rule);
      std::size_t compared = 0;
      for (int k = 1; k <= 100; ++k) {
        const auto Z = columns(sim.measurements.at(k));
        for (Engine* e : {&on_axes, &with_H}) {
          e->predict();
          e->update(Z);
          e->reduce();
        }
        ASSERT_EQ(on_axes.components().size(), with_H.components().size()) << "scan " << k;
        for (std::size_t j = 0; j < on_axes.components().size(); ++j) {
          const auto& x = on_axes.components()[j];
          const auto& y = with_H.components()[j];
          ASSERT_NEAR(x.w, y.w, 1e-9 * std::max(1.0, x.w)) << "scan " << k << " component " << j;
          ASSERT_EQ(x.label, y.label) << "scan " << k << " component " << j;
          ASSERT_LT((x.m - y.m).norm(), 1e-9 * std::max(1.0, x.m.norm())) << "scan " << k;
          ASSERT_LT((x.P - y.P).norm(), 1e-9 * std::max(1.0, x.P.norm())) << "scan " << k;
          ++compared;
        }
      }
      EXPECT_GT(compared, 2000u);
    }
}

}  // namespace
}  // namespace imfphd
