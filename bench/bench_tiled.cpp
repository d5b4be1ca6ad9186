// One IMF-GM-PHD scan of the tiled paper world (T tiles, 4 T targets, J_max = 100 T) from the
// state after scan 45, on 1 or 2 threads: the scaling the issue-5 figures come from.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

struct TiledState {
  std::unique_ptr<PhdFilter> filter;
  MeasurementSet Z;
};

const TiledState& tiled(int tiles, std::size_t threads) {
  static std::map<std::pair<int, std::size_t>, TiledState> cache;
  auto& entry = cache[{tiles, threads}];
  if (!entry.filter) {
    Scenario s = tile_scenario(paper_scenario(), tiles);
    s.model.execution.threads = threads;
    const auto sim = simulate_run(s, 11, 0);
    entry.filter = make_filter(FilterKind::kImfGmPhd, s.model);
    for (int k = 1; k <= 45; ++k) entry.filter->step(sim.measurements.at(k));
    entry.Z = sim.measurements.at(46);
  }
  return entry;
}

void BM_TiledImfScan(benchmark::State& state) {
  const auto& t = tiled(static_cast<int>(state.range(0)), static_cast<std::size_t>(state.range(1)));
  for (auto _ : state) {
    state.PauseTiming();
    auto copy = t.filter->clone();
    state.ResumeTiming();
    benchmark::DoNotOptimize(copy->step(t.Z));
  }
  state.counters["components"] = static_cast<double>(t.filter->size());
  state.counters["measurements"] = static_cast<double>(t.Z.cols());
}
BENCHMARK(BM_TiledImfScan)
    ->ArgsProduct({{1, 25, 100, 400}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace imfphd
