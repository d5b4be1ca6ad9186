#include "sweep_figures.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>

#include "imfphd/io/csv.hpp"

namespace imfphd::cli {
namespace {

constexpr const char* kReference = "mixture-gmphd";

struct Metric {
  const char* name;   // figure name
  const char* label;  // axis label
  double (*value)(const FilterSummary&);
};

const Metric kMetrics[] = {
    {"ospa", "mean OSPA", [](const FilterSummary& f) { return f.mean.ospa; }},
    {"gospa", "mean GOSPA", [](const FilterSummary& f) { return f.mean.gospa; }},
    {"cardinality_error", "mean cardinality error",
     [](const FilterSummary& f) { return f.cardinality_error; }},
    {"ms_per_scan", "ms per scan", [](const FilterSummary& f) { return f.ms_per_scan; }},
};

std::string number(double v) {
  std::ostringstream out;
  out << std::setprecision(9) << v;
  return out.str();
}

std::string runs_text(const SweepResult& sweep) {
  const std::size_t runs = sweep.points.empty() ? 0 : sweep.points.front().result.runs_completed;
  return std::to_string(runs) + (runs == 1 ? " run" : " runs") + " per point";
}

std::vector<std::string> entry_names(const SweepResult& sweep) {
  std::vector<std::string> names;
  if (!sweep.points.empty())
    for (const FilterSummary& f : sweep.points.front().result.filters) names.push_back(f.name);
  return names;
}

// A log x axis when every value is positive and they span more than a factor of 20.
std::string x_axis(const std::vector<double>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  if (*lo > 0.0 && *hi > 20.0 * *lo) return "set logscale x\n";
  return "";
}

FigureFiles one_key_figures(const SweepGrid& grid, const SweepResult& sweep) {
  FigureFiles figures;
  const std::string& key = grid.axes[0].key;
  std::vector<std::size_t> order(sweep.points.size());
  std::iota(order.begin(), order.end(), 0);
  const auto value = [&](std::size_t i) { return grid.points[sweep.points[i].point].values[0]; };
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return value(a) < value(b); });
  std::vector<double> values;
  for (const std::size_t i : order) values.push_back(value(i));
  const std::vector<std::string> names = entry_names(sweep);

  for (const Metric& metric : kMetrics) {
    std::string data = "# " + key;
    for (const std::string& name : names) data += ' ' + name;
    data += "  (" + std::string(metric.label) + " over " + runs_text(sweep) + ")\n";
    for (const std::size_t i : order) {
      append_number(data, value(i));
      for (const FilterSummary& f : sweep.points[i].result.filters) {
        data += ' ';
        append_number(data, metric.value(f));
      }
      data += '\n';
    }
    std::string label = metric.label;
    label[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(label[0])));
    std::string body = "set title \"" + label + " against " + key + " (" + runs_text(sweep) +
                       ")\" noenhanced\nset xlabel \"" + key + "\" noenhanced\nset ylabel \"" + metric.label +
                       "\"\nset key noenhanced\n" + x_axis(values) +
                       "set offsets graph 0.02, graph 0.02, 0, 0\n" + "set yrange [0:*]\nplot ";
    for (std::size_t f = 0; f < names.size(); ++f)
      body += (f > 0 ? ", " : "") + std::string("'") + metric.name +
              ".dat' using 1:" + std::to_string(f + 2) + " with linespoints lw 2 pt 7 lc rgb \"" +
              filter_colour(f) + "\" title \"" + names[f] + "\"";
    figures.files.emplace_back(std::string(metric.name) + ".dat", data);
    figures.files.emplace_back(
        std::string(metric.name) + ".gp",
        gnuplot_script(metric.name, std::string(metric.label) + " against " + key + " for every filter",
                       body + "\n"));
    figures.names.emplace_back(metric.name);
  }
  return figures;
}

// The settings of a map: cells at (i, j), the indices of the two keys' values, labelled by value.
std::string grid_axes(const SweepGrid& grid) {
  std::string out = "unset grid\nset style fill solid 1.0 noborder\nset size ratio -1\n";
  const char* axis_names[] = {"x", "y"};
  for (std::size_t a = 0; a < 2; ++a) {
    const std::vector<double>& values = grid.axes[a].values;
    out += "set " + std::string(axis_names[a]) + "label \"" + grid.axes[a].key + "\" noenhanced\n";
    out += "set " + std::string(axis_names[a]) +
           "range [-0.5:" + number(static_cast<double>(values.size()) - 0.5) + "]\n";
    out += "set " + std::string(axis_names[a]) + "tics (";
    for (std::size_t i = 0; i < values.size(); ++i)
      out += (i > 0 ? ", " : "") + std::string("\"") + format_number(values[i]) + "\" " + std::to_string(i);
    out += ")\n";
  }
  return out;
}

void cell(std::string& data, const SweepGrid& grid, std::size_t point) {
  const std::size_t columns = grid.axes[1].values.size();
  append_number(data, static_cast<std::int64_t>(point / columns));
  data += ' ';
  append_number(data, static_cast<std::int64_t>(point % columns));
}

std::int64_t colour_value(const std::string& hex) {
  return std::stoll(hex.substr(1), nullptr, 16);
}

