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
// ("interrupted": true); the exit status is 130. All files are written atomically.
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
#include "interrupt.hpp"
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
  std::vector<std::string> filters;
  std::vector<std::size_t> smc_particles;
  double c = 20.0;
  double p = 1.0;
  std::string out = "out/run";
  bool no_figures = false;
};

constexpr int kInterruptedStatus = 130;

void print_table(const ExperimentResult& result) {
  std::cout << std::left << std::setw(20) << "filter" << std::right << std::setw(11) << "mean OSPA"
            << std::setw(12) << "mean GOSPA" << std::setw(12) << "card. err." << std::setw(13)
            << "ms per scan" << '\n';
  for (const FilterSummary& f : result.filters)
    std::cout << std::left << std::setw(20) << f.name << std::right << std::fixed
              << std::setprecision(3) << std::setw(11) << f.mean.ospa << std::setw(12) << f.mean.gospa
              << std::setw(12) << f.cardinality_error << std::setw(13) << f.ms_per_scan << '\n';
  std::cout << std::defaultfloat;
}
}  // namespace

void add_run_command(CLI::App& app) {
  auto opts = std::make_shared<RunOptions>();
  auto* cmd = app.add_subcommand("run",
                                 "The paper's experiment: Monte Carlo comparison of the filters by OSPA and "
                                 "GOSPA, with a summary table and figures");
  cmd->add_option("--scenario", opts->scenario, "Embedded scenario (paper) or TOML file")
      ->capture_default_str();
  cmd->add_option("--runs", opts->runs, "Monte Carlo runs")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", opts->threads,
                  "Worker threads (default: hardware concurrency, " +
                      std::to_string(std::thread::hardware_concurrency()) + ")")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", opts->seed, "Master seed (run i draws from a seed derived from it and i)")
      ->capture_default_str();
  cmd->add_option("--filters", opts->filters, "Comma-separated filters (default: all): " + filter_names())
      ->delimiter(',');
  cmd->add_option("--smc-particles", opts->smc_particles,
                  "Particle sweep for smc-phd: particles per expected target, comma separated "
                  "(e.g. 1000,10000,100000); each value is its own entry smc-phd-rho<N>")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  cmd->add_option("--c", opts->c, "OSPA/GOSPA cut-off c")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--p", opts->p, "OSPA/GOSPA order p (>= 1)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1e6));
  cmd->add_option("--out", opts->out, "Output folder (created if missing)")->capture_default_str();
  cmd->add_flag("--no-figures", opts->no_figures,
                "Write the figures' data and scripts but do not run gnuplot");
  cmd->footer(
      "Writes into --out: summary.md, summary.json, run_info.json, timing.csv, fitted_noise.toml, "
      "<filter>/per_scan.csv, first_run/{truth,meas}.csv, first_run/<filter>/est.csv and figures/ "
      "(.dat, .gp, .png, .svg). Ctrl-C stops after the runs in progress, writes the completed runs' "
      "results marked as interrupted, and exits with status 130.");
  cmd->callback([opts] {
    ExperimentOptions options;
    options.runs = opts->runs;
    options.seed = opts->seed;
    options.threads = opts->threads;
    options.metrics.c = opts->c;
    options.metrics.p = opts->p;
    options.smc_particles = opts->smc_particles;
    for (const auto& name : opts->filters) {
      const FilterKind kind = parse_filter_kind(name);
      for (const FilterKind seen : options.filters)
        if (seen == kind) throw InvalidArgument("filter '" + name + "' is listed twice in --filters");
      options.filters.push_back(kind);
    }
    if (!opts->smc_particles.empty() && !options.filters.empty() &&
        std::find(options.filters.begin(), options.filters.end(), FilterKind::kSmcPhd) == options.filters.end())
      throw InvalidArgument("--smc-particles needs smc-phd in --filters");
    const Scenario scenario = load_scenario(opts->scenario);
    const std::filesystem::path dir(opts->out);
    std::filesystem::create_directories(dir);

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
    context.threads =
        options.threads > 0 ? options.threads : std::max<std::size_t>(1, std::thread::hardware_concurrency());
    context.threads = std::min(context.threads, options.runs);
    context.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    const char* signal_name = InterruptGuard::signal_number() == SIGTERM ? "SIGTERM" : "SIGINT";
    if (result.runs_completed == 0) {
      std::cerr << "imfphd: interrupted (" << signal_name << ") before any run completed; nothing written\n";
      throw CLI::RuntimeError(kInterruptedStatus);
    }
    write_run_data(dir, result, scenario);
    if (opts->no_figures) {
      context.figures_note = "--no-figures was given; the data and scripts are in figures/";
      write_figures(dir / "figures", result, false);
    } else {
      const FigureOutcome figures = write_figures(dir / "figures", result);
      context.figures = figures.drawn;
      context.figures_note = figures.note;
      if (!figures.drawn) std::cerr << "imfphd: figures skipped: " << figures.note << '\n';
    }
    write_run_summaries(dir, scenario, result, context);

    print_table(result);
    std::cout << result.runs_completed << " runs, " << std::fixed << std::setprecision(1)
              << context.wall_seconds << " s on " << context.threads << " threads; results in "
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
