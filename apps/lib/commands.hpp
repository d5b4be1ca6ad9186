#pragma once
// Each subcommand registers itself on the application; its callback does the work and throws
// on error (the caller turns exceptions into one line on stderr and an exit status).
#include <CLI/CLI.hpp>

namespace imfphd::cli {

void add_scenario_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_track_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_fit_noise_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_bench_command(CLI::App& app);

}  // namespace imfphd::cli
