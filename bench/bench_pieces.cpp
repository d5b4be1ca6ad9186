// The pieces of one IMF-GM-PHD scan on the paper world tiled 25 times (about 2,500 components and
// 350 measurements), so a regression shows which piece it comes from: the Kalman update terms
// of one component and model, the indexed and brute-force gates, the bucketed and brute-force
// merges of the updated mixture, and the weight sort under them.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/reduction/weight_rank.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

struct PiecesState {
  GmModel<4, 2> model;
  MeasurementColumns<2> Z;
  std::vector<GmComponent<4>> predicted;  // the intensity before the update
  std::vector<GmComponent<4>> updated;    // after the update, before reduction
  std::vector<UpdateTerms<4, 2>> terms;
};

const PiecesState& pieces() {
  static const PiecesState state = [] {
    PiecesState p;
    const Scenario s = tile_scenario(paper_scenario(), 25);
    const auto sim = simulate_run(s, 11, 0);
    p.model = GmModel<4, 2>::from(s.model);
    GmPhdEngine<4, 2> engine(p.model, GmUpdateRule::kImf);
    auto columns = [](const MeasurementSet& Z) {
      MeasurementColumns<2> out(2, Z.cols());
      if (Z.cols() > 0) out = Z;
      return out;
    };
    for (int k = 1; k <= 50; ++k) {
      engine.predict();
      engine.update(columns(sim.measurements.at(k)));
      engine.reduce();
    }
    p.Z = columns(sim.measurements.at(51));
    engine.predict();
    p.predicted = engine.components();
    engine.update(p.Z);
    p.updated = engine.components();
    prune(p.updated, p.model.reduction.prune_threshold);
    for (const auto& c : p.predicted)
      for (const auto& n : p.model.noise)
        p.terms.push_back(kalman_update_terms<4, 2>(c.m, c.P, p.model.H, n.mu, n.R));
    return p;
  }();
  return state;
}

void BM_KalmanUpdateTerms(benchmark::State& state) {
  const auto& p = pieces();
  const auto& c = p.predicted.front();
  const auto& n = p.model.noise.back();
  for (auto _ : state) benchmark::DoNotOptimize(kalman_update_terms<4, 2>(c.m, c.P, p.model.H, n.mu, n.R));
}
BENCHMARK(BM_KalmanUpdateTerms);

// The same terms through the position-sensor path the filters take for this H (measurement_axes).
void BM_KalmanUpdateTermsOnAxes(benchmark::State& state) {
  const auto& p = pieces();
  const auto& c = p.predicted.front();
  const auto& n = p.model.noise.back();
  const MeasurementAxes<2> axes = *measurement_axes<2, 4>(p.model.H);
  for (auto _ : state) {
    UpdateTerms<4, 2> t;
    kalman_innovation_terms<4, 2>(t, c.m, c.P, axes, n.mu, n.R);
    kalman_gain_terms<4, 2>(t, c.P, axes, n.R);
    benchmark::DoNotOptimize(t);
  }
}
BENCHMARK(BM_KalmanUpdateTermsOnAxes);

void BM_ScorePair(benchmark::State& state) {
  const auto& p = pieces();
  const MeasurementVector<2> z = p.Z.col(0);
  GatedPairs out;
  out.models = p.model.noise.size();
  for (auto _ : state) {
    out.z.clear();
    out.log_q.clear();
    score_pair<4, 2>(p.terms, 0, out.models, z, std::numeric_limits<double>::infinity(), 0, out);
    benchmark::DoNotOptimize(out.log_q.data());
  }
}
BENCHMARK(BM_ScorePair);

void BM_GateIndexed(benchmark::State& state) {
  const auto& p = pieces();
  for (auto _ : state)
    benchmark::DoNotOptimize(gate_indexed<4, 2>(p.terms, p.model.noise.size(), p.Z, p.model.gate_threshold));
  state.counters["components"] = static_cast<double>(p.predicted.size());
  state.counters["measurements"] = static_cast<double>(p.Z.cols());
}
BENCHMARK(BM_GateIndexed)->Unit(benchmark::kMicrosecond);

void BM_GateBruteForce(benchmark::State& state) {
  const auto& p = pieces();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        gate_brute_force<4, 2>(p.terms, p.model.noise.size(), p.Z, p.model.gate_threshold));
}
BENCHMARK(BM_GateBruteForce)->Unit(benchmark::kMicrosecond);

// A scan of paper size (13 measurements, under kIndexMeasurementsFrom) against the predicted
// mixture: gate_indexed box-tests each pair there (gate_scanned, argument 0); argument 1 is the
// brute force, which computes every pair's per-model distances.
void BM_GateSmallScan(benchmark::State& state) {
  const auto& p = pieces();
  const MeasurementColumns<2> Z = p.Z.leftCols(13);
  const bool brute_force = state.range(0) == 1;
  for (auto _ : state)
    if (brute_force)
      benchmark::DoNotOptimize(
          gate_brute_force<4, 2>(p.terms, p.model.noise.size(), Z, p.model.gate_threshold));
    else
      benchmark::DoNotOptimize(gate_indexed<4, 2>(p.terms, p.model.noise.size(), Z, p.model.gate_threshold));
}
BENCHMARK(BM_GateSmallScan)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The argument is the thread count: 1 runs the head loop, 2 the three-pass merge (forced here:
// at this size the reducer would keep the head loop).
void BM_MergeBucketed(benchmark::State& state) {
  const auto& p = pieces();
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state)
    benchmark::DoNotOptimize(merge_bucketed(p.updated, p.model.reduction.merge_threshold,
                                            p.model.merge_axes[0], p.model.merge_axes[1], threads, 0));
  state.counters["components"] = static_cast<double>(p.updated.size());
}
BENCHMARK(BM_MergeBucketed)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_MergeBruteForce(benchmark::State& state) {
  const auto& p = pieces();
  for (auto _ : state)
    benchmark::DoNotOptimize(merge_brute_force(p.updated, p.model.reduction.merge_threshold));
}
BENCHMARK(BM_MergeBruteForce)->Unit(benchmark::kMillisecond);

// The weight order of `n` weights drawn like the updated mixture's: below its size its first n;
// above, its weights again and again, each scaled by a random factor within 1 %, so that the
// many-run and two-level paths (kTwoLevelSortFrom) see weights spread as the filter spreads them
// and not copies of a few thousand.
void BM_SortByWeight(benchmark::State& state) {
  const auto& p = pieces();
  const auto n = static_cast<std::size_t>(state.range(0));
  std::vector<double> weights(n);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> scale(0.99, 1.01);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = p.updated[i % p.updated.size()].w;
    weights[i] = i < p.updated.size() ? w : w * scale(rng);
  }
  std::vector<WeightRank> ranks(n), scratch;
  std::vector<std::uint32_t> ends;
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) ranks[i] = {weights[i], static_cast<std::uint32_t>(i)};
    sort_by_weight(ranks, scratch, ends);
    benchmark::DoNotOptimize(ranks.data());
  }
  state.counters["ranks"] = static_cast<double>(n);
}
BENCHMARK(BM_SortByWeight)
    ->Arg(128)
    ->Arg(2047)
    ->Arg(2048)
    ->Arg(5000)
    ->Arg(100000)
    ->Arg(627000)  // the 2,500-tile world's updated mixture
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace imfphd
