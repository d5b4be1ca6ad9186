#include "scenario_source.hpp"

#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "imfphd/io/scenario_toml.hpp"

namespace imfphd::cli {

std::vector<std::string> embedded_scenario_names() {
  return {"paper"};
}

Scenario load_scenario(const std::string& name_or_path, const std::string& what, const ScenarioShape& shape) {
  if (name_or_path == "paper") {
    // The name wins over a file of that name, which the user may well have meant.
    std::error_code ec;
    if (std::filesystem::exists("paper", ec))
      std::cerr << "note: " << what << " paper is the embedded paper scenario, not the file 'paper' in this "
                << "folder (pass ./paper to read the file)\n";
    return paper_scenario();
  }
  if (!std::filesystem::exists(name_or_path))
    throw std::runtime_error(what + ": '" + name_or_path +
                             "' is neither an embedded scenario (paper) nor an existing file");
  return read_scenario_toml(name_or_path, shape);
}

std::string scans_origin(const std::string& option, const std::string& value, bool set_by_user) {
  return option + " " + value + (set_by_user ? "" : ", the default");
}

std::string scenario_file(const std::string& name_or_path) {
  return name_or_path == "paper" ? "" : name_or_path;
}

}  // namespace imfphd::cli
