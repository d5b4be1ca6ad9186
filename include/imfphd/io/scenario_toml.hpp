#pragma once
// Scenario files in TOML (schema: docs/scenario-format.md). Reading checks every key as it goes, so
// a bad value is reported as a ParseError at its own line and column; writing prints doubles in
// their shortest round-trip form, so parse(write(s)) reproduces s exactly.
#include <filesystem>
#include <string>
#include <string_view>

#include "imfphd/sim/scenario.hpp"

namespace imfphd {

// Parses a scenario document. `source_name` is the file name reported in errors.
// Throws ParseError on a syntax error, an unknown key, a wrong type, an out-of-range value or
// inconsistent dimensions.
Scenario parse_scenario_toml(std::string_view text, const std::string& source_name);

// Reads and parses a scenario file; a file that cannot be read is a ParseError without position.
Scenario read_scenario_toml(const std::filesystem::path& path);

// A readable, lightly commented TOML document; for a valid scenario (Scenario::validate),
// parse_scenario_toml turns it back into an equal Scenario, every double bit for bit.
std::string scenario_to_toml(const Scenario& scenario);

// The mixture as the [[noise]] tables a scenario file takes (what `imfphd fit-noise` prints).
std::string noise_mixture_to_toml(const GaussianMixture& mixture);

}  // namespace imfphd
