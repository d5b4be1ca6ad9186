#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/core/parallel_for.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

// The paper's scenario cut to 30 scans with the oracle mixture, so each run takes milliseconds.
Scenario short_scenario() {
  Scenario s = paper_scenario();
  s.scans = 30;
  for (auto& t : s.targets) t.dies = std::min(t.dies, s.scans);
  s.targets.erase(std::remove_if(s.targets.begin(), s.targets.end(),
                                 [&](const TargetSpec& t) { return t.born > s.scans; }),
                  s.targets.end());
  s.noise_fit.oracle = true;
  return s;
}

ExperimentOptions small_options(std::size_t runs, std::size_t threads) {
  ExperimentOptions o;
  o.runs = runs;
  o.seed = 77;
  o.threads = threads;
  o.filters = {FilterKind::kGmPhdNominal, FilterKind::kImfGmPhd};
  return o;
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
    EXPECT_EQ(x.kind, y.kind);
    ASSERT_EQ(x.scans.size(), y.scans.size());
    for (std::size_t i = 0; i < x.scans.size(); ++i) {
      for (const auto field : kFields) {
        EXPECT_EQ(x.scans[i].mean.*field, y.scans[i].mean.*field) << "filter " << f << " scan " << i + 1;
        EXPECT_EQ(x.scans[i].std_dev.*field, y.scans[i].std_dev.*field)
            << "filter " << f << " scan " << i + 1;
      }
      EXPECT_EQ(x.scans[i].cardinality_error_mean, y.scans[i].cardinality_error_mean);
      EXPECT_EQ(x.scans[i].cardinality_error_std, y.scans[i].cardinality_error_std);
    }
    for (const auto field : kFields) EXPECT_EQ(x.mean.*field, y.mean.*field);
    EXPECT_EQ(x.cardinality_error, y.cardinality_error);
    ASSERT_EQ(x.first_run_estimates.scan_count(), y.first_run_estimates.scan_count());
    for (int k = 1; k <= x.first_run_estimates.scan_count(); ++k) {
      ASSERT_EQ(x.first_run_estimates.at(k).size(), y.first_run_estimates.at(k).size());
      for (std::size_t j = 0; j < x.first_run_estimates.at(k).size(); ++j)
        EXPECT_EQ(x.first_run_estimates.at(k)[j].x, y.first_run_estimates.at(k)[j].x);
    }
  }
}

// Regression: the particle seed of run r was derive_seed(smc.seed, r), the simulation's seed of run
// r whenever smc.seed equalled --seed (both 1 by default), so the particle filter replayed the
// draws that made its measurements.
TEST(MonteCarlo, ParticleSeedsAreApartFromTheSimulationSeeds) {
  for (std::uint64_t seed = 0; seed < 20; ++seed)
    for (std::uint64_t run = 0; run < 50; ++run) {
      const std::uint64_t particles = smc_seed_for_run(seed, run);
      for (std::uint64_t other = 0; other < 50; ++other) ASSERT_NE(particles, derive_seed(seed, other));
      Rng simulation(derive_seed(seed, run)), filter(particles);
      ASSERT_NE(simulation(), filter());
    }
}

TEST(MonteCarlo, SummariesAreBitIdenticalForAnyThreadCount) {
  const Scenario s = short_scenario();
  const ExperimentResult one = run_experiment(s, small_options(5, 1));
  const ExperimentResult two = run_experiment(s, small_options(5, 2));
  const ExperimentResult three = run_experiment(s, small_options(5, 3));
  EXPECT_EQ(one.runs_completed, 5u);
  EXPECT_FALSE(one.cancelled);
  expect_same_summaries(one, two);
  expect_same_summaries(one, three);
}

TEST(MonteCarlo, MeansAndDeviationsEqualAHandAggregationOfTwoRuns) {
  const Scenario s = short_scenario();
  ExperimentOptions options = small_options(2, 2);
  options.metrics.c = 15.0;
  const ExperimentResult result = run_experiment(s, options);
  ASSERT_EQ(result.runs_completed, 2u);

  TrackingModel model = s.model;
  model.measurement.noise = filter_noise_mixture(s);
  for (std::size_t f = 0; f < options.filters.size(); ++f) {
    std::vector<RunMetrics> runs;
    std::vector<EstimateHistory> estimates;
    for (std::uint64_t r = 0; r < 2; ++r) {
      const SimulatedRun sim = simulate_run(s, options.seed, r);
      const auto filter = make_filter(options.filters[f], model);
      estimates.push_back(run_filter(*filter, sim.measurements));
      runs.push_back(evaluate_run(sim.truth, estimates.back(), options.metrics));
    }
    const FilterSummary& summary = result.filters[f];
    ASSERT_EQ(summary.scans.size(), static_cast<std::size_t>(s.scans));
    double ospa_total = 0.0;
    double card_error_total = 0.0;
    for (std::size_t i = 0; i < summary.scans.size(); ++i) {
      for (const auto field : kFields) {
        const double a = runs[0].scans[i].*field;
        const double b = runs[1].scans[i].*field;
        EXPECT_NEAR(summary.scans[i].mean.*field, (a + b) / 2.0, 1e-12);
        EXPECT_NEAR(summary.scans[i].std_dev.*field, std::abs(a - b) / std::sqrt(2.0), 1e-12);
      }
      const double ea = std::abs(runs[0].scans[i].estimated_cardinality - runs[0].scans[i].true_cardinality);
      const double eb = std::abs(runs[1].scans[i].estimated_cardinality - runs[1].scans[i].true_cardinality);
      EXPECT_NEAR(summary.scans[i].cardinality_error_mean, (ea + eb) / 2.0, 1e-12);
      ospa_total += runs[0].scans[i].ospa + runs[1].scans[i].ospa;
      card_error_total += ea + eb;
    }
    EXPECT_NEAR(summary.mean.ospa, ospa_total / (2.0 * s.scans), 1e-12);
    EXPECT_NEAR(summary.mean.ospa, (runs[0].mean.ospa + runs[1].mean.ospa) / 2.0, 1e-12);
    EXPECT_NEAR(summary.mean.gospa, (runs[0].mean.gospa + runs[1].mean.gospa) / 2.0, 1e-12);
    EXPECT_NEAR(summary.cardinality_error, card_error_total / (2.0 * s.scans), 1e-12);
    EXPECT_GE(summary.ms_per_scan, 0.0);
    // The first run's estimates are run 0's.
    ASSERT_EQ(summary.first_run_estimates.scan_count(), s.scans);
    for (int k = 1; k <= s.scans; ++k)
      EXPECT_EQ(summary.first_run_estimates.at(k).size(), estimates[0].at(k).size());
  }
  const SimulatedRun sim0 = simulate_run(s, options.seed, 0);
  ASSERT_EQ(result.first_run.measurements.scan_count(), s.scans);
  for (int k = 1; k <= s.scans; ++k) EXPECT_EQ(result.first_run.measurements.at(k), sim0.measurements.at(k));
}

