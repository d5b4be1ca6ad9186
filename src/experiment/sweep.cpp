#include "imfphd/experiment/sweep.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <system_error>
#include <utility>

#include "imfphd/core/error.hpp"
#include "imfphd/io/scenario_edit.hpp"

namespace imfphd {
namespace {

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

// A decimal number, all of `text` (from_chars, so the locale plays no part).
bool parse_number(std::string_view text, double& value) {
  if (text.starts_with('+')) text.remove_prefix(1);  // from_chars takes "-1" but not "+1"
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size() && std::isfinite(value);
}

// A resolved key (resolve_scenario_key) without its trailing '*'.
std::string_view path_of(std::string_view resolved) {
  if (resolved.ends_with('*')) resolved.remove_suffix(1);
  return resolved;
}

// `inner` is `outer` or a part of it: outer.x, outer[i].
bool contains(std::string_view outer, std::string_view inner) {
  if (!inner.starts_with(outer)) return false;
  return inner.size() == outer.size() || inner[outer.size()] == '.' || inner[outer.size()] == '[';
}

bool is_noise_weight(std::string_view resolved) {
  const std::string_view path = path_of(resolved);
  return path.starts_with("noise[") && path.ends_with("].w") && path.find('.') == path.size() - 2;
}

void check_axes(const Scenario& base, const std::vector<SweepAxis>& axes) {
  if (axes.empty() || axes.size() > 2)
    throw InvalidArgument("a sweep varies one or two keys, got " + std::to_string(axes.size()));
  std::vector<std::string> resolved;
  for (const SweepAxis& axis : axes) {
    if (axis.values.empty()) throw InvalidArgument("'" + axis.key + "': no values to vary it over");
    resolved.push_back(resolve_scenario_key(base, axis.key));
  }
  if (axes.size() < 2) return;
  const std::string both = "'" + axes[0].key + "' and '" + axes[1].key + "'";
  if (axes[0].key == axes[1].key) throw InvalidArgument("'" + axes[0].key + "' is varied twice");
  if (resolved[0] == resolved[1]) throw InvalidArgument(both + " name the same value (" + resolved[0] + ")");
  if (contains(path_of(resolved[0]), path_of(resolved[1])) ||
      contains(path_of(resolved[1]), path_of(resolved[0])))
    throw InvalidArgument(both + " change the same values (one is part of the other)");
  if (is_noise_weight(resolved[0]) && is_noise_weight(resolved[1]))
    throw InvalidArgument(both + " cannot both be varied: setting one noise weight rescales the others");
}

}  // namespace

SweepAxis parse_sweep_axis(std::string_view text) {
  const std::string whole(text);
  const std::size_t equals = text.find('=');
  if (equals == std::string_view::npos)
    throw InvalidArgument("'" + whole + "': expected KEY=V1,V2,... (for example clutter.rate=5,10,20)");
  SweepAxis axis;
  axis.key = std::string(trim(text.substr(0, equals)));
  if (axis.key.empty()) throw InvalidArgument("'" + whole + "': no key before '='");
  const std::string_view list = text.substr(equals + 1);
  if (trim(list).empty()) throw InvalidArgument(whole + ": no values after '='");
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = list.find(',', start);
    const std::string_view item =
        trim(list.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (item.empty()) throw InvalidArgument(whole + ": empty value in the list");
    double value = 0.0;
    if (!parse_number(item, value))
      throw InvalidArgument(whole + ": '" + std::string(item) + "' is not a finite number");
    for (const double seen : axis.values)
      if (seen == value)
        throw InvalidArgument(whole + ": the value " + format_number(value) + " is listed twice");
    axis.values.push_back(value);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return axis;
}

SweepGrid make_sweep_grid(const Scenario& base, const std::vector<SweepAxis>& axes) {
  check_axes(base, axes);
  // Each value alone first, so that an error names the one assignment at fault.
  std::vector<std::vector<EditedScenario>> alone(axes.size());
  for (std::size_t a = 0; a < axes.size(); ++a)
    for (const double v : axes[a].values) alone[a].push_back(edit_scenario(base, {{axes[a].key, v}}));

  SweepGrid grid;
  grid.axes = axes;
  if (axes.size() == 1) {
    for (std::size_t i = 0; i < axes[0].values.size(); ++i)
      grid.points.push_back(
          {{axes[0].values[i]}, std::move(alone[0][i].scenario), std::move(alone[0][i].notes)});
    return grid;
  }
  for (const double u : axes[0].values)
    for (const double v : axes[1].values) {
      EditedScenario edited = edit_scenario(base, {{axes[0].key, u}, {axes[1].key, v}});
      grid.points.push_back({{u, v}, std::move(edited.scenario), std::move(edited.notes)});
    }
  return grid;
}

std::string point_label(const SweepGrid& grid, std::size_t point) {
  std::string label;
  for (std::size_t a = 0; a < grid.axes.size(); ++a)
    label += (a > 0 ? ", " : "") + assignment_text({grid.axes[a].key, grid.points.at(point).values.at(a)});
  return label;
}

SweepResult run_sweep(const SweepGrid& grid, const ExperimentOptions& options,
                      const SweepProgress& progress) {
  SweepResult sweep;
  sweep.points_requested = grid.points.size();
  ExperimentOptions point_options = options;
  for (std::size_t p = 0; p < grid.points.size(); ++p) {
    if (options.cancel != nullptr && options.cancel->load()) {
      sweep.cancelled = true;
      break;
    }
    const std::size_t runs_before = p * options.runs;
    point_options.progress = [&progress, p, runs_before](std::size_t done) {
      if (progress) progress(p, runs_before + done);
    };
    const auto start = std::chrono::steady_clock::now();
    ExperimentResult result = run_experiment(grid.points[p].scenario, point_options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (result.cancelled || result.runs_completed < options.runs) {
      sweep.cancelled = true;
      break;
    }
    sweep.points.push_back({p, std::move(result), seconds});
  }
  return sweep;
}

SweepResult run_sweep(const Scenario& base, const std::vector<SweepAxis>& axes,
                      const ExperimentOptions& options, const SweepProgress& progress) {
  return run_sweep(make_sweep_grid(base, axes), options, progress);
}

}  // namespace imfphd
