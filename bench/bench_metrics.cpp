#include <benchmark/benchmark.h>

#include <random>

#include "imfphd/metrics/gospa.hpp"
#include "imfphd/metrics/ospa.hpp"

namespace {

// Points uniform over the paper's 200 x 200 region.
imfphd::Matrix random_points(std::mt19937& rng, int count) {
  std::uniform_real_distribution<double> u(0.0, 200.0);
  imfphd::Matrix P(2, count);
  for (int j = 0; j < count; ++j) P.col(j) << u(rng), u(rng);
  return P;
}

void BM_Ospa(benchmark::State& state) {
  std::mt19937 rng(42);
  const int n = static_cast<int>(state.range(0));
  const imfphd::Matrix X = random_points(rng, n);
  const imfphd::Matrix Y = random_points(rng, n);
  for (auto _ : state) benchmark::DoNotOptimize(imfphd::ospa(X, Y, 20.0, 1.0));
}
BENCHMARK(BM_Ospa)->Arg(10)->Arg(100);

void BM_Gospa(benchmark::State& state) {
  std::mt19937 rng(43);
  const int n = static_cast<int>(state.range(0));
  const imfphd::Matrix X = random_points(rng, n);
  const imfphd::Matrix Y = random_points(rng, n);
  for (auto _ : state) benchmark::DoNotOptimize(imfphd::gospa(X, Y, 20.0, 1.0));
}
BENCHMARK(BM_Gospa)->Arg(10)->Arg(100);

}  // namespace
