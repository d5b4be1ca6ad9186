#include "sweep_report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "figures.hpp"
#include "imfphd/io/csv.hpp"
#include "imfphd/io/scenario_edit.hpp"
#include "run_report.hpp"
#include "sweep_figures.hpp"

namespace imfphd::cli {
namespace {

using nlohmann::ordered_json;
namespace fs = std::filesystem;

// Four significant digits for the tables people read.
std::string readable(double v) {
  if (std::isnan(v)) return "n/a";
  std::ostringstream out;
  out << std::setprecision(4) << v;
  return out.str();
}

const std::vector<const char*> kSweepFiles = {"summary.md", "summary.json", "run_info.json", "sweep.csv"};

fs::path point_dir(const fs::path& dir, const SweepGrid& grid, std::size_t point) {
  return dir / "points" / point_slug(grid, point);
}

std::string values_text(const std::vector<double>& values) {
  std::string out;
  for (const double v : values) out += (out.empty() ? "" : ", ") + format_number(v);
  return out;
}

// A name a sweep writes, relative to its folder: the top-level files, figures/NAME.{dat,gp,png,svg}
// and points/<slug>/ followed by a name `imfphd run` writes.
bool is_sweep_file_name(const std::string& name) {
  const fs::path p(name);
  if (name.empty() || p.is_absolute() || p.lexically_normal().generic_string() != name) return false;
  std::vector<std::string> parts;
  for (const auto& part : p) parts.push_back(part.string());
  for (const std::string& part : parts)
    if (part.empty() || part == "." || part == ".." || part.starts_with(".")) return false;
  if (parts.size() == 1)
    return std::find(kSweepFiles.begin(), kSweepFiles.end(), parts[0]) != kSweepFiles.end();
  if (parts.size() == 2 && parts[0] == "figures") {
    const std::string extension = p.extension().string();
    return extension == ".dat" || extension == ".gp" || extension == ".png" || extension == ".svg";
  }
  if (parts.size() < 3 || parts[0] != "points") return false;
  fs::path rest;
  for (std::size_t i = 2; i < parts.size(); ++i) rest /= parts[i];
  return is_run_file_name(rest.generic_string());
}

}  // namespace

std::string point_slug(const SweepGrid& grid, std::size_t point) {
  std::string slug;
  for (std::size_t a = 0; a < grid.axes.size(); ++a) {
    slug += a > 0 ? "," : "";
    const std::string& key = grid.axes[a].key;
    for (const char c : key)
      if (c != '[' && c != ']' && c != '*') slug += c;
    slug += key.ends_with('*') ? "=x" : "=";
    slug += format_number(grid.points.at(point).values.at(a));
  }
  return slug;
}

std::vector<std::string> distinct_notes(const SweepGrid& grid, std::size_t points) {
  std::vector<std::string> notes;
  for (std::size_t p = 0; p < std::min(points, grid.points.size()); ++p)
    for (const std::string& note : grid.points[p].notes)
      if (std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
  return notes;
}

std::vector<fs::path> sweep_output_files(const fs::path& dir, const SweepGrid& grid,
                                         const std::vector<std::string>& entries) {
  std::vector<fs::path> paths;
  for (const char* name : kSweepFiles) paths.push_back(dir / name);
  for (std::size_t p = 0; p < grid.points.size(); ++p)
    for (const fs::path& path : run_output_files(point_dir(dir, grid, p), entries)) paths.push_back(path);
  for (const std::string& name : sweep_figure_file_names(grid, entries))
    paths.push_back(dir / "figures" / name);
  return paths;
}

std::string sweep_csv(const SweepGrid& grid, const SweepResult& sweep) {
  std::string text;
  for (const SweepAxis& axis : grid.axes) text += axis.key + ",";
  text += "filter,ospa,gospa,cardinality_error,ms_per_scan\n";
  for (const SweepPointResult& point : sweep.points)
    for (const FilterSummary& f : point.result.filters) {
      for (const double v : grid.points[point.point].values) {
        append_number(text, v);
        text += ',';
      }
      text += f.name;
      for (const double v : {f.mean.ospa, f.mean.gospa, f.cardinality_error, f.ms_per_scan}) {
        text += ',';
        append_number(text, v);
      }
      text += '\n';
    }
  return text;
}

void stage_sweep_points(StagedFiles& files, const fs::path& dir, const SweepGrid& grid,
                        const SweepResult& sweep, const SweepContext& context) {
  for (const SweepPointResult& point : sweep.points) {
    const fs::path folder = point_dir(dir, grid, point.point);
    const Scenario& scenario = grid.points[point.point].scenario;
    const std::size_t first = files.targets().size();
    stage_run_data(files, folder, point.result, scenario);
    FigureOutcome not_drawn;
    not_drawn.note =
        "a sweep writes each point's figure data and scripts without drawing them (`gnuplot ospa.gp` "
        "in figures/ draws one)";
    stage_figures(files, folder / "figures", experiment_figures(point.result), not_drawn);

    RunContext run;
    run.scenario_source = context.scenario_source + ", sweep point " + point_label(grid, point.point);
    run.threads = point.result.threads;
    run.wall_seconds = point.wall_seconds;
    run.figures = false;
    run.figures_note = not_drawn.note;
    const std::vector<fs::path> targets = files.targets();
    for (std::size_t i = first; i < targets.size(); ++i)
      run.files.push_back(targets[i].lexically_relative(folder).generic_string());
    for (const char* name : {"run_info.json", "summary.json", "summary.md"}) run.files.emplace_back(name);
    files.stage(folder / "run_info.json", run_info_json(point.result, run));
    files.stage(folder / "summary.json", summary_json(scenario, point.result, run.scenario_source));
    files.stage(folder / "summary.md", summary_markdown(scenario, point.result, run));
  }
}

std::string sweep_summary_json(const SweepGrid& grid, const SweepResult& sweep, const SweepContext& context) {
  ordered_json out;
  out["command"] = "sweep";
  out["scenario"] = {{"name", context.scenario_name}, {"source", context.scenario_source}};
  ordered_json vary = ordered_json::array();
  for (const SweepAxis& axis : grid.axes) vary.push_back({{"key", axis.key}, {"values", axis.values}});
  out["vary"] = vary;
  out["runs"] = context.runs;
  out["seed"] = context.seed;
  out["metric"] = {{"c", context.metrics.c}, {"p", context.metrics.p}};
  out["filters"] = context.entries;
  out["points_requested"] = sweep.points_requested;
  out["points_completed"] = sweep.points.size();
  out["interrupted"] = sweep.cancelled;
  ordered_json points = ordered_json::array();
  for (const SweepPointResult& point : sweep.points) {
    const SweepPoint& at = grid.points[point.point];
    ordered_json entry;
    ordered_json values;
    for (std::size_t a = 0; a < grid.axes.size(); ++a) values[grid.axes[a].key] = at.values[a];
    entry["values"] = values;
    entry["folder"] = "points/" + point_slug(grid, point.point);
    entry["scans"] = at.scenario.scans;
    entry["notes"] = at.notes;
    entry["best_filter"] = best_by_ospa(point.result).name;
    ordered_json filters = ordered_json::array();
    for (const FilterSummary& f : point.result.filters)
      filters.push_back({{"filter", f.name},
                         {"mean_ospa", f.mean.ospa},
                         {"mean_gospa", f.mean.gospa},
                         {"mean_cardinality_error", f.cardinality_error}});
    entry["filters"] = filters;
    points.push_back(entry);
  }
  out["points"] = points;
  return out.dump(2) + "\n";
}

std::string sweep_run_info_json(const SweepGrid& grid, const SweepResult& sweep,
                                const SweepContext& context) {
  ordered_json out;
  out["command"] = "sweep";
  out["threads"] = context.threads;
  out["wall_seconds"] = context.wall_seconds;
  out["points_completed"] = sweep.points.size();
  out["interrupted"] = sweep.cancelled;
  out["figures"] = context.figures;
  if (!context.figures) out["figures_note"] = context.figures_note;
  // What this sweep wrote: the next sweep into the folder removes those of these it does not rewrite.
  out["files"] = context.files;
  ordered_json timing = ordered_json::array();
  for (const SweepPointResult& point : sweep.points) {
    ordered_json filters = ordered_json::array();
    for (const FilterSummary& f : point.result.filters)
      filters.push_back({{"filter", f.name}, {"ms_per_scan", f.ms_per_scan}});
    timing.push_back({{"folder", "points/" + point_slug(grid, point.point)},
                      {"wall_seconds", point.wall_seconds},
                      {"filters", filters}});
  }
  out["timing"] = timing;
  return out.dump(2) + "\n";
}

std::string sweep_summary_markdown(const SweepGrid& grid, const SweepResult& sweep,
                                   const SweepContext& context) {
  std::ostringstream out;
  out << "# imfphd sweep: " << context.scenario_name << "\n\n";
  if (sweep.cancelled)
    out << "**INTERRUPTED: these results cover only the " << sweep.points.size() << " of "
        << sweep.points_requested << " points that completed (a point stopped part way is left out).**\n\n";
  out << "- scenario: `" << context.scenario_source << "` (" << context.scenario_name << ")\n";
  for (const SweepAxis& axis : grid.axes)
    out << "- varied: `" << axis.key << "` over " << values_text(axis.values) << "\n";
  out << "- Monte Carlo runs per point: " << context.runs << " (seed " << context.seed
      << ", the same at every point)\n";
  out << "- filters: ";
  for (std::size_t i = 0; i < context.entries.size(); ++i) out << (i > 0 ? ", " : "") << context.entries[i];
  out << "\n- metrics: OSPA and GOSPA (alpha = 2) on positions, c = " << readable(context.metrics.c)
      << ", p = " << readable(context.metrics.p) << "; means over all scans and runs\n";
  out << "- " << counted(context.threads, "thread") << ", " << std::fixed << std::setprecision(1)
      << context.wall_seconds << " s wall time\n"
      << std::defaultfloat;

  const std::vector<std::string> notes = distinct_notes(grid, sweep.points.size());
  if (!notes.empty()) out << "\n## Notes\n\n";
  for (const std::string& note : notes) out << "- " << note << "\n";

  out << "\n## Results\n\n|";
  for (const SweepAxis& axis : grid.axes) out << " `" << axis.key << "` |";
  out << " filter | mean OSPA | mean GOSPA | mean cardinality error | ms per scan |\n|";
  for (std::size_t a = 0; a < grid.axes.size(); ++a) out << "---:|";
  out << "---|---:|---:|---:|---:|\n";
  for (const SweepPointResult& point : sweep.points) {
    const std::string& best = best_by_ospa(point.result).name;
    for (const FilterSummary& f : point.result.filters) {
      out << "|";
      for (const double v : grid.points[point.point].values) out << " " << format_number(v) << " |";
      const std::string ospa = readable(f.mean.ospa);
      out << " " << f.name << " | " << (f.name == best ? "**" + ospa + "**" : ospa) << " | "
          << readable(f.mean.gospa) << " | " << readable(f.cardinality_error) << " | "
          << readable(f.ms_per_scan) << " |\n";
    }
  }
  out << "\nThe least mean OSPA at each point is in bold. Cardinality error is the mean of |estimated - "
         "true| "
         "number of targets; time per scan is the filter's predict, update, reduce and extract.\n";

  if (grid.axes.size() == 2 && !sweep.points.empty()) {
    out << "\n## Best filter by mean OSPA\n\n| `" << grid.axes[0].key << "` \\ `" << grid.axes[1].key
        << "` |";
    for (const double v : grid.axes[1].values) out << " " << format_number(v) << " |";
    out << "\n|---:|";
    for (std::size_t j = 0; j < grid.axes[1].values.size(); ++j) out << "---|";
    out << "\n";
    const std::size_t columns = grid.axes[1].values.size();
    for (std::size_t i = 0; i < grid.axes[0].values.size(); ++i) {
      out << "| " << format_number(grid.axes[0].values[i]) << " |";
      for (std::size_t j = 0; j < columns; ++j) {
        const std::size_t p = i * columns + j;
        out << " " << (p < sweep.points.size() ? best_by_ospa(sweep.points[p].result).name : "") << " |";
      }
      out << "\n";
    }
  }

  out << "\n## Figures\n\n";
  if (context.figures) {
    const std::string first = grid.axes.size() == 1 ? "ospa" : "best";
    out << "![" << (grid.axes.size() == 1 ? "Mean OSPA" : "Best filter") << "](figures/" << first
        << ".png)\n\n"
        << "All figures are in `figures/` (.png and .svg, with their data and scripts); docs/sweep.md says "
           "what "
           "each shows.\n";
  } else {
    out << "Not all drawn: " << context.figures_note << "\n";
  }

  out << "\n## Points\n\nEach point's folder holds what `imfphd run` writes (its figures' data and scripts, "
         "not drawn):\n\n";
  for (const SweepPointResult& point : sweep.points) {
    const std::string slug = point_slug(grid, point.point);
    out << "- [" << point_label(grid, point.point) << "](points/" << slug << "/summary.md)\n";
  }
  return out.str();
}

void stage_sweep_summaries(StagedFiles& files, const fs::path& dir, const SweepGrid& grid,
                           const SweepResult& sweep, SweepContext& context) {
  files.stage(dir / "sweep.csv", sweep_csv(grid, sweep));
  context.files.clear();
  for (const fs::path& target : files.targets())
    context.files.push_back(target.lexically_relative(dir).generic_string());
  for (const char* name : {"run_info.json", "summary.json", "summary.md"}) context.files.emplace_back(name);
  files.stage(dir / "run_info.json", sweep_run_info_json(grid, sweep, context));
  files.stage(dir / "summary.json", sweep_summary_json(grid, sweep, context));
  files.stage(dir / "summary.md", sweep_summary_markdown(grid, sweep, context));
}

std::vector<std::string> previous_sweep_files(const fs::path& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir / "run_info.json", std::ios::binary);
  if (!in) return names;
  const ordered_json info = ordered_json::parse(in, nullptr, false);
  if (info.is_discarded() || !info.is_object() || !info.contains("command") || info["command"] != "sweep" ||
      !info.contains("files") || !info["files"].is_array())
    return names;
  for (const auto& entry : info["files"])
    if (entry.is_string() && is_sweep_file_name(entry.get<std::string>()))
      names.push_back(entry.get<std::string>());
  return names;
}

}  // namespace imfphd::cli
