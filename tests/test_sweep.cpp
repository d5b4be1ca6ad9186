#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/experiment/sweep.hpp"
#include "imfphd/io/scenario_edit.hpp"
#include "imfphd/io/scenario_toml.hpp"

namespace imfphd {
namespace {

// The paper's scenario cut to 12 scans with the oracle mixture, so each run takes milliseconds.
Scenario short_scenario() {
  Scenario s = paper_scenario();
  s.scans = 12;
  for (auto& t : s.targets) t.dies = std::min(t.dies, s.scans);
  std::erase_if(s.targets, [&](const TargetSpec& t) { return t.born > s.scans; });
  s.noise_fit.oracle = true;
  return s;
}

Scenario three_components() {
  return read_scenario_toml(std::string(IMFPHD_TEST_DATA_DIR) + "/scenarios/three_noise_components.toml");
}

ExperimentOptions small_options() {
  ExperimentOptions o;
  o.runs = 2;
  o.seed = 9;
  o.threads = 1;
  o.filters = {FilterKind::kGmPhdNominal, FilterKind::kImfGmPhd, FilterKind::kMixtureGmPhd};
  return o;
}

// The message of the InvalidArgument that `f` throws ("" when it throws none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::function<void()>& f, const std::string& part) {
  const std::string message = error_of(f);
  EXPECT_NE(message.find(part), std::string::npos) << "expected '" << part << "' in: '" << message << "'";
}

constexpr double ScanMetrics::*kFields[] = {
    &ScanMetrics::ospa,        &ScanMetrics::ospa_localisation,  &ScanMetrics::ospa_cardinality,
    &ScanMetrics::gospa,       &ScanMetrics::gospa_localisation, &ScanMetrics::gospa_missed,
    &ScanMetrics::gospa_false, &ScanMetrics::true_cardinality,   &ScanMetrics::estimated_cardinality,
};

void expect_same_summaries(const ExperimentResult& a, const ExperimentResult& b) {
  ASSERT_EQ(a.runs_completed, b.runs_completed);
  ASSERT_EQ(a.filters.size(), b.filters.size());
  for (std::size_t f = 0; f < a.filters.size(); ++f) {
    const FilterSummary& x = a.filters[f];
    const FilterSummary& y = b.filters[f];
    EXPECT_EQ(x.name, y.name);
    for (const auto field : kFields) EXPECT_EQ(x.mean.*field, y.mean.*field) << x.name;
    EXPECT_EQ(x.cardinality_error, y.cardinality_error) << x.name;
    ASSERT_EQ(x.scans.size(), y.scans.size());
    for (std::size_t i = 0; i < x.scans.size(); ++i) {
      for (const auto field : kFields) {
        EXPECT_EQ(x.scans[i].mean.*field, y.scans[i].mean.*field) << x.name << " scan " << i + 1;
        EXPECT_EQ(x.scans[i].std_dev.*field, y.scans[i].std_dev.*field) << x.name << " scan " << i + 1;
      }
      EXPECT_EQ(x.scans[i].cardinality_error_mean, y.scans[i].cardinality_error_mean);
    }
  }
}

TEST(SweepEdit, EditedScenarioEqualsTheScenarioEditedByHand) {
  const Scenario base = short_scenario();
  Scenario hand = base;
  hand.model.clutter.rate = 20.0;
  hand.model.measurement.p_D = 0.9;
  hand.model.clutter.region.boxes[0].upper[0] = 150.0;
  const EditedScenario edited = edit_scenario(
      base, {{"clutter.rate", 20.0}, {"measurement.p_D", 0.9}, {"clutter.region.upper[1]", 150.0}});
  // The writer is exact, so equal documents are equal scenarios, every double bit for bit.
  EXPECT_EQ(scenario_to_toml(edited.scenario), scenario_to_toml(hand));
  EXPECT_TRUE(edited.notes.empty());
}

TEST(Sweep, PointGivesTheSameSummariesAsAnExperimentOnTheScenarioEditedByHand) {
  const Scenario base = short_scenario();
  const SweepResult sweep = run_sweep(base, {{"clutter.rate", {5.0, 20.0}}}, small_options());
  ASSERT_EQ(sweep.points.size(), 2u);
  EXPECT_FALSE(sweep.cancelled);
  for (std::size_t p = 0; p < 2; ++p) {
    Scenario hand = base;
    hand.model.clutter.rate = p == 0 ? 5.0 : 20.0;
    EXPECT_EQ(sweep.points[p].point, p);
    expect_same_summaries(sweep.points[p].result, run_experiment(hand, small_options()));
  }
}

TEST(SweepGrid, TwoKeysMakeEveryCombinationFirstKeySlowest) {
  const SweepGrid grid = make_sweep_grid(
      short_scenario(), {{"clutter.rate", {5.0, 20.0}}, {"measurement.p_D", {0.8, 0.9, 0.95}}});
  ASSERT_EQ(grid.points.size(), 6u);
  EXPECT_EQ(grid.points[4].values, (std::vector<double>{20.0, 0.9}));
  EXPECT_EQ(grid.points[4].scenario.model.clutter.rate, 20.0);
  EXPECT_EQ(grid.points[4].scenario.model.measurement.p_D, 0.9);
  EXPECT_EQ(point_label(grid, 4), "clutter.rate=20, measurement.p_D=0.9");
}

TEST(SweepGrid, UnknownKeyIsAnErrorNamingItWithTheTablesKeys) {
  const Scenario base = short_scenario();
  const std::string message = error_of([&] { make_sweep_grid(base, {{"clutter.rat", {1.0}}}); });
  EXPECT_NE(message.find("unknown key 'clutter.rat'"), std::string::npos) << message;
  EXPECT_NE(message.find("rate, region"), std::string::npos) << message;
  expect_error([&] { make_sweep_grid(base, {{"noise[3].w", {0.5}}}); }, "noise has 2 entries, so no [3]");
  expect_error([&] { make_sweep_grid(base, {{"name", {1.0}}}); }, "name is a string");
  expect_error([&] { make_sweep_grid(base, {{"noise[2].R_diag", {1.0}}}); }, "noise[2].R_diag*=FACTOR");
  expect_error([&] { make_sweep_grid(base, {{"clutter..rate", {1.0}}}); }, "'clutter..rate': not a key");
}

TEST(SweepGrid, OutOfRangeValuesAreErrorsNamingKeyAndValue) {
  const Scenario base = short_scenario();
  expect_error(
      [&] {
        make_sweep_grid(base, {{"clutter.rate", {5.0, -1.0}}});
      },
      "clutter.rate=-1: clutter.rate must be >= 0");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"measurement.p_D", {1.5}}});
      },
      "measurement.p_D=1.5: measurement.p_D must be a probability in [0, 1]");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"noise[1].R*", {-1.0}}});
      },
      "noise[1].R*=-1: noise[1].R_diag must be symmetric positive definite");
}

