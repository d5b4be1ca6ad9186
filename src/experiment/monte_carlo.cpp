#include "imfphd/experiment/monte_carlo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "imfphd/core/error.hpp"
#include "imfphd/core/parallel_for.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

// What one run leaves for the reduction.
struct RunRecord {
  std::vector<RunMetrics> metrics;         // per filter
  std::vector<double> step_ms;             // per filter, summed over scans
  std::vector<EstimateHistory> estimates;  // per filter, kept for run 0 only
  SimulatedRun simulated;                  // kept for run 0 only
};

// One filter of the experiment with the model it runs on (a particle sweep gives smc-phd several).
struct Entry {
  FilterKind kind;
  std::string name;
  std::size_t smc_particles = 0;
  TrackingModel model;
};

std::vector<Entry> make_entries(const std::vector<FilterKind>& kinds, const std::vector<std::size_t>& sweep,
                                const TrackingModel& filter_model) {
  std::vector<Entry> entries;
  for (const FilterKind kind : kinds) {
    if (kind != FilterKind::kSmcPhd) {
      entries.push_back({kind, std::string(filter_name(kind)), 0, filter_model});
      continue;
    }
    if (sweep.empty()) {
      entries.push_back(
          {kind, std::string(filter_name(kind)), filter_model.smc.particles_per_target, filter_model});
      continue;
    }
    for (const std::size_t rho : sweep) {
      if (rho == 0) throw InvalidArgument("smc particle counts must be >= 1");
      Entry e{kind, std::string(filter_name(kind)) + "-rho" + std::to_string(rho), rho, filter_model};
      e.model.smc.particles_per_target = rho;
      entries.push_back(std::move(e));
    }
  }
  return entries;
}

RunRecord run_once(const Scenario& scenario, const std::vector<Entry>& entries,
                   const ExperimentOptions& options, std::size_t run) {
  SimulatedRun sim = simulate_run(scenario, options.seed, run);
  RunRecord record;
  record.metrics.reserve(entries.size());
  for (const Entry& entry : entries) {
    TrackingModel model = entry.model;
    model.smc.seed = smc_seed_for_run(entry.model.smc.seed, run);
    const std::unique_ptr<PhdFilter> filter = make_filter(entry.kind, model);
    EstimateHistory estimates;
    estimates.scans.reserve(sim.measurements.scans.size());
    std::chrono::steady_clock::duration elapsed{};
    for (const MeasurementSet& Z : sim.measurements.scans) {
      const auto start = std::chrono::steady_clock::now();
      estimates.scans.push_back(filter->step(Z));
      elapsed += std::chrono::steady_clock::now() - start;
    }
    record.metrics.push_back(evaluate_run(sim.truth, estimates, options.metrics));
    record.step_ms.push_back(std::chrono::duration<double, std::milli>(elapsed).count());
    if (run == 0) record.estimates.push_back(std::move(estimates));
  }
  if (run == 0) record.simulated = std::move(sim);
  return record;
}

// The fields of ScanMetrics that are averaged, as member pointers so mean and deviation share one loop.
constexpr double ScanMetrics::*kFields[] = {
    &ScanMetrics::ospa,        &ScanMetrics::ospa_localisation,  &ScanMetrics::ospa_cardinality,
    &ScanMetrics::gospa,       &ScanMetrics::gospa_localisation, &ScanMetrics::gospa_missed,
    &ScanMetrics::gospa_false, &ScanMetrics::true_cardinality,   &ScanMetrics::estimated_cardinality,
};

double cardinality_error(const ScanMetrics& s) {
  return std::abs(s.estimated_cardinality - s.true_cardinality);
}

// Reduces the completed runs' records (in run order) to one filter's summary.
FilterSummary summarise(const Entry& entry, std::size_t f,
                        const std::vector<std::optional<RunRecord>>& records, std::size_t n, int K) {
  FilterSummary out;
  out.kind = entry.kind;
  out.name = entry.name;
  out.smc_particles = entry.smc_particles;
  const double dn = static_cast<double>(n);
  double total_ms = 0.0;
  for (std::size_t r = 0; r < n; ++r) total_ms += records[r]->step_ms[f];
  out.ms_per_scan = total_ms / (dn * K);
  out.scans.resize(static_cast<std::size_t>(K));
  for (int k = 1; k <= K; ++k) {
    const auto i = static_cast<std::size_t>(k - 1);
    ScanSummary& s = out.scans[i];
    s.k = k;
    s.mean.k = k;
    s.std_dev.k = k;
    for (const auto field : kFields) {
      double sum = 0.0;
      for (std::size_t r = 0; r < n; ++r) sum += records[r]->metrics[f].scans[i].*field;
      const double mean = sum / dn;
      double squares = 0.0;
      for (std::size_t r = 0; r < n; ++r) {
        const double d = records[r]->metrics[f].scans[i].*field - mean;
        squares += d * d;
      }
      s.mean.*field = mean;
      s.std_dev.*field = n > 1 ? std::sqrt(squares / (dn - 1.0)) : 0.0;
    }
    double sum = 0.0;
    for (std::size_t r = 0; r < n; ++r) sum += cardinality_error(records[r]->metrics[f].scans[i]);
    s.cardinality_error_mean = sum / dn;
    double squares = 0.0;
    for (std::size_t r = 0; r < n; ++r) {
      const double d = cardinality_error(records[r]->metrics[f].scans[i]) - s.cardinality_error_mean;
      squares += d * d;
    }
    s.cardinality_error_std = n > 1 ? std::sqrt(squares / (dn - 1.0)) : 0.0;
  }
  // The overall mean is the mean of the per-scan means (equal to the mean over all scans and runs),
  // so a reader of the per-scan table reproduces it.
  for (const auto field : kFields) {
    double sum = 0.0;
    for (const auto& s : out.scans) sum += s.mean.*field;
    out.mean.*field = sum / K;
  }
  double sum = 0.0;
  for (const auto& s : out.scans) sum += s.cardinality_error_mean;
  out.cardinality_error = sum / K;
  if (records[0]) out.first_run_estimates = records[0]->estimates[f];
  return out;
}

}  // namespace

