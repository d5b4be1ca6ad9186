#pragma once
// Scenario files in TOML (schema: docs/scenario-format.md). Reading checks every key as it goes, so
// a bad value is reported as a ParseError at its own line and column; writing prints doubles in
// their shortest round-trip form, so parse(write(s)) reproduces s exactly.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "imfphd/sim/scenario.hpp"

namespace imfphd {

// Dimensions a reader of the scenario needs (0: any), and why, for the message. The library's
// filters take any; the command line's CSV files hold a 4-state [px, vx, py, vy] and 2-D
// measurements (x, y), so it asks for ScenarioShape::csv_files().
struct ScenarioShape {
  Eigen::Index state_dim = 0;        // the size of motion.F
  Eigen::Index measurement_dim = 0;  // the rows of measurement.H
  std::string why;
  static ScenarioShape csv_files() {
    return {4, 2, "the command line's CSV format (truth.csv: px, vx, py, vy; meas.csv: x, y)"};
  }
};

// Upper bounds a scenario file's counts must keep. A mistyped value (samples = 10000000000) is then
// an error at its line and column, where it failed later for want of memory (std::bad_alloc, or
// the process killed) or ran for hours (BIC over 100,000 components). The command line's options
// for the same quantities share them. A Scenario built in code is not bound by them.
struct ScenarioFileLimits {
  static constexpr int kScans = 1'000'000;                        // scans
  static constexpr double kClutterRate = 1e6;                     // clutter.rate, points per scan
  static constexpr std::int64_t kNoiseSamples = 10'000'000;       // noise_fit.samples
  static constexpr std::int64_t kNoiseComponents = 64;            // noise_fit.components, .max_components
  static constexpr std::int64_t kParticlesPerTarget = 1'000'000;  // smc.particles_per_target
  static constexpr std::int64_t kBirthParticles = 1'000'000;      // smc.birth_particles_per_component
  static constexpr std::int64_t kParticles = 10'000'000;          // smc.max_particles
};

// Parses a scenario document. `source_name` is the file name reported in errors.
// Throws ParseError on a syntax error, an unknown key, a wrong type, an out-of-range value
// (including a count beyond ScenarioFileLimits),
// inconsistent dimensions, or dimensions other than `shape` asks for (at motion.F or measurement.H).
Scenario parse_scenario_toml(std::string_view text, const std::string& source_name,
                             const ScenarioShape& shape = {});

// Reads and parses a scenario file; a file that cannot be read is a ParseError without position.
Scenario read_scenario_toml(const std::filesystem::path& path, const ScenarioShape& shape = {});

// A readable, lightly commented TOML document; for a valid scenario (Scenario::validate) within
// ScenarioFileLimits, parse_scenario_toml turns it back into an equal Scenario, every double bit
// for bit.
std::string scenario_to_toml(const Scenario& scenario);

// The mixture as the [[noise]] tables a scenario file takes (what `imfphd fit-noise` prints).
std::string noise_mixture_to_toml(const GaussianMixture& mixture);

}  // namespace imfphd
