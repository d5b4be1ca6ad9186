#pragma once
// Checks of option values shared by every command: each failure names the option and the bad
// value, for example `--seed: '-1' is not an integer in 0..18446744073709551615`. The checks run
// on the text before CLI11 converts it, so nothing is wrapped, saturated or read partly.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "imfphd/filters/filter_kind.hpp"
#include "imfphd/io/scenario_toml.hpp"

namespace imfphd::cli {

// Upper bounds of the counts, stated in each option's help.
inline constexpr std::uint64_t kMaxRuns = 100'000;
inline constexpr std::uint64_t kMaxThreads = 1'024;
// The particle, component and scan counts are those a scenario file may give (ScenarioFileLimits).
inline constexpr std::uint64_t kMaxSmcParticles =
    ScenarioFileLimits::kParticlesPerTarget;  // per expected target
inline constexpr std::uint64_t kMaxTiles = 10'000;
inline constexpr std::uint64_t kMaxComponents = ScenarioFileLimits::kNoiseComponents;
inline constexpr std::uint64_t kMaxScans = ScenarioFileLimits::kScans;
inline constexpr std::uint64_t kMaxUint64 = std::numeric_limits<std::uint64_t>::max();

// A decimal integer in lo..hi: digits only (no sign, space, fraction or base prefix).
CLI::Validator integer_in(std::uint64_t lo, std::uint64_t hi);

// A finite decimal number above `lo` (or at least `lo` when `lo_included`) and at most `hi`.
CLI::Validator number_in(double lo, bool lo_included, double hi = std::numeric_limits<double>::infinity());

// A path that is not the empty string.
CLI::Validator non_empty_path();

// The items of a comma-separated list, trimmed of spaces and tabs. An empty list, an empty item
// ("a,,b", "a,") or an item listed twice is a CLI::ValidationError naming `option`.
std::vector<std::string> split_list(const std::string& option, const std::string& text);

// split_list, then every item an integer in lo..hi (integer_in's message, naming `option`).
std::vector<std::uint64_t> parse_integer_list(const std::string& option, const std::string& text,
                                              std::uint64_t lo, std::uint64_t hi);

// The filter `name` names, or a CLI::ValidationError naming `option` and the known names.
FilterKind parse_filter_option(const std::string& option, const std::string& name);

// split_list, then every item a filter name (parse_filter_option).
std::vector<FilterKind> parse_filter_list(const std::string& option, const std::string& text);

// Throws CLI::ValidationError naming --c and --p when the metrics cannot use them (c^p overflows or
// underflows, say): a bad command line, found before any file is read.
void check_metric_options(double c, double p);

// --c and --p, the OSPA/GOSPA cut-off and order, with their range checks (run, sweep, eval).
void add_metric_options(CLI::App& cmd, double& c, double& p);

// --threads of the Monte Carlo commands (run, sweep): worker threads, each running whole runs.
void add_run_threads_option(CLI::App& cmd, std::size_t& threads);

// "lo..hi" for option help.
std::string range_text(std::uint64_t lo, std::uint64_t hi);

// Throws CLI::ValidationError when `out` (option `out_option`) is the same file as `in` (option
// `in_option`): writing would destroy the input. Same file: std::filesystem::equivalent when both
// exist, otherwise equal weakly_canonical paths. An empty `in` is ignored.
void reject_same_file(const std::string& out_option, const std::filesystem::path& out,
                      const std::string& in_option, const std::filesystem::path& in);

// check_output_file(out), with a folder where a file is to be written (one that exists, or a name
// that can only be a folder: "out/", "out/.", "out/..") reported as a bad command line
// (CLI::ValidationError naming `option`, status 2) like the other bad outputs. For the files a
// command writes inside or beside the path given, `option` is the option that placed them.
void check_output_file_option(const std::string& option, const std::filesystem::path& out);

}  // namespace imfphd::cli
