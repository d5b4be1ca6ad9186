// One scan of each filter on the paper scenario: the filter state is taken from the middle of a
// simulated run (scan 50, all four targets alive), and each iteration runs predict, update and
// reduce on scan 51's measurements from a copy of that state.
#include <benchmark/benchmark.h>

#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

void BM_PaperScan(benchmark::State& state, FilterKind kind) {
  const Scenario s = paper_scenario();
  const auto sim = simulate_run(s, 11, 0);
  auto filter = make_filter(kind, s.model);
  for (int k = 1; k <= 50; ++k) filter->step(sim.measurements.at(k));
  const MeasurementSet& Z = sim.measurements.at(51);
  for (auto _ : state) {
    auto copy = filter->clone();
    benchmark::DoNotOptimize(copy->step(Z));
  }
  state.counters["components"] = static_cast<double>(filter->size());
  state.counters["measurements"] = static_cast<double>(Z.cols());
}

BENCHMARK_CAPTURE(BM_PaperScan, gmphd_nominal, FilterKind::kGmPhdNominal)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PaperScan, gmphd_matched, FilterKind::kGmPhdMatched)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PaperScan, imf_gmphd, FilterKind::kImfGmPhd)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PaperScan, mixture_gmphd, FilterKind::kMixtureGmPhd)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace imfphd
