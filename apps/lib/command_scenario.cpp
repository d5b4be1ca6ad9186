#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "option_checks.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

void add_scenario_command(CLI::App& app) {
  auto* scenario = app.add_subcommand("scenario", "Work with scenarios");
  scenario->require_subcommand(1);
  auto* show = scenario->add_subcommand("show", "Print a scenario (embedded name or TOML file) as TOML");
  auto name = std::make_shared<std::string>();
  show->add_option("NAME", *name, "Embedded scenario name (paper, dense) or a scenario file")
      ->required()
      ->check(non_empty_path());
  show->callback(
      [name] { std::cout << scenario_to_toml(load_scenario(*name, "scenario show", ScenarioShape{})); });
}

}  // namespace imfphd::cli
