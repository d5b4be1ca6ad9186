// Long run: N scans of the paper scenario through IMF-GM-PHD with flat memory.
//   imfphd_long_run [SCANS=1000000] [SEED=1]
// The truth restarts every K = 100 scans (the paper scenario's length) and measurements are drawn
// scan by scan with the scenario's models, so nothing grows with N: only the filter's state is
// kept. The filter is handed the true noise mixture (no fitting). Prints the peak resident set
// size (getrusage ru_maxrss) at 10k scans, every 100k scans and at the end, and the mean
// cardinality error |N_est - N_true| as a sign that the filter still tracks.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/gaussian/random.hpp"
#include "imfphd/sim/scenario.hpp"
#include "imfphd/sim/simulate.hpp"

namespace {

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;  // KiB on Linux
}

long long parse_count(const char* text, const char* what) {
  char* end = nullptr;
  const long long value = std::strtoll(text, &end, 10);
  if (end == text || *end != '\0' || value < 1) {
    std::fprintf(stderr, "imfphd_long_run: %s must be a positive integer, got '%s'\n", what, text);
    std::exit(2);
  }
  return value;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace imfphd;
  try {
    const long long scans = argc > 1 ? parse_count(argv[1], "SCANS") : 1000000;
    const auto seed = static_cast<std::uint64_t>(argc > 2 ? parse_count(argv[2], "SEED") : 1);
    const Scenario scenario = paper_scenario();
    const Truth truth = generate_truth(scenario);  // one period of K scans, replayed
    const auto filter = make_filter(FilterKind::kImfGmPhd, scenario.model);
    Rng rng(derive_seed(seed, 0));
    Truth one_scan;
    one_scan.scans.resize(1);

    const auto start = std::chrono::steady_clock::now();
    double cardinality_error = 0.0;
    std::size_t max_size = 0;
    const auto report = [&](long long done) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf(
          "scans %lld  peak_rss %ld KiB  elapsed %.1f s  rate %.0f scans/s  components %zu (max %zu)  "
          "mean |N_est - N_true| %.4f\n",
          done, peak_rss_kib(), seconds, static_cast<double>(done) / seconds, filter->size(), max_size,
          cardinality_error / static_cast<double>(done));
      std::fflush(stdout);
    };
    for (long long n = 1; n <= scans; ++n) {
      const int k = static_cast<int>((n - 1) % scenario.scans) + 1;
      one_scan.scans[0] = truth.at(k);
      const MeasurementHistory Z = generate_measurements(scenario, one_scan, rng);
      const auto estimates = filter->step(Z.at(1));
      cardinality_error +=
          std::abs(static_cast<double>(estimates.size()) - static_cast<double>(truth.at(k).size()));
      max_size = std::max(max_size, filter->size());
      if (!std::isfinite(filter->expected_target_count())) {
        std::fprintf(stderr, "imfphd_long_run: expected target count not finite at scan %lld\n", n);
        return 1;
      }
      if (n == 10000 || n % 100000 == 0 || n == scans) report(n);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imfphd_long_run: %s\n", e.what());
    return 1;
  }
}
