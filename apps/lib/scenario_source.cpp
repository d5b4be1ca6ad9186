#include "scenario_source.hpp"

#include <filesystem>
#include <stdexcept>

#include "imfphd/io/scenario_toml.hpp"

namespace imfphd::cli {

std::vector<std::string> embedded_scenario_names() { return {"paper"}; }

Scenario load_scenario(const std::string& name_or_path) {
  if (name_or_path == "paper") return paper_scenario();
  if (!std::filesystem::exists(name_or_path))
    throw std::runtime_error("--scenario: '" + name_or_path +
                             "' is neither an embedded scenario (paper) nor an existing file");
  return read_scenario_toml(name_or_path);
}

}  // namespace imfphd::cli
