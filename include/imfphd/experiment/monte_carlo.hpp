#pragma once
// The paper's experiment: a Monte Carlo comparison of filters on one scenario. Every run draws its
// measurements from derive_seed(seed, run) and every filter sees the same measurements of that run;
// the filters' noise mixture is fitted once per experiment as scenario.noise_fit says.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "imfphd/core/estimate.hpp"
#include "imfphd/filters/filter_kind.hpp"
#include "imfphd/metrics/run_metrics.hpp"
#include "imfphd/noise/mixture_fit.hpp"
#include "imfphd/sim/scenario.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {

struct ExperimentOptions {
  std::size_t runs = 200;
  std::uint64_t seed = 1;           // master seed of the simulation
  std::vector<FilterKind> filters;  // empty means all_filter_kinds()
  // Particle sweep: when non-empty, smc-phd runs once per value of particles per expected target
  // (rho), each as its own entry named smc-phd-rho<N>.
  std::vector<std::size_t> smc_particles;
  // Worker threads, each running whole runs; 0 means one per CPU the process may run on. At most
  // that many are used (hardware_threads(): more would only share the cores and inflate every
  // run's timing), nor more than the runs.
  std::size_t threads = 1;
  MetricParameters metrics;
  // Called after each completed run with the number of runs completed so far. Calls come from
  // the worker threads but never overlap, and the count increases by one each call.
  std::function<void(std::size_t runs_done)> progress;
  // When it becomes true, the noise fit stops at its next EM step (no run starts), and workers
  // finish the run they are on and start no other.
  const std::atomic<bool>* cancel = nullptr;
};

// Mean and standard deviation over runs of one scan's metrics. The standard deviation is the
// sample one (divisor n - 1), 0 when a single run completed.
struct ScanSummary {
  int k = 0;
  ScanMetrics mean;
  ScanMetrics std_dev;
  double cardinality_error_mean = 0.0;  // |estimated - true| cardinality
  double cardinality_error_std = 0.0;
};

struct FilterSummary {
  FilterKind kind = FilterKind::kImfGmPhd;
  std::string name;                // filter_name(kind), or smc-phd-rho<N> in a particle sweep
  std::size_t smc_particles = 0;   // rho of an smc-phd entry, 0 for the Gaussian-mixture filters
  std::vector<ScanSummary> scans;  // k = 1..K
  ScanMetrics mean;                // every metric averaged over all scans and runs (k = 0)
  double cardinality_error = 0.0;  // mean |estimated - true| over all scans and runs
  // Wall time of filter->step per scan, averaged over all scans and runs (the only number here
  // that changes from one execution to the next).
  double ms_per_scan = 0.0;
  EstimateHistory first_run_estimates;  // run 0, for figures
};

struct ExperimentResult {
  std::size_t runs_requested = 0;
  // Runs 0..runs_completed-1 completed; fewer than requested only when cancelled. Summaries
  // cover exactly these runs.
  std::size_t runs_completed = 0;
  bool cancelled = false;
  std::size_t threads = 0;  // the worker threads used (0 when cancelled during the noise fit)
  std::uint64_t seed = 0;
  MetricParameters metrics;
  MixtureFit noise_fit;                // the mixture every filter used, with its fit record (empty
                                       // when cancelled during the fit)
  std::vector<FilterSummary> filters;  // in the order of ExperimentOptions::filters
  SimulatedRun first_run;              // run 0's truth and measurements (empty when no run completed)
};

// The particle filter's seed in run `run` (0-based) of an experiment whose model has smc.seed =
// `smc_seed`: run_experiment seeds every smc-phd entry of run `run` with it, so a filter built on
// a model with this seed reproduces that run's estimates from its measurements. It is drawn from a
// stream apart from the simulation's (derive_seed(master seed, run)), so the particles never
// replay the draws that made the run's measurements, even with smc.seed equal to the master seed.
std::uint64_t smc_seed_for_run(std::uint64_t smc_seed, std::uint64_t run);

// Runs the experiment on options.threads threads. The summaries are identical, bit for bit, for
// any thread count: each run's results are kept in its own slot and reduced in run order.
// SMC-PHD's particle seed is smc_seed_for_run(model.smc.seed, run). Throws InvalidArgument
// for runs = 0, an empty scenario or bad metric parameters; an exception in any run (for example
// a filter make_filter cannot build) stops the others and is rethrown.
ExperimentResult run_experiment(const Scenario& scenario, const ExperimentOptions& options);

}  // namespace imfphd