FigureFiles two_key_figures(const SweepGrid& grid, const SweepResult& sweep) {
  FigureFiles figures;
  const std::vector<std::string> names = entry_names(sweep);
  const std::string axes = grid_axes(grid);

  std::string best =
      "# i j colour mean_ospa filter  (the filter with the least mean OSPA; i, j: the indices of " +
      grid.axes[0].key + "'s and " + grid.axes[1].key + "'s values)\n";
  for (const SweepPointResult& point : sweep.points) {
    const FilterSummary& b = best_by_ospa(point.result);
    const std::size_t index = static_cast<std::size_t>(&b - point.result.filters.data());
    cell(best, grid, point.point);
    best += ' ' + std::to_string(colour_value(filter_colour(index))) + ' ';
    append_number(best, b.mean.ospa);
    best += " \"" + b.name + "\"\n";
  }
  std::string plot = "set title \"Best filter by mean OSPA (" + runs_text(sweep) +
                     ")\"\nplot 'best.dat' using 1:2:(0.5):(0.5):3 with boxxyerror lc rgb variable notitle, "
                     "'' using 1:2:(sprintf(\"%s\\n%.3g\", strcol(5), $4)) with labels font \",8\" notitle";
  for (std::size_t f = 0; f < names.size(); ++f)
    plot += ", keyentry with boxes lc rgb \"" + filter_colour(f) + "\" title \"" + names[f] + "\"";
  figures.files.emplace_back("best.dat", best);
  figures.files.emplace_back("best.gp", gnuplot_script("best", "the best filter by mean OSPA at each point",
                                                       axes + "set key noenhanced\n" + plot + "\n"));
  figures.names.emplace_back("best");

  const std::string reference = relative_reference(names);
  for (std::size_t f = 0; f < names.size(); ++f) {
    if (names[f] == reference) continue;
    std::string data = "# i j ratio  (mean OSPA of " + names[f] + " over " +
                       (reference.empty() ? "the best filter's" : reference + "'s") + " at each point)\n";
    double lo = 1.0, hi = 1.0;
    for (const SweepPointResult& point : sweep.points) {
      const std::vector<FilterSummary>& filters = point.result.filters;
      double denominator = best_by_ospa(point.result).mean.ospa;
      for (const FilterSummary& g : filters)
        if (g.name == reference) denominator = g.mean.ospa;
      const double numerator = filters[f].mean.ospa;
      const double ratio = denominator > 0.0 ? numerator / denominator : (numerator == 0.0 ? 1.0 : NAN);
      cell(data, grid, point.point);
      data += ' ';
      if (std::isfinite(ratio)) {
        append_number(data, ratio);
        lo = std::min(lo, ratio);
        hi = std::max(hi, ratio);
      } else {
        data += "NaN";
      }
      data += '\n';
    }
    if (hi - lo < 1e-3) {
      lo = std::min(lo, 0.95);
      hi = std::max(hi, 1.05);
    }
    // White at 1, green below (better than the reference), red above.
    std::string palette = "set palette defined (";
    if (lo < 1.0) palette += number(lo) + " \"#1a9850\", ";
    palette += "1 \"#f7f7f7\"";
    if (hi > 1.0) palette += ", " + number(hi) + " \"#d73027\"";
    palette += ")\nset cbrange [" + number(lo) + ":" + number(hi) + "]\n";
    const std::string name = "relative_" + names[f];
    const std::string over = reference.empty() ? "the best filter's" : reference + "'s";
    figures.files.emplace_back(name + ".dat", data);
    figures.files.emplace_back(
        name + ".gp",
        gnuplot_script(name, "mean OSPA of " + names[f] + " over " + over + " at each point",
                       axes + "unset key\nset datafile missing \"NaN\"\n" + palette +
                           "set cblabel \"mean OSPA / " + over + "\" noenhanced\nset title \"Mean OSPA of " +
                           names[f] + " over " + over + " (" + runs_text(sweep) + ")\" noenhanced\nplot '" +
                           name +
                           ".dat' using 1:2:(0.5):(0.5):3 with boxxyerror lc palette notitle, '' using "
                           "1:2:(sprintf(\"%.3f\", $3)) with labels notitle\n"));
    figures.names.push_back(name);
  }
  return figures;
}

}  // namespace

const FilterSummary& best_by_ospa(const ExperimentResult& result) {
  const FilterSummary* best = &result.filters.front();
  for (const FilterSummary& f : result.filters)
    if (f.mean.ospa < best->mean.ospa) best = &f;
  return *best;
}

std::string relative_reference(const std::vector<std::string>& entries) {
  return std::find(entries.begin(), entries.end(), kReference) != entries.end() ? kReference : "";
}

FigureFiles sweep_figures(const SweepGrid& grid, const SweepResult& sweep) {
  if (sweep.points.empty()) return {};
  return grid.axes.size() == 1 ? one_key_figures(grid, sweep) : two_key_figures(grid, sweep);
}

std::vector<std::string> sweep_figure_file_names(const SweepGrid& grid,
                                                 const std::vector<std::string>& entries) {
  std::vector<std::string> figures;
  if (grid.axes.size() == 1) {
    for (const Metric& metric : kMetrics) figures.emplace_back(metric.name);
  } else {
    figures.emplace_back("best");
    const std::string reference = relative_reference(entries);
    for (const std::string& name : entries)
      if (name != reference) figures.push_back("relative_" + name);
  }
  std::vector<std::string> files;
  for (const std::string& figure : figures)
    for (const char* extension : {".dat", ".gp", ".png", ".svg"}) files.push_back(figure + extension);
  return files;
}

}  // namespace imfphd::cli