TEST(MonteCarlo, CancelledBeforeStartCompletesNoRun) {
  const std::atomic<bool> cancel{true};
  ExperimentOptions options = small_options(4, 2);
  options.cancel = &cancel;
  const ExperimentResult result = run_experiment(short_scenario(), options);
  EXPECT_EQ(result.runs_completed, 0u);
  EXPECT_TRUE(result.cancelled);
}

// A cancel during the noise fit ends the experiment at its next EM step, with no run and no fit
// (the fit of a million samples ran on for minutes after Ctrl-C, unable to see the flag).
TEST(MonteCarlo, CancelledDuringTheNoiseFitStopsTheFit) {
  const std::atomic<bool> cancel{true};
  Scenario s = short_scenario();
  s.noise_fit.oracle = false;
  s.noise_fit.samples = 2000;
  ExperimentOptions options = small_options(3, 1);
  options.cancel = &cancel;
  const ExperimentResult result = run_experiment(s, options);
  EXPECT_TRUE(result.cancelled);
  EXPECT_EQ(result.runs_completed, 0u);
  EXPECT_TRUE(result.noise_fit.mixture.components.empty()) << "the fit stopped";
  ASSERT_EQ(result.filters.size(), 2u);
  EXPECT_EQ(result.filters[1].name, "imf-gmphd");
}

// The runs use at most the CPUs the process may run on (more only share the cores and inflate
// every run's time), and no more threads than runs; the result says how many it used.
TEST(MonteCarlo, UsesNoMoreThreadsThanCpusOrRuns) {
  const Scenario s = short_scenario();
  EXPECT_EQ(run_experiment(s, small_options(3, 64)).threads, std::min<std::size_t>(3, usable_threads(64)));
  EXPECT_EQ(run_experiment(s, small_options(1, 2)).threads, 1u);
  EXPECT_EQ(run_experiment(s, small_options(2, 0)).threads,
            std::clamp<std::size_t>(hardware_threads(), 1, 2));
}

TEST(MonteCarlo, CancellationStopsBetweenRunsAndKeepsACompletedPrefix) {
  const Scenario s = short_scenario();
  for (const std::size_t threads : {std::size_t{1}, std::size_t{2}}) {
    std::atomic<bool> cancel{false};
    ExperimentOptions options = small_options(12, threads);
    options.cancel = &cancel;
    options.progress = [&cancel](std::size_t done) {
      if (done == 2) cancel.store(true);
    };
    const ExperimentResult partial = run_experiment(s, options);
    EXPECT_TRUE(partial.cancelled);
    // Each worker finishes at most the run it had started.
    EXPECT_GE(partial.runs_completed, 2u);
    EXPECT_LE(partial.runs_completed, 1 + threads);
    if (threads == 1) {
      EXPECT_EQ(partial.runs_completed, 2u);
    }
    // The partial summaries are those of an uninterrupted experiment with that many runs.
    const ExperimentResult full = run_experiment(s, small_options(partial.runs_completed, 1));
    EXPECT_FALSE(full.cancelled);
    expect_same_summaries(partial, full);
  }
}

TEST(MonteCarlo, ProgressReportsEveryRunInOrder) {
  std::vector<std::size_t> calls;
  ExperimentOptions options = small_options(4, 2);
  options.progress = [&calls](std::size_t done) { calls.push_back(done); };
  (void)run_experiment(short_scenario(), options);
  EXPECT_EQ(calls, (std::vector<std::size_t>{1, 2, 3, 4}));
}

TEST(MonteCarlo, RejectsZeroRunsAndBadMetricParameters) {
  EXPECT_THROW((void)run_experiment(short_scenario(), small_options(0, 1)), InvalidArgument);
  ExperimentOptions options = small_options(1, 1);
  options.metrics.p = 0.5;
  EXPECT_THROW((void)run_experiment(short_scenario(), options), InvalidArgument);
}

}  // namespace
}  // namespace imfphd
