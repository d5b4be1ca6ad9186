// `imfphd bench`: time per scan of the filters on the tiled paper world (T copies side by side).
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "commands.hpp"
#include "figures.hpp"
#include "imfphd/experiment/tiled_benchmark.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "option_checks.hpp"
#include "progress.hpp"

namespace imfphd::cli {

namespace {
struct BenchOptions {
  std::string tiles = "1,10,100,1000,2500";
  int scans = 30;
  std::string filters = "imf-gmphd";
  std::size_t threads = 1;
  std::uint64_t seed = 1;
  double min_time = TiledBenchOptions{}.min_seconds;
  std::string out;
  bool no_figure = false;
  bool phases = false;
};

std::string rows_json(const std::vector<TiledBenchRow>& rows) {
  nlohmann::ordered_json out = nlohmann::ordered_json::array();
  for (const auto& r : rows) {
    nlohmann::ordered_json row = {{"tiles", r.tiles},
                                  {"targets", r.targets},
                                  {"measurements_per_scan", r.measurements_per_scan},
                                  {"components", r.components},
                                  {"filter", r.filter},
                                  {"threads", r.threads},
                                  {"ms_per_scan_median", r.ms_per_scan_median},
                                  {"ms_per_scan_p90", r.ms_per_scan_p90}};
    if (r.phases) {
      row["ms_predict_median"] = r.phases->predict;
      row["ms_update_median"] = r.phases->update;
      row["ms_reduce_median"] = r.phases->reduce;
      row["ms_extract_median"] = r.phases->extract;
    }
    out.push_back(std::move(row));
  }
  return out.dump(2) + "\n";
}

// With phases, four more columns: the median milliseconds of each step of a scan.
void print_table(std::ostream& os, const std::vector<TiledBenchRow>& rows) {
  const bool phases = !rows.empty() && rows.front().phases.has_value();
  os << std::left << std::setw(7) << "tiles" << std::setw(9) << "targets" << std::setw(14) << "meas/scan"
     << std::setw(12) << "components" << std::setw(16) << "filter" << std::setw(9) << "threads" << std::right
     << std::setw(12) << "ms median" << std::setw(12) << "ms p90";
  if (phases)
    for (const char* step : {"predict", "update", "reduce", "extract"}) os << std::setw(12) << step;
  os << '\n';
  for (const auto& r : rows) {
    os << std::left << std::setw(7) << r.tiles << std::setw(9) << r.targets << std::setw(14) << std::fixed
       << std::setprecision(1) << r.measurements_per_scan << std::setw(12) << r.components << std::setw(16)
       << r.filter << std::setw(9) << r.threads << std::right << std::setprecision(4) << std::setw(12)
       << r.ms_per_scan_median << std::setw(12) << r.ms_per_scan_p90;
    if (r.phases)
      for (const double ms : {r.phases->predict, r.phases->update, r.phases->reduce, r.phases->extract})
        os << std::setw(12) << ms;
    os << '\n';
  }
}

// Time per scan against targets on log-log axes, one line per filter.
FigureFiles bench_figure(const std::vector<TiledBenchRow>& rows, const std::vector<std::string>& filters) {
  std::ostringstream data;
  data << "# filter index, targets, ms per scan (median), ms per scan (p90)\n";
  std::string plot =
      "set title \"Time per scan on the tiled paper world\"\n"
      "set xlabel \"targets\"\nset ylabel \"ms per scan (median)\"\n"
      "set logscale xy\nset format x \"10^{%L}\"\nplot ";
  for (std::size_t f = 0; f < filters.size(); ++f) {
    // In order of targets, whatever the order of --tiles, so that the line does not double back.
    std::vector<const TiledBenchRow*> line;
    for (const auto& r : rows)
      if (r.filter == filters[f]) line.push_back(&r);
    std::stable_sort(line.begin(), line.end(),
                     [](const TiledBenchRow* a, const TiledBenchRow* b) { return a->targets < b->targets; });
    for (const TiledBenchRow* r : line)
      data << f << ' ' << r->targets << ' ' << std::setprecision(9) << r->ms_per_scan_median << ' '
           << r->ms_per_scan_p90 << '\n';
    data << "\n\n";
    plot += (f > 0 ? ", " : "") + std::string("'bench.dat' index ") + std::to_string(f) +
            " using 2:3 with linespoints lw 2 pt 7 title \"" + filters[f] + "\"";
  }
  FigureFiles figure;
  figure.files = {{"bench.dat", data.str()},
                  {"bench.gp", gnuplot_script("bench", "time per scan against targets", plot + "\n")}};
  figure.names = {"bench"};
  return figure;
}
}  // namespace

void add_bench_command(CLI::App& app) {
  auto opts = std::make_shared<BenchOptions>();
  auto* cmd = app.add_subcommand("bench", "Time per scan of the filters on the tiled paper world");
  cmd->add_option("--tiles", opts->tiles, "Tile counts, comma separated, each in " + range_text(1, kMaxTiles))
      ->capture_default_str();
  cmd->add_option("--scans", opts->scans, "Timed scans per tile count (after a warm-up)")
      ->capture_default_str()
      ->check(integer_in(1, 55));
  cmd->add_option("--filters", opts->filters, "Filters (comma separated): " + filter_names())
      ->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Threads per filter")
      ->capture_default_str()
      ->check(integer_in(1, kMaxThreads));
  cmd->add_option("--seed", opts->seed, "Simulation seed")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  cmd->add_option("--min-time", opts->min_time,
                  "Rerun a tile count (new filter, same measurements) until its runs take this many seconds "
                  "(at most " +
                      std::to_string(kMaxBenchRuns) +
                      " runs); the median and p90 are over all their timed scans")
      ->capture_default_str()
      ->check(number_in(0.0, true, 3600.0));
  cmd->add_option("--out", opts->out, "Write the rows as JSON to this file (and the figure next to it)")
      ->check(non_empty_path());
  cmd->add_flag("--no-figure", opts->no_figure, "Do not draw the time-per-scan figure");
  cmd->add_flag("--phases", opts->phases,
                "Also time each step of a scan (predict, update, reduce, extract): median ms per scan of "
                "each, as columns of the table and ms_<step>_median keys of the JSON");
  cmd->callback([opts] {
    TiledBenchOptions options;
    options.tiles.clear();
    for (const std::uint64_t tiles : parse_integer_list("--tiles", opts->tiles, 1, kMaxTiles))
      options.tiles.push_back(static_cast<int>(tiles));
    options.scans = opts->scans;
    options.threads = opts->threads;
    options.seed = opts->seed;
    options.min_seconds = opts->min_time;
    options.phases = opts->phases;
    const std::vector<std::string> filters = split_list("--filters", opts->filters);
    options.filters = parse_filter_list("--filters", opts->filters);
    const std::filesystem::path out(opts->out);
    const std::filesystem::path dir = out.parent_path().empty() ? "." : out.parent_path();
    if (!opts->out.empty()) {
      check_output_file_option("--out", out);
      if (!opts->no_figure)
        for (const char* name : {"bench.dat", "bench.gp", "bench.png", "bench.svg"}) {
          if (out.filename() == name)
            throw CLI::ValidationError("--out",
                                       "'" + opts->out + "' is the name of one of the figure's files (" +
                                           "bench.dat, bench.gp, bench.png, bench.svg), written next to " +
                                           "the JSON; choose another name or pass --no-figure");
          check_output_file_option("--out", dir / name);
        }
    }
    const std::vector<TiledBenchRow> rows = run_tiled_benchmark(options);
    print_table(std::cout, rows);
    if (opts->out.empty()) return;
    // The JSON and the figure's files are replaced together.
    StagedFiles files;
    files.stage(out, rows_json(rows));
    if (!opts->no_figure) {
      const FigureFiles figure = bench_figure(rows, filters);
      const FigureOutcome outcome = render_figures(figure);
      stage_figures(files, dir, figure, outcome);
      if (!outcome.drawn)
        std::cerr << "imfphd: figure not drawn: " << outcome.note << '\n';
      else if (stderr_is_terminal())
        std::cerr << "figure: " << (dir / "bench.png").string() << '\n';
      files.commit();
      // An earlier run's images would stand beside data they were not drawn from.
      if (!outcome.drawn)
        for (const char* name : {"bench.png", "bench.svg"}) {
          std::error_code ec;
          if (std::filesystem::remove(dir / name, ec))
            std::cerr << "imfphd: removed the earlier " << (dir / name).string() << '\n';
          else if (ec)
            std::cerr << "imfphd: warning: cannot remove the earlier " << (dir / name).string() << " ("
                      << ec.message() << ")\n";
        }
      return;
    }
    files.commit();
  });
}

}  // namespace imfphd::cli