std::uint64_t smc_seed_for_run(std::uint64_t smc_seed, std::uint64_t run) {
  // A stream of the particles' own: simulate_run seeds run `run` with derive_seed(master seed, run),
  // and the defaults (--seed 1, smc.seed = 1) made the two the same, so the particles replayed the
  // draws that made the run's noise and clutter.
  constexpr std::uint64_t kParticleStream = 0x7061727469636c65;  // "particle"
  return derive_seed(derive_seed(smc_seed, kParticleStream), run);
}

namespace {

// The summaries of an experiment that completed no run: each entry named, with no figures.
std::vector<FilterSummary> empty_summaries(const std::vector<Entry>& entries) {
  std::vector<FilterSummary> out;
  for (const Entry& entry : entries) {
    FilterSummary empty;
    empty.kind = entry.kind;
    empty.name = entry.name;
    empty.smc_particles = entry.smc_particles;
    out.push_back(std::move(empty));
  }
  return out;
}

}  // namespace

ExperimentResult run_experiment(const Scenario& scenario, const ExperimentOptions& options) {
  if (options.runs == 0) throw InvalidArgument("the experiment needs at least one run");
  if (scenario.scans < 1) throw InvalidArgument("the scenario has no scans");
  validate(options.metrics);
  scenario.validate();
  const std::vector<FilterKind> kinds = options.filters.empty() ? all_filter_kinds() : options.filters;

  ExperimentResult result;
  result.runs_requested = options.runs;
  result.seed = options.seed;
  result.metrics = options.metrics;
  // A cancel during the noise fit (which can take minutes) ends the experiment at once, with no run.
  bool fit_cancelled = false;
  try {
    result.noise_fit = fit_scenario_noise(scenario, options.cancel);
  } catch (const Cancelled&) {
    fit_cancelled = true;
  }
  TrackingModel filter_model = scenario.model;
  if (!fit_cancelled) filter_model.measurement.noise = result.noise_fit.mixture;
  const std::vector<Entry> entries = make_entries(kinds, options.smc_particles, filter_model);
  if (fit_cancelled) {
    result.cancelled = true;
    result.filters = empty_summaries(entries);
    return result;
  }
  // Build every filter once before starting, so a filter that cannot be built fails fast and clearly.
  for (const Entry& entry : entries) (void)make_filter(entry.kind, entry.model);

  std::size_t threads = options.threads == 0 ? hardware_threads() : usable_threads(options.threads);
  threads = std::clamp<std::size_t>(threads, 1, options.runs);
  result.threads = threads;

  // Runs are handed out in increasing order and every handed-out run is finished, so the
  // completed runs are always 0..next-1, even when cancelled.
  std::vector<std::optional<RunRecord>> records(options.runs);
  std::mutex mutex;
  std::size_t next = 0;
  std::size_t done = 0;
  bool failed = false;
  std::exception_ptr error;
  const auto worker = [&] {
    for (;;) {
      std::size_t run = 0;
      {
        const std::lock_guard lock(mutex);
        if (failed || next == options.runs) return;
        if (options.cancel != nullptr && options.cancel->load()) return;
        run = next++;
      }
      try {
        RunRecord record = run_once(scenario, entries, options, run);
        const std::lock_guard lock(mutex);
        records[run] = std::move(record);
        ++done;
        if (options.progress) options.progress(done);
      } catch (...) {
        const std::lock_guard lock(mutex);
        if (!failed) error = std::current_exception();
        failed = true;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& thread : pool) thread.join();
  if (error) std::rethrow_exception(error);

  result.runs_completed = next;
  result.cancelled = next < options.runs;
  if (result.runs_completed == 0) {
    result.filters = empty_summaries(entries);
    return result;
  }
  result.first_run = std::move(records[0]->simulated);
  for (std::size_t f = 0; f < entries.size(); ++f)
    result.filters.push_back(summarise(entries[f], f, records, result.runs_completed, scenario.scans));
  return result;
}

}  // namespace imfphd
