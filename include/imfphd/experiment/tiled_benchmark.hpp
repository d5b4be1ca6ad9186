#pragma once
// The tiled paper world benchmark behind `imfphd bench` (issue 5): T copies of the paper world
// side by side (tile_scenario), each filter run over one simulated run, with the time of
// filter.step(Z) (predict, update, reduce, extract; not the simulation) measured per scan, and
// optionally the time of each of those steps.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "imfphd/filters/filter_kind.hpp"

namespace imfphd {

struct TiledBenchOptions {
  std::vector<int> tiles = {1, 10, 100, 1000, 2500};
  int scans = 30;  // timed scans
  int warmup = 5;  // untimed scans just before the timed ones
  // The first scan counted as warm-up-or-timed is this one; earlier scans run untimed so the
  // filter holds every target (all four paper targets are alive on scans 40 to 70; from scan 71
  // on, timed when warmup + scans exceeds 30, one has died and three are).
  int first_scan = 41;
  std::vector<FilterKind> filters = {FilterKind::kImfGmPhd};
  std::size_t threads = 1;  // ExecutionParameters::threads of every filter
  std::uint64_t seed = 1;   // simulation master seed (run 0)
  // A (tiles, filter) whose run takes less than this is run again, each time with a new filter over
  // the same measurements, until its runs add up to this long (at most kMaxBenchRuns runs); the
  // median and 90th percentile are over the timed scans of all of them. A small world's 30 timed
  // scans last about a millisecond and a half, so one run's median was whatever this machine did
  // in that moment: 43 to 58 us for the same paper scan from one run to the next.
  double min_seconds = 0.25;
  // Also time predict, update, reduce and extract one by one (five clock reads a scan instead of
  // two), so a slow scan shows which step it was slow in.
  bool phases = false;
};

// Median milliseconds per scan of each step of a scan (TiledBenchOptions::phases). Medians of
// the steps need not add up to the median of the whole.
struct ScanPhaseTimes {
  double predict = 0.0;
  double update = 0.0;
  double reduce = 0.0;
  double extract = 0.0;
};

inline constexpr int kMaxBenchRuns = 1000;

// One row per (tiles, filter), with the keys of the JSON `imfphd bench` writes.
struct TiledBenchRow {
  int tiles = 0;
  std::size_t targets = 0;             // most targets alive on a timed scan
  double measurements_per_scan = 0.0;  // mean over the timed scans
  double components = 0.0;             // mean components held after reduction on the timed scans
  std::string filter;
  // The threads the filter used: TiledBenchOptions::threads, at most usable_threads (1 for
  // smc-phd, which runs on one).
  std::size_t threads = 1;
  // Nearest-rank quantiles of the timed scans' times (the median of an even count is the lower
  // of the two middle times).
  double ms_per_scan_median = 0.0;
  double ms_per_scan_p90 = 0.0;
  std::size_t timed_scans = 0;           // over all runs (not written to the JSON)
  std::optional<ScanPhaseTimes> phases;  // with TiledBenchOptions::phases
};

// The filters assume the true (oracle) noise mixture. Throws InvalidArgument on bad options
// (tiles < 1, scans < 1, warmup < 0, min_seconds < 0 or not finite, or more scans than the
// scenario has).
std::vector<TiledBenchRow> run_tiled_benchmark(const TiledBenchOptions& options);

}  // namespace imfphd
