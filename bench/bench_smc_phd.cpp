// One SMC-PHD scan on the paper scenario at the default particle counts (rho = 10000 per
// expected target, N_b = 5000 per birth component): the filter state is taken from the middle
// of a simulated run (scan 50, all four targets alive), and each iteration runs predict,
// update (with this scan's births) and resample on scan 51's measurements from a copy of that
// state, as bench_filters.cpp does for the Gaussian-mixture filters.
#include <benchmark/benchmark.h>

#include "imfphd/filters/smc_phd.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

void BM_SmcPhdPaperScan(benchmark::State& state) {
  const Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 11, 0);
  TrackingModel model = s.model;
  model.smc.particles_per_target = static_cast<std::size_t>(state.range(0));
  auto filter = make_filter(FilterKind::kSmcPhd, model);
  for (int k = 1; k <= 50; ++k) filter->step(sim.measurements.at(k));
  const MeasurementSet& Z = sim.measurements.at(51);
  for (auto _ : state) {
    auto copy = filter->clone();
    benchmark::DoNotOptimize(copy->step(Z));
  }
  state.counters["particles"] = static_cast<double>(filter->size());
  state.counters["measurements"] = static_cast<double>(Z.cols());
}

BENCHMARK(BM_SmcPhdPaperScan)->Arg(10000)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imfphd