TEST(SweepGrid, IntegerKeysTakeOnlyIntegralValues) {
  const Scenario base = short_scenario();
  expect_error(
      [&] {
        make_sweep_grid(base, {{"scans", {12.5}}});
      },
      "scans=12.5: scans is an integer, got 12.5");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"reduction.max_components", {1.5}}});
      },
      "reduction.max_components is an integer");
  const SweepGrid grid = make_sweep_grid(base, {{"scans", {20.0}}, {"reduction.max_components", {50.0}}});
  EXPECT_EQ(grid.points[0].scenario.scans, 20);
  EXPECT_EQ(grid.points[0].scenario.model.reduction.max_components, 50u);
}

TEST(SweepAxisText, UnparsableValueListsAreErrorsNamingTheText) {
  const SweepAxis axis = parse_sweep_axis(" clutter.rate = 5, 1e1 ,+20");
  EXPECT_EQ(axis.key, "clutter.rate");
  EXPECT_EQ(axis.values, (std::vector<double>{5.0, 10.0, 20.0}));
  expect_error([] { parse_sweep_axis("clutter.rate"); }, "'clutter.rate': expected KEY=V1,V2,...");
  expect_error([] { parse_sweep_axis("=5"); }, "no key before '='");
  expect_error([] { parse_sweep_axis("clutter.rate="); }, "clutter.rate=: no values");
  expect_error([] { parse_sweep_axis("clutter.rate=5,,10"); }, "clutter.rate=5,,10: empty value");
  expect_error([] { parse_sweep_axis("clutter.rate=5,abc"); },
               "clutter.rate=5,abc: 'abc' is not a finite number");
  expect_error([] { parse_sweep_axis("clutter.rate=inf"); }, "'inf' is not a finite number");
  expect_error([] { parse_sweep_axis("clutter.rate=10,10.0"); }, "the value 10 is listed twice");
}

TEST(SweepGrid, TheSameValueVariedTwiceIsAnError) {
  const Scenario base = three_components();
  expect_error(
      [&] {
        make_sweep_grid(base, {{"clutter.rate", {1.0}}, {"clutter.rate", {2.0}}});
      },
      "'clutter.rate' is varied twice");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"noise[1].R*", {2.0}}, {"noise[1].R_diag*", {3.0}}});
      },
      "name the same value (noise[1].R_diag*)");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"noise[1].R_diag*", {2.0}}, {"noise[1].R_diag[2]", {3.0}}});
      },
      "change the same values");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"noise[1].w", {0.5}}, {"noise[2].w", {0.2}}});
      },
      "setting one noise weight rescales the others");
  expect_error(
      [&] {
        make_sweep_grid(base, {{"scans", {20.0}}, {"scans", {30.0}}, {"clutter.rate", {1.0}}});
      },
      "one or two keys, got 3");
}

TEST(Sweep, EveryPointIsCheckedBeforeAnyRun) {
  std::size_t calls = 0;
  const std::string message = error_of([&] {
    run_sweep(short_scenario(), {{"clutter.rate", {5.0, 20.0}}, {"measurement.p_D", {0.9, 1.5}}},
              small_options(), [&calls](std::size_t, std::size_t) { ++calls; });
  });
  EXPECT_NE(message.find("measurement.p_D=1.5"), std::string::npos) << message;
  EXPECT_EQ(calls, 0u);
}

