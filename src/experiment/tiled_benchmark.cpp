#include "imfphd/experiment/tiled_benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

// The q-quantile by the nearest-rank rule on sorted values.
double quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

}  // namespace

std::vector<TiledBenchRow> run_tiled_benchmark(const TiledBenchOptions& options) {
  if (options.scans < 1) throw InvalidArgument("run_tiled_benchmark: scans must be >= 1");
  if (options.warmup < 0) throw InvalidArgument("run_tiled_benchmark: warmup must be >= 0");
  if (options.first_scan < 1) throw InvalidArgument("run_tiled_benchmark: first_scan must be >= 1");
  if (!(options.min_seconds >= 0.0) || !std::isfinite(options.min_seconds))
    throw InvalidArgument("run_tiled_benchmark: min_seconds must be finite and >= 0");
  const Scenario base = paper_scenario();
  const int first_timed = options.first_scan + options.warmup;
  const int last = first_timed + options.scans - 1;
  if (last > base.scans)
    throw InvalidArgument("run_tiled_benchmark: first_scan + warmup + scans - 1 = " + std::to_string(last) +
                          " exceeds the scenario's " + std::to_string(base.scans) + " scans");
  std::vector<TiledBenchRow> rows;
  for (int T : options.tiles) {
    if (T < 1) throw InvalidArgument("run_tiled_benchmark: tiles must be >= 1");
    Scenario s = tile_scenario(base, T);
    s.model.execution.threads = options.threads;
    const SimulatedRun sim = simulate_run(s, options.seed, 0);
    for (FilterKind kind : options.filters) {
      TiledBenchRow row;
      row.tiles = T;
      row.filter = std::string(filter_name(kind));
      row.threads = options.threads;
      std::vector<double> ms;
      const auto started = std::chrono::steady_clock::now();
      for (int run = 0; run < kMaxBenchRuns; ++run) {
        if (run > 0 && std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >=
                           options.min_seconds)
          break;
        auto filter = make_filter(kind, s.model);
        for (int k = 1; k <= last; ++k) {
          const MeasurementSet& Z = sim.measurements.at(k);
          const auto t0 = std::chrono::steady_clock::now();
          filter->step(Z);
          const auto t1 = std::chrono::steady_clock::now();
          if (k < first_timed) continue;
          ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
          row.targets = std::max(row.targets, sim.truth.at(k).size());
          row.measurements_per_scan += static_cast<double>(Z.cols());
          row.components += static_cast<double>(filter->size());
        }
      }
      row.timed_scans = ms.size();
      row.measurements_per_scan /= static_cast<double>(ms.size());
      row.components /= static_cast<double>(ms.size());
      row.ms_per_scan_median = quantile(ms, 0.5);
      row.ms_per_scan_p90 = quantile(ms, 0.9);
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

}  // namespace imfphd
