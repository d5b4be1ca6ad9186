#pragma once
// The files `imfphd run` writes into its output folder (layout in docs and in the run command's help):
// per-filter per-scan statistics, the fitted noise mixture, timings, the first run's data, and the
// summaries. All of them are staged and replaced together (StagedFiles), so a failure leaves the
// folder as it was. run_info.json lists the files the run wrote ("files"); the next run into the
// same folder removes the ones of that list it does not write again, and never any other file.
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/io/atomic_file.hpp"

namespace imfphd::cli {

// "1 run", "2 runs": a count with its noun, which takes an s unless the count is 1.
inline std::string counted(std::size_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

// How the experiment was run: what goes into run_info.json and summary.md but not summary.json,
// so that summary.json is the same whatever the thread count.
struct RunContext {
  std::string scenario_source;  // "paper" or the file given to --scenario
  std::size_t threads = 1;
  double wall_seconds = 0.0;
  bool figures = false;            // the figures were drawn
  std::string figures_note;        // why not, when they were not
  std::vector<std::string> files;  // every file the run writes, relative to its folder ('/' separated)
};

// Per-scan table: k, then mean and std of every metric and of the cardinality error.
std::string per_scan_csv(const FilterSummary& summary);

// The fitted mixture as [[noise]] tables (the scenario format), with its fit record as comments.
std::string fitted_noise_toml(const MixtureFit& fit, const NoiseFitConfig& config);

// "# BIC with L components: B" for every L the fit tried, saying so when its fit kept fewer.
void write_bic_lines(std::ostream& out, const MixtureFit& fit);

// Deterministic: no timing, no thread count.
std::string summary_json(const Scenario& scenario, const ExperimentResult& result,
                         const std::string& scenario_source);
std::string run_info_json(const ExperimentResult& result, const RunContext& context);
std::string summary_markdown(const Scenario& scenario, const ExperimentResult& result,
                             const RunContext& context);

// Every file a run into `dir` with these filter entries (FilterSummary::name) may write, figures
// included: to check the folder before the experiment runs.
std::vector<std::filesystem::path> run_output_files(const std::filesystem::path& dir,
                                                    const std::vector<std::string>& filter_names);

// Stages <filter>/per_scan.csv, fitted_noise.toml, timing.csv and first_run/{truth,meas}.csv,
// first_run/<filter>/est.csv.
void stage_run_data(StagedFiles& files, const std::filesystem::path& dir, const ExperimentResult& result,
                    const Scenario& scenario);
// Stages run_info.json, summary.json and summary.md, the last files of a run (their presence marks a
// finished report). context.files lists the staged files and these three.
void stage_run_summaries(StagedFiles& files, const std::filesystem::path& dir, const Scenario& scenario,
                         const ExperimentResult& result, RunContext& context);

// A name a run writes, relative to its folder: the top-level files, <entry>/per_scan.csv,
// first_run/{truth,meas}.csv, first_run/<entry>/est.csv, figures/NAME.{dat,gp,png,svg}. Nothing
// else is ever removed, whatever run_info.json says.
bool is_run_file_name(const std::string& name);

// The "files" list of dir/run_info.json written by an earlier run, keeping only names a run writes
// (<filter>/per_scan.csv, figures/NAME.png, ...); empty when there is none or it cannot be read.
std::vector<std::string> previous_run_files(const std::filesystem::path& dir);

// Removes the files of `previous` that `current` does not list, then the folders that this leaves
// empty (never `dir` itself), but never the file `input` (the run's scenario, which a user may have
// put where an earlier run wrote). Returns what could not be removed, for a warning.
std::vector<std::string> remove_stale_run_files(const std::filesystem::path& dir,
                                                const std::vector<std::string>& previous,
                                                const std::vector<std::string>& current,
                                                const std::filesystem::path& input = {});

}  // namespace imfphd::cli
