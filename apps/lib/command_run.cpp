#include <algorithm>
// `imfphd run`: the paper's Monte Carlo experiment. Output folder layout:
//   summary.md, summary.json         the result for people and for programs (summary.json depends only
//                                    on the scenario, seed, runs, filters and metric; never on --threads)
//   run_info.json                    threads, wall time and time per scan (differ between executions)
//   timing.csv                       filter,ms_per_scan
//   fitted_noise.toml                the filters' noise mixture as [[noise]] tables, with its fit record
//   <filter>/per_scan.csv            k, mean and std over runs of every metric
//   first_run/truth.csv, meas.csv    run 1's data; first_run/<filter>/est.csv its estimates
//   figures/*.dat, *.gp, *.png, *.svg
// Interrupted (SIGINT, SIGTERM): the workers finish the runs they are on; when at least one run has
// completed, every file above is written for the completed runs and the summaries say INTERRUPTED
// ("interrupted": true); the exit status is 130. The files are staged and replaced together, so a
// failure leaves the folder as it was; the output paths are checked before the experiment starts.
// run_info.json lists the files written; a later run into the folder removes those it does not
// rewrite (an old filter's folder, figures not drawn this time), and no file it did not write.
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "figures.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "interrupt.hpp"
#include "option_checks.hpp"
#include "progress.hpp"
#include "run_report.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

namespace {
struct RunOptions {
  std::string scenario = "paper";
  std::size_t runs = 200;
  std::size_t threads = 0;
  std::uint64_t seed = 1;
  std::string filters;
  std::string smc_particles;
  double c = 20.0;
  double p = 1.0;
  std::string out = "out/run";
  bool no_figures = false;
};

constexpr int kInterruptedStatus = 130;

// The names run_experiment gives its entries (FilterSummary::name): a filter's name, or
// smc-phd-rho<N> for each value of a particle sweep.
std::vector<std::string> entry_names(const ExperimentOptions& options) {
  std::vector<std::string> names;
  for (const FilterKind kind : options.filters.empty() ? all_filter_kinds() : options.filters) {
    if (kind == FilterKind::kSmcPhd && !options.smc_particles.empty()) {
      for (const std::size_t rho : options.smc_particles)
        names.push_back(std::string(filter_name(kind)) + "-rho" + std::to_string(rho));
    } else {
      names.emplace_back(filter_name(kind));
    }
  }
  return names;
}

void print_table(const ExperimentResult& result) {
  std::cout << std::left << std::setw(20) << "filter" << std::right << std::setw(11) << "mean OSPA"
            << std::setw(12) << "mean GOSPA" << std::setw(12) << "card. err." << std::setw(13)
            << "ms per scan" << '\n';
  for (const FilterSummary& f : result.filters)
    std::cout << std::left << std::setw(20) << f.name << std::right << std::fixed << std::setprecision(3)
              << std::setw(11) << f.mean.ospa << std::setw(12) << f.mean.gospa << std::setw(12)
              << f.cardinality_error << std::setw(13) << f.ms_per_scan << '\n';
  std::cout << std::defaultfloat;
}
}  // namespace

