#pragma once
// `--scenario NAME|FILE`: an embedded scenario by name, or a TOML file.
#include <string>
#include <vector>

#include "imfphd/sim/scenario.hpp"

namespace imfphd::cli {

std::vector<std::string> embedded_scenario_names();
// Throws when NAME is neither an embedded scenario nor a readable, valid TOML file.
Scenario load_scenario(const std::string& name_or_path);

}  // namespace imfphd::cli
