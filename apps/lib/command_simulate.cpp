#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/truth_csv.hpp"
#include "imfphd/sim/simulate.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

namespace {
struct SimulateOptions {
  std::string scenario = "paper";
  std::uint64_t seed = 1;
  std::uint64_t run = 0;
  std::string out;
};
}  // namespace

void add_simulate_command(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  auto* cmd = app.add_subcommand("simulate", "Simulate one run: write truth.csv and meas.csv into a folder");
  cmd->add_option("--scenario", opts->scenario, "Embedded scenario (paper) or TOML file")->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Master seed")->capture_default_str();
  cmd->add_option("--run", opts->run, "Run index (the run's seed is derived from seed and run)")->capture_default_str();
  cmd->add_option("--out", opts->out, "Output folder (created if missing)")->required();
  cmd->callback([opts] {
    const Scenario scenario = load_scenario(opts->scenario);
    const SimulatedRun sim = simulate_run(scenario, opts->seed, opts->run);
    const std::filesystem::path dir(opts->out);
    std::filesystem::create_directories(dir);
    write_truth_csv(dir / "truth.csv", sim.truth);
    write_measurements_csv(dir / "meas.csv", sim.measurements);
    std::cerr << "wrote " << (dir / "truth.csv").string() << " and " << (dir / "meas.csv").string() << '\n';
  });
}

}  // namespace imfphd::cli
