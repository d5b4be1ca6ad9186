#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "option_checks.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

namespace {
struct TrackOptions {
  std::string meas;
  std::string scenario = "paper";
  std::string filter = std::string(filter_name(default_filter_kind()));
  std::uint64_t run = 0;
  std::string out;
};
}  // namespace

void add_track_command(CLI::App& app) {
  auto opts = std::make_shared<TrackOptions>();
  auto* cmd = app.add_subcommand("track", "Run one filter on a measurement file and write est.csv");
  cmd->add_option("--meas", opts->meas, "Measurements (meas.csv: k,x,y)")
      ->required()
      ->check(non_empty_path());
  auto* scenario_option =
      cmd->add_option("--scenario", opts->scenario,
                      "Embedded scenario (paper, dense) or TOML file: the filter's models")
          ->capture_default_str()
          ->check(non_empty_path());
  cmd->add_option("--filter", opts->filter, "Filter: " + filter_names())->capture_default_str();
  cmd->add_option(
         "--run", opts->run,
         "Run index, 0-based, as in simulate --run: smc-phd draws its particles from the seed `imfphd "
         "run` gives that run, so simulate --run I then track --run I reproduce run I+1 of `imfphd run`")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  cmd->add_option("--out", opts->out, "Estimates file (est.csv); standard output when omitted")
      ->check(non_empty_path());
  cmd->callback([opts, scenario_option] {
    const FilterKind kind = parse_filter_option("--filter", opts->filter);
    if (!opts->out.empty()) {
      check_output_file_option("--out", opts->out);
      reject_same_file("--out", opts->out, "--meas", opts->meas);
      reject_same_file("--out", opts->out, "--scenario", scenario_file(opts->scenario));
    }
    const Scenario scenario = load_scenario(opts->scenario);
    const MeasurementHistory measurements =
        reading_scans_of(scans_origin("--scenario", opts->scenario, scenario_option->count() > 0),
                         [&] { return read_measurements_csv(opts->meas, scenario.scans); });
    TrackingModel model = scenario.model;
    model.measurement.noise = filter_noise_mixture(scenario);
    model.smc.seed = smc_seed_for_run(model.smc.seed, opts->run);
    const auto filter = make_filter(kind, model);
    const EstimateHistory estimates = run_filter(*filter, measurements);
    if (opts->out.empty())
      write_estimates_csv(std::cout, estimates);
    else
      write_estimates_csv(opts->out, estimates);
  });
}

}  // namespace imfphd::cli
