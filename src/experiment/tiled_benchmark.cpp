#include "imfphd/experiment/tiled_benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "imfphd/core/error.hpp"
#include "imfphd/core/parallel_for.hpp"
#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

using Clock = std::chrono::steady_clock;

double milliseconds(Clock::time_point from, Clock::time_point to) {
  return std::chrono::duration<double, std::milli>(to - from).count();
}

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
      // SMC-PHD runs on one thread; the GM filters take 0 as every CPU.
      row.threads = kind == FilterKind::kSmcPhd ? 1
                    : options.threads == 0      ? std::max<std::size_t>(1, hardware_threads())
                                                : usable_threads(options.threads);
      std::vector<double> ms;
      std::vector<double> phase_ms[4];  // predict, update, reduce, extract
      const auto started = Clock::now();
      for (int run = 0; run < kMaxBenchRuns; ++run) {
        if (run > 0 && milliseconds(started, Clock::now()) >= 1000.0 * options.min_seconds) break;
        auto filter = make_filter(kind, s.model);
        for (int k = 1; k <= last; ++k) {
          const MeasurementSet& Z = sim.measurements.at(k);
          Clock::time_point t[5];
          t[0] = Clock::now();
          if (options.phases) {
            filter->predict();
            t[1] = Clock::now();
            filter->update(Z);
            t[2] = Clock::now();
            filter->reduce();
            t[3] = Clock::now();
            filter->extract();
          } else {
            filter->step(Z);
          }
          t[4] = Clock::now();
          if (k < first_timed) continue;
          ms.push_back(milliseconds(t[0], t[4]));
          if (options.phases)
            for (int p = 0; p < 4; ++p) phase_ms[p].push_back(milliseconds(t[p], t[p + 1]));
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
      if (options.phases)
        row.phases = ScanPhaseTimes{quantile(phase_ms[0], 0.5), quantile(phase_ms[1], 0.5),
                                    quantile(phase_ms[2], 0.5), quantile(phase_ms[3], 0.5)};
      rows.push_back(std::move(row));
    }
  }
  return rows;
}

}  // namespace imfphd
