// `imfphd sweep`: the experiment of `imfphd run` at every point of a grid of one or two scenario keys
// (docs/sweep.md). The library builds every point's scenario (make_sweep_grid) and runs them
// (run_sweep); this command checks the options, reports progress and writes the files of
// sweep_report.hpp, staged and replaced together, after checking every output path before the work.
// Interrupted (SIGINT, SIGTERM): the point in progress stops after its runs in progress and is left
// out; when at least one point has completed, the files are written for the completed points and the
// summaries say INTERRUPTED ("interrupted": true); the exit status is 130.
#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <utility>

#include "commands.hpp"
#include "figures.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/experiment/sweep.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "interrupt.hpp"
#include "option_checks.hpp"
#include "progress.hpp"
#include "run_report.hpp"
#include "scenario_source.hpp"
#include "sweep_figures.hpp"
#include "sweep_report.hpp"

namespace imfphd::cli {

namespace {
struct SweepOptions {
  std::string scenario = "paper";
  std::vector<std::string> vary;
  std::size_t runs = 200;
  std::size_t threads = 0;
  std::uint64_t seed = 1;
  std::string filters;
  double c = 20.0;
  double p = 1.0;
  std::string out = "out/sweep";
  bool no_figures = false;
};

constexpr int kInterruptedStatus = 130;

std::vector<std::string> entry_names(const ExperimentOptions& options) {
  std::vector<std::string> names;
  for (const FilterKind kind : options.filters.empty() ? all_filter_kinds() : options.filters)
    names.emplace_back(filter_name(kind));
  return names;
}

void print_table(const SweepGrid& grid, const SweepResult& sweep) {
  std::vector<int> widths;
  for (const SweepAxis& axis : grid.axes) {
    widths.push_back(static_cast<int>(std::max<std::size_t>(axis.key.size(), 8)) + 2);
    std::cout << std::left << std::setw(widths.back()) << axis.key;
  }
  std::cout << std::setw(20) << "filter" << std::right << std::setw(11) << "mean OSPA" << std::setw(12)
            << "mean GOSPA" << std::setw(12) << "card. err." << std::setw(13) << "ms per scan" << '\n';
  for (const SweepPointResult& point : sweep.points)
    for (const FilterSummary& f : point.result.filters) {
      for (std::size_t a = 0; a < grid.axes.size(); ++a)
        std::cout << std::left << std::setw(widths[a]) << format_number(grid.points[point.point].values[a]);
      std::cout << std::left << std::setw(20) << f.name << std::right << std::fixed << std::setprecision(3)
                << std::setw(11) << f.mean.ospa << std::setw(12) << f.mean.gospa << std::setw(12)
                << f.cardinality_error << std::setw(13) << f.ms_per_scan << '\n'
                << std::defaultfloat;
    }
}

// The library's errors in the keys and values are errors of the --vary option (status 2).
template <class Build>
auto as_vary_error(Build&& build) {
  try {
    return std::forward<Build>(build)();
  } catch (const InvalidArgument& e) {
    throw CLI::ValidationError("--vary", e.what());
  }
}
}  // namespace

void add_sweep_command(CLI::App& app) {
  auto opts = std::make_shared<SweepOptions>();
  auto* cmd = app.add_subcommand(
      "sweep", "The experiment of `run` at every point of a grid of one or two scenario keys (--vary)");
  cmd->add_option("--scenario", opts->scenario,
                  "Embedded scenario (a name, as for run) or TOML file: the base of every point")
      ->capture_default_str()
      ->check(non_empty_path());
  cmd->add_option(
         "--vary", opts->vary,
         "KEY=V1,V2,...: a scenario key by its dotted name in the scenario file (clutter.rate, "
         "measurement.p_D, scans, noise[2].w, clutter.region.upper[1]; KEY* scales a number, vector or "
         "matrix: noise[2].R*=0.25,1,4) and its values; once, or twice for a grid")
      ->required()
      ->allow_extra_args(false);
  cmd->add_option("--runs", opts->runs, "Monte Carlo runs per point")
      ->capture_default_str()
      ->check(integer_in(1, kMaxRuns));
  add_run_threads_option(*cmd, opts->threads);
  cmd->add_option("--seed", opts->seed, "Master seed, the same at every point")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  auto* filters = cmd->add_option("--filters", opts->filters,
                                  "Comma-separated filters (default: all): " + filter_names());
  add_metric_options(*cmd, opts->c, opts->p);
  cmd->add_option("--out", opts->out,
                  "Output folder (created if missing; files of an earlier sweep there that this one does not "
                  "rewrite are removed)")
      ->capture_default_str()
      ->check(non_empty_path());
  cmd->add_flag("--no-figures", opts->no_figures,
                "Write the figures' data and scripts but do not run gnuplot");
  cmd->footer(
      "Writes into --out: summary.md, summary.json, run_info.json, sweep.csv, points/<point>/ (what `imfphd "
      "run` "
      "writes, figures not drawn) and figures/ (.dat, .gp, .png, .svg), all replaced together. Every point's "
      "scenario is built and checked before any run. Ctrl-C stops after the runs in progress, writes the "
      "completed points marked as interrupted, and exits with status 130. See docs/sweep.md.");
  cmd->callback([opts, filters] {
    ExperimentOptions options;
    options.runs = opts->runs;
    options.seed = opts->seed;
    options.threads = opts->threads;
    options.metrics.c = opts->c;
    options.metrics.p = opts->p;
    check_metric_options(opts->c, opts->p);
    if (filters->count() > 0) options.filters = parse_filter_list("--filters", opts->filters);
    if (opts->vary.size() > 2)
      throw CLI::ValidationError("--vary", "a sweep varies one or two keys; --vary was given " +
                                               std::to_string(opts->vary.size()) + " times");
    std::vector<SweepAxis> axes;
    for (const std::string& text : opts->vary)
      axes.push_back(as_vary_error([&] { return parse_sweep_axis(text); }));

    const std::filesystem::path dir(opts->out);
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
      throw CLI::ValidationError("--out", "'" + opts->out + "' exists and is not a folder");
    const Scenario base = load_scenario(opts->scenario);
    const SweepGrid grid = as_vary_error([&] { return make_sweep_grid(base, axes); });
    // Check every output path now rather than after a long sweep.
    const std::vector<std::string> entries = entry_names(options);
    for (const auto& path : sweep_output_files(dir, grid, entries)) {
      check_output_file_option("--out", path);
      reject_same_file("--out", path, "--scenario", scenario_file(opts->scenario));
    }
    for (const std::string& note : distinct_notes(grid, grid.points.size()))
      std::cerr << "imfphd: note: " << note << '\n';

    const InterruptGuard interrupt;
    ProgressLine progress(grid.points.size() * options.runs, std::cerr, stderr_is_terminal());
    options.cancel = &InterruptGuard::flag();
    const auto start = std::chrono::steady_clock::now();
    SweepResult sweep;
    try {
      sweep = run_sweep(grid, options, [&progress](std::size_t, std::size_t runs) { progress.update(runs); });
    } catch (...) {
      progress.finish();
      throw;
    }
    progress.finish();
    const char* signal_name = InterruptGuard::signal_number() == SIGTERM ? "SIGTERM" : "SIGINT";
    if (sweep.points.empty()) {
      std::cerr << "imfphd: interrupted (" << signal_name
                << ") before any point completed; nothing written\n";
      throw CLI::RuntimeError(kInterruptedStatus);
    }

    SweepContext context;
    context.scenario_source = opts->scenario;
    context.scenario_name = base.name;
    context.runs = options.runs;
    context.seed = options.seed;
    context.metrics = options.metrics;
    context.entries = entries;
    for (const SweepPointResult& point : sweep.points)
      context.threads = std::max(context.threads, point.result.threads);
    context.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    StagedFiles files;
    stage_sweep_points(files, dir, grid, sweep, context);
    const FigureFiles figures = sweep_figures(grid, sweep);
    const FigureOutcome drawn = draw_figures(figures, opts->no_figures);
    context.figures = drawn.drawn;
    context.figures_note = drawn.note;
    stage_figures(files, dir / "figures", figures, drawn);
    stage_sweep_summaries(files, dir, grid, sweep, context);
    const std::vector<std::string> previous = previous_sweep_files(dir);
    files.commit();
    for (const std::string& failure :
         remove_stale_run_files(dir, previous, context.files, scenario_file(opts->scenario)))
      std::cerr << "imfphd: warning: cannot remove the earlier sweep's " << failure << '\n';

    print_table(grid, sweep);
    std::cout << counted(sweep.points.size(), "point") << " x " << counted(options.runs, "run") << ", "
              << std::fixed << std::setprecision(1) << context.wall_seconds << " s on "
              << counted(context.threads, "thread") << "; results in " << dir.string() << '\n'
              << std::defaultfloat;
    if (sweep.cancelled) {
      std::cerr << "imfphd: interrupted (" << signal_name << ") after " << sweep.points.size() << " of "
                << sweep.points_requested << " points; the completed points' results are in " << dir.string()
                << ", marked interrupted\n";
      throw CLI::RuntimeError(kInterruptedStatus);
    }
    if (InterruptGuard::requested()) throw CLI::RuntimeError(kInterruptedStatus);
  });
}

}  // namespace imfphd::cli
