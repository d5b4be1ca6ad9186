#include "option_checks.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <sstream>
#include <system_error>

#include "imfphd/core/error.hpp"
#include "imfphd/core/thread_pool.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "imfphd/metrics/run_metrics.hpp"

namespace imfphd::cli {
namespace {

std::string in_quotes(const std::string& text) {
  return "'" + text + "'";
}

std::string integer_error(const std::string& text, std::uint64_t lo, std::uint64_t hi) {
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  std::uint64_t value = 0;
  if (digits) {
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (error == std::errc() && end == text.data() + text.size() && value >= lo && value <= hi) return {};
  }
  return in_quotes(text) + " is not an integer in " + range_text(lo, hi);
}

std::string short_number(double v) {
  std::ostringstream out;
  out << std::setprecision(15) << v;
  return out.str();
}

}  // namespace

std::string range_text(std::uint64_t lo, std::uint64_t hi) {
  return std::to_string(lo) + ".." + std::to_string(hi);
}

CLI::Validator integer_in(std::uint64_t lo, std::uint64_t hi) {
  return CLI::Validator([lo, hi](std::string& text) { return integer_error(text, lo, hi); },
                        "in " + range_text(lo, hi));
}

CLI::Validator number_in(double lo, bool lo_included, double hi) {
  std::string what = std::string(lo_included ? ">= " : "> ") + short_number(lo);
  if (std::isfinite(hi)) what += " and <= " + short_number(hi);
  return CLI::Validator(
      [lo, lo_included, hi, what](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        const double v = text.empty() || std::isspace(static_cast<unsigned char>(text[0])) != 0
                             ? std::nan("")
                             : std::strtod(begin, &end);
        const bool parsed = end != nullptr && end == begin + text.size() && std::isfinite(v);
        if (parsed && (lo_included ? v >= lo : v > lo) && v <= hi) return {};
        return in_quotes(text) + (parsed ? " is not a number " : " is not a finite number ") + what;
      },
      what);
}

CLI::Validator non_empty_path() {
  return CLI::Validator(
      [](std::string& text) { return text.empty() ? std::string("the path is empty") : std::string(); }, "");
}

std::vector<std::string> split_list(const std::string& option, const std::string& text) {
  std::vector<std::string> items;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    const std::string raw =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto first = raw.find_first_not_of(" \t");
    if (first == std::string::npos)
      throw CLI::ValidationError(option, text.find_first_not_of(" \t") == std::string::npos
                                             ? "the list is empty"
                                             : "empty item in the list " + in_quotes(text));
    std::string item = raw.substr(first, raw.find_last_not_of(" \t") - first + 1);
    for (const std::string& seen : items)
      if (seen == item) throw CLI::ValidationError(option, in_quotes(item) + " is listed twice");
    items.push_back(std::move(item));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return items;
}

FilterKind parse_filter_option(const std::string& option, const std::string& name) {
  try {
    return parse_filter_kind(name);
  } catch (const InvalidArgument& e) {
    throw CLI::ValidationError(option, e.what());
  }
}

std::vector<FilterKind> parse_filter_list(const std::string& option, const std::string& text) {
  std::vector<FilterKind> kinds;
  for (const std::string& item : split_list(option, text)) kinds.push_back(parse_filter_option(option, item));
  return kinds;
}

std::vector<std::uint64_t> parse_integer_list(const std::string& option, const std::string& text,
                                              std::uint64_t lo, std::uint64_t hi) {
  std::vector<std::uint64_t> values;
  for (const std::string& item : split_list(option, text)) {
    const std::string error = integer_error(item, lo, hi);
    if (!error.empty()) throw CLI::ValidationError(option, error);
    values.push_back(std::stoull(item));
  }
  // "10,010" are two spellings of one value.
  for (std::size_t i = 0; i < values.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (values[i] == values[j])
        throw CLI::ValidationError(option, in_quotes(std::to_string(values[i])) + " is listed twice");
  return values;
}

void reject_same_file(const std::string& out_option, const std::filesystem::path& out,
                      const std::string& in_option, const std::filesystem::path& in) {
  namespace fs = std::filesystem;
  if (in.empty() || out.empty()) return;
  std::error_code ec;
  bool same = false;
  if (fs::exists(out, ec) && fs::exists(in, ec)) {
    same = fs::equivalent(out, in, ec);
  } else {
    const fs::path a = fs::weakly_canonical(out, ec);
    const fs::path b = ec ? fs::path() : fs::weakly_canonical(in, ec);
    same = !ec && a == b;
  }
  if (same)
    throw CLI::ValidationError(out_option, in_quotes(out.string()) + " is the same file as " + in_option +
                                               " " + in_quotes(in.string()) +
                                               "; writing it would destroy the input");
}

void check_metric_options(double c, double p) {
  MetricParameters params;
  params.c = c;
  params.p = p;
  try {
    validate(params);
  } catch (const InvalidArgument& e) {
    throw CLI::ValidationError("--c, --p", e.what());
  }
}

void check_output_file_option(const std::string& option, const std::filesystem::path& out) {
  std::error_code ec;
  if (std::filesystem::is_directory(out, ec))
    throw CLI::ValidationError(option, in_quotes(out.string()) + " is a folder; a file name is needed here");
  // A name that can only be a folder ("out/", "out/.", "out/..") is one even before it exists.
  const std::filesystem::path name = out.filename();
  if (!out.empty() && (name.empty() || name == "." || name == ".."))
    throw CLI::ValidationError(option,
                               in_quotes(out.string()) + " names a folder; a file name is needed here");
  // A file where one of the path's folders goes ("afile/out.csv") is as bad a path as a folder
  // where the file goes. The nearest of its folders that exists must be a folder.
  for (std::filesystem::path folder = out.parent_path(); !folder.empty(); folder = folder.parent_path()) {
    const auto status = std::filesystem::status(folder, ec);
    // Under a file (ENOTDIR): look further up. Missing (ENOENT): every folder above is one.
    const bool missing =
        ec ? ec == std::errc::not_a_directory : status.type() == std::filesystem::file_type::not_found;
    if (ec && !missing) break;  // missing, or unreadable (check_output_file says why)
    if (missing) {
      if (folder == folder.parent_path()) break;
      continue;  // made when the file is written
    }
    if (!std::filesystem::is_directory(status))
      throw CLI::ValidationError(option, in_quotes(folder.string()) + " is a file, where a folder of " +
                                             in_quotes(out.string()) + " goes");
    break;
  }
  check_output_file(out);
}

void add_metric_options(CLI::App& cmd, double& c, double& p) {
  cmd.add_option("--c", c, "OSPA/GOSPA cut-off c")->capture_default_str()->check(number_in(0.0, false));
  cmd.add_option("--p", p, "OSPA/GOSPA order p")->capture_default_str()->check(number_in(1.0, true, 1e6));
}

void add_run_threads_option(CLI::App& cmd, std::size_t& threads) {
  cmd.add_option(
         "--threads", threads,
         "Worker threads, each running whole runs; at most the CPUs the process may run on (default: those" +
             (hardware_threads() > 0 ? ", " + std::to_string(hardware_threads()) : std::string()) + ")")
      ->check(integer_in(1, kMaxThreads));
}

}  // namespace imfphd::cli
