#pragma once
// `--scenario NAME|FILE`: an embedded scenario by name, or a TOML file.
#include <string>
#include <utility>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/sim/scenario.hpp"

namespace imfphd::cli {

// Throws when NAME is neither an embedded scenario nor a readable, valid TOML file; the message
// names `what`, the option or argument NAME came from. The commands that read or write the CSV
// files need their 4-state, 2-D shape; `scenario show` takes any.
Scenario load_scenario(const std::string& name_or_path, const std::string& what = "--scenario",
                       const ScenarioShape& shape = ScenarioShape::csv_files());

// The scenario file NAME names, or "" for an embedded scenario (for checks that an output does
// not overwrite it).
std::string scenario_file(const std::string& name_or_path);

// Where a command's K came from, for the message when a file's scan lies beyond it: `option`
// ("--scenario") and its value, marked as the default when the user did not set it.
std::string scans_origin(const std::string& option, const std::string& value, bool set_by_user);

// read(), with a refused scan index k > K told where K came from (scans_origin): a user who
// named no scenario does not know that the default one has K = 100.
template <class Read>
auto reading_scans_of(const std::string& origin, Read&& read) {
  try {
    return std::forward<Read>(read)();
  } catch (const ParseError& e) {
    const std::string& message = e.message();
    if (message.find("is outside 1..K") == std::string::npos || message.empty() || message.back() != ')')
      throw;
    throw ParseError(e.where(), message.substr(0, message.size() - 1) + ", from " + origin + ")");
  }
}

}  // namespace imfphd::cli
