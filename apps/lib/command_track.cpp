#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

namespace {
struct TrackOptions {
  std::string meas;
  std::string scenario = "paper";
  std::string filter = "imf-gmphd";
  std::string out;
};
}  // namespace

void add_track_command(CLI::App& app) {
  auto opts = std::make_shared<TrackOptions>();
  auto* cmd = app.add_subcommand("track", "Run one filter on a measurement file and write est.csv");
  cmd->add_option("--meas", opts->meas, "Measurements (meas.csv: k,x,y)")->required();
  cmd->add_option("--scenario", opts->scenario, "Embedded scenario (paper) or TOML file: the filter's models")
      ->capture_default_str();
  cmd->add_option("--filter", opts->filter, "Filter: " + filter_names())->capture_default_str();
  cmd->add_option("--out", opts->out, "Estimates file (est.csv); standard output when omitted");
  cmd->callback([opts] {
    const FilterKind kind = parse_filter_kind(opts->filter);
    const Scenario scenario = load_scenario(opts->scenario);
    const MeasurementHistory measurements = read_measurements_csv(opts->meas, scenario.scans);
    TrackingModel model = scenario.model;
    model.measurement.noise = filter_noise_mixture(scenario);
    const auto filter = make_filter(kind, model);
    const EstimateHistory estimates = run_filter(*filter, measurements);
    if (opts->out.empty())
      write_estimates_csv(std::cout, estimates);
    else
      write_estimates_csv(opts->out, estimates);
  });
}

}  // namespace imfphd::cli
