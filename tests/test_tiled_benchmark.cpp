// run_tiled_benchmark: a short world is rerun until its runs last min_seconds, the reruns repeat
// the first run's work exactly (same measurements, a new filter), and bad options are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "imfphd/core/error.hpp"
#include "imfphd/experiment/tiled_benchmark.hpp"

namespace imfphd {
namespace {

TiledBenchOptions one_tile(double min_seconds) {
  TiledBenchOptions options;
  options.tiles = {1};
  options.scans = 2;
  options.min_seconds = min_seconds;
  return options;
}

TEST(TiledBenchmark, WithoutAMinimumTimeEachWorldRunsOnce) {
  const auto rows = run_tiled_benchmark(one_tile(0.0));
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].timed_scans, 2u);
  EXPECT_EQ(rows[0].targets, 4u);
  EXPECT_GT(rows[0].ms_per_scan_median, 0.0);
  EXPECT_LE(rows[0].ms_per_scan_median, rows[0].ms_per_scan_p90);
}

TEST(TiledBenchmark, AShortWorldIsRerunWhole) {
  const auto once = run_tiled_benchmark(one_tile(0.0));
  // One run of the paper world is 47 scans of well under a millisecond each, here or under the
  // sanitizers, so a tenth of a second takes several.
  const auto rerun = run_tiled_benchmark(one_tile(0.1));
  ASSERT_EQ(rerun.size(), 1u);
  EXPECT_GT(rerun[0].timed_scans, 2u);
  EXPECT_EQ(rerun[0].timed_scans % 2, 0u) << "whole runs only";
  EXPECT_LE(rerun[0].timed_scans, 2u * kMaxBenchRuns);
  // Every rerun filters the same measurements to the same mixtures.
  EXPECT_EQ(rerun[0].targets, once[0].targets);
  EXPECT_DOUBLE_EQ(rerun[0].measurements_per_scan, once[0].measurements_per_scan);
  EXPECT_DOUBLE_EQ(rerun[0].components, once[0].components);
  EXPECT_LE(rerun[0].ms_per_scan_median, rerun[0].ms_per_scan_p90);
}

TEST(TiledBenchmark, StepTimesAreGivenOnlyWhenAskedFor) {
  EXPECT_FALSE(run_tiled_benchmark(one_tile(0.0))[0].phases.has_value());
  TiledBenchOptions options = one_tile(0.0);
  options.phases = true;
  const auto rows = run_tiled_benchmark(options);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_TRUE(rows[0].phases.has_value());
  EXPECT_EQ(rows[0].timed_scans, 2u);
  const ScanPhaseTimes& t = *rows[0].phases;
  for (const double ms : {t.predict, t.update, t.reduce, t.extract}) {
    EXPECT_TRUE(std::isfinite(ms));
    EXPECT_GE(ms, 0.0);
  }
  // The update of a paper scan (a hundred components against a dozen measurements) takes
  // microseconds, far above the clock's resolution: a step left untimed would read 0.
  EXPECT_GT(t.update, 0.0);
  EXPECT_GT(t.reduce, 0.0);
}

TEST(TiledBenchmark, RefusesANegativeOrNonFiniteMinimumTime) {
  for (const double bad :
       {-1.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()})
    EXPECT_THROW(run_tiled_benchmark(one_tile(bad)), InvalidArgument) << bad;
}

}  // namespace
}  // namespace imfphd
