#pragma once
// The files `imfphd run` writes into its output folder (layout in docs and in the run command's help):
// per-filter per-scan statistics, the fitted noise mixture, timings, the first run's data, and the
// summaries. Every file is written atomically.
#include <filesystem>
#include <string>

#include "imfphd/experiment/monte_carlo.hpp"

namespace imfphd::cli {

// How the experiment was run: what goes into run_info.json and summary.md but not summary.json,
// so that summary.json is the same whatever the thread count.
struct RunContext {
  std::string scenario_source;  // "paper" or the file given to --scenario
  std::size_t threads = 1;
  double wall_seconds = 0.0;
  bool figures = false;      // the figures were drawn
  std::string figures_note;  // why not, when they were not
};

// Per-scan table: k, then mean and std of every metric and of the cardinality error.
std::string per_scan_csv(const FilterSummary& summary);

// The fitted mixture as [[noise]] tables (the scenario format), with its fit record as comments.
std::string fitted_noise_toml(const MixtureFit& fit, const NoiseFitConfig& config);

// Deterministic: no timing, no thread count.
std::string summary_json(const Scenario& scenario, const ExperimentResult& result,
                         const std::string& scenario_source);
std::string run_info_json(const ExperimentResult& result, const RunContext& context);
std::string summary_markdown(const Scenario& scenario, const ExperimentResult& result,
                             const RunContext& context);

// <filter>/per_scan.csv, fitted_noise.toml, timing.csv and first_run/{truth,meas}.csv,
// first_run/<filter>/est.csv.
void write_run_data(const std::filesystem::path& dir, const ExperimentResult& result,
                    const Scenario& scenario);
// summary.md, summary.json, run_info.json (written last: their presence marks a finished report).
void write_run_summaries(const std::filesystem::path& dir, const Scenario& scenario,
                         const ExperimentResult& result, const RunContext& context);

}  // namespace imfphd::cli
