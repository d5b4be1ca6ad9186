#include "scenario_source.hpp"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "imfphd/io/scenario_toml.hpp"

namespace imfphd::cli {

namespace {
bool is_embedded(const std::string& name) {
  const auto names = embedded_scenario_names();
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string embedded_list() {
  std::string out;
  for (const auto& n : embedded_scenario_names()) out += (out.empty() ? "" : ", ") + n;
  return out;
}
}  // namespace

Scenario load_scenario(const std::string& name_or_path, const std::string& what, const ScenarioShape& shape) {
  if (is_embedded(name_or_path)) {
    // The name wins over a file of that name, which the user may well have meant.
    std::error_code ec;
    if (std::filesystem::exists(name_or_path, ec))
      std::cerr << "note: " << what << " " << name_or_path << " is the embedded " << name_or_path
                << " scenario, not the file '" << name_or_path << "' in this folder (pass ./" << name_or_path
                << " to read the file)\n";
    return embedded_scenario(name_or_path);
  }
  if (!std::filesystem::exists(name_or_path))
    throw std::runtime_error(what + ": '" + name_or_path + "' is neither an embedded scenario (" +
                             embedded_list() + ") nor an existing file");
  return read_scenario_toml(name_or_path, shape);
}

std::string scans_origin(const std::string& option, const std::string& value, bool set_by_user) {
  return option + " " + value + (set_by_user ? "" : ", the default");
}

std::string scenario_file(const std::string& name_or_path) {
  return is_embedded(name_or_path) ? "" : name_or_path;
}

}  // namespace imfphd::cli
