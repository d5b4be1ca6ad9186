#pragma once
// The files `imfphd sweep` writes into its output folder (layout in docs/sweep.md):
//   summary.md, summary.json   the result for people and for programs (summary.json depends only on
//                              the scenario, the grid, seed, runs, filters and metric; never on
//                              --threads or timing)
//   run_info.json              threads, wall times, ms per scan, and the files written
//   sweep.csv                  one row per (point, filter): the varied values, then the metrics
//   points/<slug>/             what `imfphd run` writes for that point (its figures' data and
//                              scripts, not drawn)
//   figures/                   the sweep's figures (sweep_figures.hpp)
// All are staged and replaced together. run_info.json lists the files written; a later sweep into
// the folder removes those it does not rewrite (an old point's folder), and no other file.
#include <filesystem>
#include <string>
#include <vector>

#include "imfphd/experiment/sweep.hpp"
#include "imfphd/io/atomic_file.hpp"

namespace imfphd::cli {

// What the sweep was asked, and how it ran: the parameters the reports state.
struct SweepContext {
  std::string scenario_source;  // "paper" or the file given to --scenario
  std::string scenario_name;
  std::size_t runs = 0;  // per point
  std::uint64_t seed = 0;
  MetricParameters metrics;
  std::vector<std::string> entries;  // the filters (FilterSummary::name), in order
  // Not in summary.json:
  std::size_t threads = 1;
  double wall_seconds = 0.0;
  bool figures = false;            // the sweep's figures were drawn
  std::string figures_note;        // why not, when they were not
  std::vector<std::string> files;  // every file written, relative to the folder ('/' separated)
};

// The folder of a point under points/: each axis as KEY=VALUE, joined by ','; a key's indices lose
// their brackets and a scale is shown on the value: "clutter.rate=10", "noise2.R=x0.25,scans=20".
std::string point_slug(const SweepGrid& grid, std::size_t point);

// The notes of the first `points` points of the grid (EditedScenario::notes), each once, in order:
// a note of one key's value is the same at every value of the other key.
std::vector<std::string> distinct_notes(const SweepGrid& grid, std::size_t points);

// Every file a sweep of this grid with these filter entries may write, figures included: to check
// the folder before the sweep runs.
std::vector<std::filesystem::path> sweep_output_files(const std::filesystem::path& dir, const SweepGrid& grid,
                                                      const std::vector<std::string>& entries);

// One row per (completed point, filter): the axes' keys, filter, ospa, gospa, cardinality_error,
// ms_per_scan.
std::string sweep_csv(const SweepGrid& grid, const SweepResult& sweep);

// Stages points/<slug>/ of every completed point: what `imfphd run` writes, with the figures'
// data and scripts not drawn.
void stage_sweep_points(StagedFiles& files, const std::filesystem::path& dir, const SweepGrid& grid,
                        const SweepResult& sweep, const SweepContext& context);

std::string sweep_summary_json(const SweepGrid& grid, const SweepResult& sweep, const SweepContext& context);
std::string sweep_run_info_json(const SweepGrid& grid, const SweepResult& sweep, const SweepContext& context);
std::string sweep_summary_markdown(const SweepGrid& grid, const SweepResult& sweep,
                                   const SweepContext& context);

// Stages sweep.csv, run_info.json, summary.json and summary.md, the last files of a sweep;
// context.files lists everything staged, these included.
void stage_sweep_summaries(StagedFiles& files, const std::filesystem::path& dir, const SweepGrid& grid,
                           const SweepResult& sweep, SweepContext& context);

// The "files" list of dir/run_info.json written by an earlier sweep, keeping only names a sweep
// writes; empty when there is none, it cannot be read, or another command wrote it.
std::vector<std::string> previous_sweep_files(const std::filesystem::path& dir);

}  // namespace imfphd::cli
