#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/truth_csv.hpp"
#include "imfphd/sim/simulate.hpp"
#include "option_checks.hpp"
#include "progress.hpp"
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
  cmd->add_option("--scenario", opts->scenario, "Embedded scenario (paper, dense) or TOML file")
      ->capture_default_str()
      ->check(non_empty_path());
  cmd->add_option("--seed", opts->seed, "Master seed")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  cmd->add_option("--run", opts->run,
                  "Run index, 0-based: the data of run I+1 of `imfphd run` with this seed (first_run/ is 0)")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  cmd->add_option("--out", opts->out, "Output folder (created if missing)")
      ->required()
      ->check(non_empty_path());
  cmd->callback([opts] {
    const std::filesystem::path dir(opts->out);
    const std::filesystem::path truth = dir / "truth.csv", meas = dir / "meas.csv";
    std::error_code ec;
    if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec))
      throw CLI::ValidationError("--out", "'" + opts->out + "' exists and is not a folder");
    for (const auto& path : {truth, meas}) {
      check_output_file_option("--out", path);
      reject_same_file("--out", path, "--scenario", scenario_file(opts->scenario));
    }
    const Scenario scenario = load_scenario(opts->scenario);
    const SimulatedRun sim = simulate_run(scenario, opts->seed, opts->run);
    // Both files or neither: a failure leaves the folder as it was.
    StagedFiles files;
    files.stage(truth, [&](std::ostream& out) { write_truth_csv(out, sim.truth); });
    files.stage(meas, [&](std::ostream& out) { write_measurements_csv(out, sim.measurements); });
    files.commit();
    if (stderr_is_terminal()) std::cerr << "wrote " << truth.string() << " and " << meas.string() << '\n';
  });
}

}  // namespace imfphd::cli
