#include <benchmark/benchmark.h>

#include "imfphd/noise/mixture_fit.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

// 10,000 draws of the paper's noise, 0.7 N(0, 0.01 I2) + 0.3 N(0, 100 I2).
const Matrix& paper_noise_samples() {
  static const Matrix samples = [] {
    const GaussianMixture noise{{{0.7, Vector::Zero(2), 0.01 * Matrix::Identity(2, 2)},
                                 {0.3, Vector::Zero(2), 100.0 * Matrix::Identity(2, 2)}}};
    Rng rng(11);
    return MixtureSampler(noise).samples(rng, 10000);
  }();
  return samples;
}

void BM_FitMixtureTwoComponents(benchmark::State& state) {
  MixtureFitOptions options;
  options.components = 2;
  for (auto _ : state) benchmark::DoNotOptimize(fit_mixture(paper_noise_samples(), options));
}
BENCHMARK(BM_FitMixtureTwoComponents)->Unit(benchmark::kMillisecond);

void BM_FitMixtureBicUpToFour(benchmark::State& state) {
  MixtureFitOptions options;  // L by BIC over 1..4, 5 restarts each
  for (auto _ : state) benchmark::DoNotOptimize(fit_mixture(paper_noise_samples(), options));
}
BENCHMARK(BM_FitMixtureBicUpToFour)->Unit(benchmark::kMillisecond);

void BM_FitMixtureZeroMeanBicUpToFour(benchmark::State& state) {
  MixtureFitOptions options;
  options.zero_mean = true;
  for (auto _ : state) benchmark::DoNotOptimize(fit_mixture(paper_noise_samples(), options));
}
BENCHMARK(BM_FitMixtureZeroMeanBicUpToFour)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imfphd
