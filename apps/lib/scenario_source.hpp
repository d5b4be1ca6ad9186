#pragma once
// `--scenario NAME|FILE`: an embedded scenario by name, or a TOML file.
#include <string>
#include <vector>

#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd::cli {

std::vector<std::string> embedded_scenario_names();
// Throws when NAME is neither an embedded scenario nor a readable, valid TOML file; the message
// names `what`, the option or argument NAME came from. The commands that read or write the CSV
// files need their 4-state, 2-D shape; `scenario show` takes any.
Scenario load_scenario(const std::string& name_or_path, const std::string& what = "--scenario",
                       const ScenarioShape& shape = ScenarioShape::csv_files());

// The scenario file NAME names, or "" for an embedded scenario (for checks that an output does
// not overwrite it).
std::string scenario_file(const std::string& name_or_path);

}  // namespace imfphd::cli