TEST(SweepEdit, NoiseWeightRescalesTheOthersInProportion) {
  const Scenario base = three_components();  // weights 0.6, 0.3, 0.1
  const EditedScenario edited = edit_scenario(base, {{"noise[1].w", 0.2}});
  const auto& c = edited.scenario.model.measurement.noise.components;
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].weight, 0.2);
  EXPECT_NEAR(c[0].weight + c[1].weight + c[2].weight, 1.0, 1e-15);
  EXPECT_NEAR(c[1].weight / c[2].weight, 3.0, 1e-12);
  EXPECT_NEAR(c[1].weight, 0.6, 1e-15);
  ASSERT_EQ(edited.notes.size(), 1u);
  EXPECT_NE(edited.notes[0].find("noise[1].w=0.2: the other noise weights are scaled by 2"),
            std::string::npos)
      << edited.notes[0];
  // Nothing else changes.
  EXPECT_EQ(c[1].covariance, base.model.measurement.noise.components[1].covariance);

  expect_error(
      [&] {
        edit_scenario(base, {{"noise[2].w", 1.5}});
      },
      "noise[2].w=1.5: noise[2].w must be in [0, 1]");
  const EditedScenario all = edit_scenario(base, {{"noise[3].w", 1.0}});
  EXPECT_EQ(all.scenario.model.measurement.noise.components[0].weight, 0.0);
  expect_error(
      [&] {
        edit_scenario(all.scenario, {{"noise[3].w", 0.5}});
      },
      "the other noise weights are all 0");
  Scenario one = short_scenario();
  one.model.measurement.noise.components.resize(1);
  one.model.measurement.noise.components[0].weight = 1.0;
  expect_error([&] { edit_scenario(one, {{"noise[1].w", 0.5}}); }, "noise[1].w is the only noise weight");
}

// Fewer scans cut the targets to the shorter world (last scans clipped, later births dropped),
// with a note; the paper's truth then equals the hand-cut scenario's.
TEST(SweepEdit, FewerScansCutTheTargetsToTheShorterWorld) {
  const EditedScenario edited = edit_scenario(paper_scenario(), {{"scans", 30.0}});
  EXPECT_EQ(edited.scenario.scans, 30);
  Scenario by_hand = paper_scenario();
  by_hand.scans = 30;
  for (auto& t : by_hand.targets) t.dies = std::min(t.dies, by_hand.scans);
  std::erase_if(by_hand.targets, [&](const TargetSpec& t) { return t.born > by_hand.scans; });
  EXPECT_EQ(scenario_to_toml(edited.scenario), scenario_to_toml(by_hand));
  ASSERT_EQ(edited.notes.size(), 1u);
  EXPECT_NE(edited.notes[0].find("3 target(s) now end at scan 30, 1 target(s) born after scan 30 dropped"),
            std::string::npos)
      << edited.notes[0];
  EXPECT_TRUE(edit_scenario(paper_scenario(), {{"scans", 150.0}}).notes.empty());
}

TEST(SweepEdit, ScaleMultipliesACovarianceGivenFullOrByItsDiagonal) {
  const Scenario base = three_components();
  const auto& noise = base.model.measurement.noise.components;
  const EditedScenario diagonal = edit_scenario(base, {{"noise[3].R*", 0.25}});
  EXPECT_EQ(diagonal.scenario.model.measurement.noise.components[2].covariance,
            Matrix(0.25 * noise[2].covariance));
  const EditedScenario full = edit_scenario(base, {{"noise[2].R*", 4.0}});
  EXPECT_EQ(full.scenario.model.measurement.noise.components[2].covariance, noise[2].covariance);
  EXPECT_EQ(full.scenario.model.measurement.noise.components[1].covariance,
            Matrix(4.0 * noise[1].covariance));
  EXPECT_EQ(full.scenario.model.measurement.noise.components[1].weight, noise[1].weight);
  EXPECT_EQ(resolve_scenario_key(base, "noise[3].R*"), "noise[3].R_diag*");
  EXPECT_EQ(resolve_scenario_key(base, "noise[2].R_diag*"), "noise[2].R*");
}

TEST(Sweep, CancelKeepsTheFinishedPointsAndDropsThePartOne) {
  std::atomic<bool> cancel{false};
  ExperimentOptions options = small_options();
  options.cancel = &cancel;
  // Cancel when the first run of the second point completes.
  const SweepResult sweep = run_sweep(short_scenario(), {{"clutter.rate", {5.0, 20.0, 40.0}}}, options,
                                      [&](std::size_t points_done, std::size_t runs_done) {
                                        if (points_done == 1 && runs_done == options.runs + 1) cancel = true;
                                      });
  EXPECT_TRUE(sweep.cancelled);
  EXPECT_EQ(sweep.points_requested, 3u);
  ASSERT_EQ(sweep.points.size(), 1u);
  EXPECT_EQ(sweep.points[0].result.runs_completed, options.runs);
  Scenario hand = short_scenario();
  hand.model.clutter.rate = 5.0;
  expect_same_summaries(sweep.points[0].result, run_experiment(hand, small_options()));
}

}  // namespace
}  // namespace imfphd