void add_run_command(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run",
                                 "The paper's experiment: Monte Carlo comparison of the filters by OSPA and "
                                 "GOSPA, with a summary table and figures");
  cmd->add_option("--scenario", opts->scenario, "Embedded scenario (paper, dense) or TOML file")
      ->capture_default_str()
      ->check(non_empty_path());
  cmd->add_option("--runs", opts->runs, "Monte Carlo runs")
      ->capture_default_str()
      ->check(integer_in(1, kMaxRuns));
  add_run_threads_option(*cmd, opts->threads);
  cmd->add_option("--seed", opts->seed, "Master seed (run i draws from a seed derived from it and i)")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  auto* filters = cmd->add_option("--filters", opts->filters,
                                  "Comma-separated filters (default: all): " + filter_names());
  auto* particles =
      cmd->add_option("--smc-particles", opts->smc_particles,
                      "Particle sweep for smc-phd: particles per expected target, comma separated, each in " +
                          range_text(1, kMaxSmcParticles) +
                          " (e.g. 1000,10000,100000); each value is its own entry smc-phd-rho<N>");
  add_metric_options(*cmd, opts->c, opts->p);
  cmd->add_option("--out", opts->out,
                  "Output folder (created if missing; files of an earlier run there that this run does not "
                  "rewrite are removed)")
      ->capture_default_str()
      ->check(non_empty_path());
  cmd->add_flag("--no-figures", opts->no_figures,
                "Write the figures' data and scripts but do not run gnuplot");
  cmd->footer(
      "Writes into --out: summary.md, summary.json, run_info.json, timing.csv, fitted_noise.toml, "
      "<filter>/per_scan.csv, first_run/{truth,meas}.csv, first_run/<filter>/est.csv and figures/ "
      "(.dat, .gp, .png, .svg), all replaced together; run_info.json lists them, and a later run into "
      "the folder removes those it does not rewrite (never other files). Ctrl-C stops after the runs in "
      "progress, writes the completed runs' "
      "results marked as interrupted, and exits with status 130.");
  cmd->callback([opts, filters, particles] {
    ExperimentOptions options;
    options.runs = opts->runs;
    options.seed = opts->seed;
    options.threads = opts->threads;
    options.metrics.c = opts->c;
    options.metrics.p = opts->p;
    check_metric_options(opts->c, opts->p);
    if (particles->count() > 0)
      for (const std::uint64_t rho :
           parse_integer_list("--smc-particles", opts->smc_particles, 1, kMaxSmcParticles))
        options.smc_particles.push_back(rho);
    if (filters->count() > 0) options.filters = parse_filter_list("--filters", opts->filters);
    if (!options.smc_particles.empty() && !options.filters.empty() &&
        std::find(options.filters.begin(), options.filters.end(), FilterKind::kSmcPhd) ==
            options.filters.end())
      throw CLI::ValidationError("--smc-particles", "needs smc-phd in --filters");

    // Check every output path now rather than after a long experiment.
    const std::filesystem::path dir(opts->out);
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
      throw CLI::ValidationError("--out", "'" + opts->out + "' exists and is not a folder");
    for (const auto& path : run_output_files(dir, entry_names(options))) {
      check_output_file_option("--out", path);
      reject_same_file("--out", path, "--scenario", scenario_file(opts->scenario));
    }
    const Scenario scenario = load_scenario(opts->scenario);

    const InterruptGuard interrupt;
    ProgressLine progress(options.runs, std::cerr, stderr_is_terminal());
    options.progress = [&progress](std::size_t done) { progress.update(done); };
    options.cancel = &InterruptGuard::flag();
    const auto start = std::chrono::steady_clock::now();
    ExperimentResult result;
    try {
      result = run_experiment(scenario, options);
    } catch (...) {
      progress.finish();
      throw;
    }
    progress.finish();
    RunContext context;
    context.scenario_source = opts->scenario;
    context.threads = result.threads;
    context.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    const char* signal_name = InterruptGuard::signal_number() == SIGTERM ? "SIGTERM" : "SIGINT";
    if (result.runs_completed == 0) {
      std::cerr << "imfphd: interrupted (" << signal_name << ") before any run completed; nothing written\n";
      throw CLI::RuntimeError(kInterruptedStatus);
    }
    StagedFiles files;
    stage_run_data(files, dir, result, scenario);
    const FigureFiles figures = experiment_figures(result);
    const FigureOutcome drawn = draw_figures(figures, opts->no_figures);
    context.figures = drawn.drawn;
    context.figures_note = drawn.note;
    stage_figures(files, dir / "figures", figures, drawn);
    stage_run_summaries(files, dir, scenario, result, context);
    const std::vector<std::string> previous = previous_run_files(dir);
    files.commit();
    for (const std::string& failure :
         remove_stale_run_files(dir, previous, context.files, scenario_file(opts->scenario)))
      std::cerr << "imfphd: warning: cannot remove the earlier run's " << failure << '\n';

    print_table(result);
    std::cout << counted(result.runs_completed, "run") << ", " << std::fixed << std::setprecision(1)
              << context.wall_seconds << " s on " << counted(context.threads, "thread") << "; results in "
              << dir.string() << '\n'
              << std::defaultfloat;
    if (result.cancelled) {
      std::cerr << "imfphd: interrupted (" << signal_name << ") after " << result.runs_completed << " of "
                << result.runs_requested << " runs; the results of the completed runs are in " << dir.string()
                << ", marked interrupted\n";
      throw CLI::RuntimeError(kInterruptedStatus);
    }
    if (InterruptGuard::requested()) throw CLI::RuntimeError(kInterruptedStatus);
  });
}

}  // namespace imfphd::cli
