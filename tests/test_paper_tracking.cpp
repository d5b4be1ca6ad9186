#include <gtest/gtest.h>

#include <cmath>

#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/metrics/run_metrics.hpp"
#include "imfphd/noise/filter_noise.hpp"
#include "imfphd/sim/simulate.hpp"

namespace imfphd {
namespace {

struct Score {
  double ospa = 0.0;
  double cardinality_error = 0.0;  // mean over scans of |estimated - true|
};

Score score(FilterKind kind, int runs, const TrackingModel& model = paper_scenario().model) {
  const Scenario s = paper_scenario();
  Score out;
  for (int r = 0; r < runs; ++r) {
    const auto sim = simulate_run(s, 2024, static_cast<std::uint64_t>(r));
    const auto filter = make_filter(kind, model);
    const auto metrics = evaluate_run(sim.truth, run_filter(*filter, sim.measurements));
    out.ospa += metrics.mean.ospa / runs;
    double card = 0.0;
    for (const auto& scan : metrics.scans) card += std::abs(scan.estimated_cardinality - scan.true_cardinality);
    out.cardinality_error += card / static_cast<double>(metrics.scans.size()) / runs;
  }
  return out;
}

// An empty estimate scores c = 20 on every scan with a live target (all 100 here). A filter that
// follows the targets scores far lower: an independent implementation of section 2 gives about
// 7.1 for gmphd-matched; we require < 10 (half of the empty estimate's score, with a margin for
// 10-run sampling noise) and a mean absolute cardinality error below 1 target per scan out of
// 2-4 live targets (measured: about 0.75; the matched R, variance 30, lets clutter in the gates
// start short-lived false tracks, and births and deaths are confirmed a few scans late).
TEST(PaperTracking, MatchedGmPhdFollowsTheTargets) {
  const Score s = score(FilterKind::kGmPhdMatched, 10);
  EXPECT_LT(s.ospa, 10.0);
  EXPECT_GT(s.ospa, 4.0) << "better than the exact mixture filter would mean a scoring bug";
  EXPECT_LT(s.cardinality_error, 1.0);
}

// The nominal filter (R = 0.01 I) rejects the 30 % outlier measurements, so it loses tracks
// often: worse than matched (about 11.1 against 7.1 in an independent implementation).
TEST(PaperTracking, NominalGmPhdIsWorseThanMatched) {
  const Score nominal = score(FilterKind::kGmPhdNominal, 10);
  const Score matched = score(FilterKind::kGmPhdMatched, 10);
  EXPECT_GT(nominal.ospa, matched.ospa + 1.0);
  EXPECT_LT(nominal.ospa, 16.0);
}

// The paper's claim, on 20 runs with the mixture fitted as the paper scenario says (EM on
// 10,000 noise samples). Measured over 200 runs: imf-gmphd 5.14, gmphd-matched 7.26,
// gmphd-nominal 11.71. IMF keeps the outlier detections (unlike nominal) without blurring the
// inlier ones (unlike matched), so we expect it at least 1.0 below matched and 4.0 below nominal;
// the 20-run means have a standard error of about 0.2, so these margins are 5 sigma or more.
TEST(PaperTracking, ImfGmPhdBeatsBothGmPhdBaselines) {
  TrackingModel fitted = paper_scenario().model;
  fitted.measurement.noise = filter_noise_mixture(paper_scenario());
  const double imf = score(FilterKind::kImfGmPhd, 20, fitted).ospa;
  const double matched = score(FilterKind::kGmPhdMatched, 20, fitted).ospa;
  const double nominal = score(FilterKind::kGmPhdNominal, 20, fitted).ospa;
  EXPECT_LT(imf, matched - 1.0);
  EXPECT_LT(imf, nominal - 4.0);
  EXPECT_GT(imf, 3.0) << "far below the exact mixture filter's ~4.9 would mean a scoring bug";
}

}  // namespace
}  // namespace imfphd
