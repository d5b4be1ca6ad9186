#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "imfphd/core/error.hpp"
#include "imfphd/metrics/gospa.hpp"
#include "imfphd/metrics/ospa.hpp"
#include "imfphd/metrics/run_metrics.hpp"

namespace imfphd {
namespace {

// State [px, vx, py, vy]; the velocities differ wildly so a metric that read them would fail.
Vector state(double px, double py, double velocity) {
  Vector x(4);
  x << px, velocity, py, velocity;
  return x;
}

TargetEstimate estimate(double px, double py) {
  return TargetEstimate{state(px, py, -999.0), 7, 0.9};
}

// Scan 1: one truth, one estimate 5 away.        OSPA 5;  GOSPA 5.
// Scan 2: two truths, one estimate 10 from one.  OSPA (10 + 20) / 2 = 15;  GOSPA 10 + 20/2 = 20.
// Scan 3: no truth, one estimate.                OSPA 20; GOSPA 20/2 = 10.
void make_three_scan_case(Truth& truth, EstimateHistory& est) {
  truth.scans = {{TargetState{1, state(0, 0, 1.0)}},
                 {TargetState{1, state(0, 0, 1.0)}, TargetState{2, state(100, 100, 1.0)}},
                 {}};
  est.scans = {{estimate(3, 4)}, {estimate(6, 8)}, {estimate(50, 50)}};
}

TEST(RunMetrics, HandMadeThreeScanCaseHasKnownValues) {
  Truth truth;
  EstimateHistory est;
  make_three_scan_case(truth, est);
  const RunMetrics run = evaluate_run(truth, est);  // c = 20, p = 1, positions {0, 2}
  ASSERT_EQ(run.scans.size(), 3u);

  const ScanMetrics& s1 = run.scans[0];
  EXPECT_EQ(s1.k, 1);
  EXPECT_DOUBLE_EQ(s1.ospa, 5.0);
  EXPECT_DOUBLE_EQ(s1.ospa_localisation, 5.0);
  EXPECT_DOUBLE_EQ(s1.ospa_cardinality, 0.0);
  EXPECT_DOUBLE_EQ(s1.gospa, 5.0);
  EXPECT_DOUBLE_EQ(s1.gospa_localisation, 5.0);
  EXPECT_DOUBLE_EQ(s1.gospa_missed, 0.0);
  EXPECT_DOUBLE_EQ(s1.gospa_false, 0.0);
  EXPECT_EQ(s1.true_cardinality, 1.0);
  EXPECT_EQ(s1.estimated_cardinality, 1.0);

  const ScanMetrics& s2 = run.scans[1];
  EXPECT_EQ(s2.k, 2);
  EXPECT_DOUBLE_EQ(s2.ospa, 15.0);
  EXPECT_DOUBLE_EQ(s2.ospa_localisation, 5.0);
  EXPECT_DOUBLE_EQ(s2.ospa_cardinality, 10.0);
  EXPECT_DOUBLE_EQ(s2.gospa, 20.0);
  EXPECT_DOUBLE_EQ(s2.gospa_localisation, 10.0);
  EXPECT_DOUBLE_EQ(s2.gospa_missed, 10.0);
  EXPECT_DOUBLE_EQ(s2.gospa_false, 0.0);
  EXPECT_EQ(s2.true_cardinality, 2.0);
  EXPECT_EQ(s2.estimated_cardinality, 1.0);

  const ScanMetrics& s3 = run.scans[2];
  EXPECT_EQ(s3.k, 3);
  EXPECT_DOUBLE_EQ(s3.ospa, 20.0);
  EXPECT_DOUBLE_EQ(s3.ospa_localisation, 0.0);
  EXPECT_DOUBLE_EQ(s3.ospa_cardinality, 20.0);
  EXPECT_DOUBLE_EQ(s3.gospa, 10.0);
  EXPECT_DOUBLE_EQ(s3.gospa_localisation, 0.0);
  EXPECT_DOUBLE_EQ(s3.gospa_missed, 0.0);
  EXPECT_DOUBLE_EQ(s3.gospa_false, 10.0);
  EXPECT_EQ(s3.true_cardinality, 0.0);
  EXPECT_EQ(s3.estimated_cardinality, 1.0);

  EXPECT_EQ(run.mean.k, 0);
  EXPECT_DOUBLE_EQ(run.mean.ospa, 40.0 / 3.0);
  EXPECT_DOUBLE_EQ(run.mean.ospa_localisation, 10.0 / 3.0);
  EXPECT_DOUBLE_EQ(run.mean.ospa_cardinality, 10.0);
  EXPECT_DOUBLE_EQ(run.mean.gospa, 35.0 / 3.0);
  EXPECT_DOUBLE_EQ(run.mean.gospa_localisation, 5.0);
  EXPECT_DOUBLE_EQ(run.mean.gospa_missed, 10.0 / 3.0);
  EXPECT_DOUBLE_EQ(run.mean.gospa_false, 10.0 / 3.0);
  EXPECT_DOUBLE_EQ(run.mean.true_cardinality, 1.0);
  EXPECT_DOUBLE_EQ(run.mean.estimated_cardinality, 1.0);
}

TEST(RunMetrics, OrderTwoAndOtherPositionIndices) {
  Truth truth;
  EstimateHistory est;
  make_three_scan_case(truth, est);
  MetricParameters params;
  params.p = 2.0;
  params.position_indices = {0};  // px only: scan 1 is then 3 apart, scan 2 is 6 apart
  const RunMetrics run = evaluate_run(truth, est, params);
  EXPECT_DOUBLE_EQ(run.scans[0].ospa, 3.0);
  EXPECT_DOUBLE_EQ(run.scans[0].gospa_localisation, 9.0);  // p-th power units
  EXPECT_DOUBLE_EQ(run.scans[1].ospa, std::sqrt((36.0 + 400.0) / 2.0));
  EXPECT_DOUBLE_EQ(run.scans[1].gospa, std::sqrt(36.0 + 200.0));
  EXPECT_DOUBLE_EQ(run.scans[2].gospa_false, 200.0);
}

TEST(RunMetrics, EvaluateScanMatchesOspaAndGospa) {
  Matrix X(2, 2), Y(2, 3);
  X << 0, 10, 0, 0;
  Y << 1, 12, 40, 0, 0, 40;
  MetricParameters params;
  params.c = 15.0;
  params.p = 2.0;
  const ScanMetrics s = evaluate_scan(X, Y, params);
  const OspaResult o = ospa(X, Y, 15.0, 2.0);
  const GospaResult g = gospa(X, Y, 15.0, 2.0);
  EXPECT_EQ(s.ospa, o.distance);
  EXPECT_EQ(s.ospa_cardinality, o.cardinality);
  EXPECT_EQ(s.gospa, g.distance);
  EXPECT_EQ(s.gospa_false, g.false_targets);
  EXPECT_EQ(s.true_cardinality, 2.0);
  EXPECT_EQ(s.estimated_cardinality, 3.0);
}

// evaluate_scan shares one pairing between the two metrics: every part equals the separate
// calls', bit for bit, over sizes (empty sides included), orders (the log domain at high p) and
// scans where the GOSPA pairing is refined beside a pair at d >= c.
TEST(RunMetrics, EvaluateScanSharesThePairingWithoutChangingABit) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> size(0, 7);
  std::uniform_real_distribution<double> at(0.0, 100.0);
  const auto points = [&](int count) {
    Matrix P(2, count);
    for (int j = 0; j < count; ++j) P.col(j) << at(rng), at(rng);
    return P;
  };
  for (int t = 0; t < 3000; ++t) {
    const Matrix X = points(size(rng)), Y = points(size(rng));
    MetricParameters params;
    params.c = t % 3 == 0 ? 5.0 : 20.0;
    params.p = t % 4 == 0 ? 200.0 : (t % 4 == 1 ? 20.0 : 1.0 + t % 3);
    const ScanMetrics s = evaluate_scan(X, Y, params);
    const OspaResult o = ospa(X, Y, params.c, params.p);
    const GospaResult g = gospa(X, Y, params.c, params.p);
    ASSERT_EQ(s.ospa, o.distance) << t;
    ASSERT_EQ(s.ospa_localisation, o.localisation) << t;
    ASSERT_EQ(s.ospa_cardinality, o.cardinality) << t;
    ASSERT_EQ(s.gospa, g.distance) << t;
    ASSERT_EQ(s.gospa_localisation, g.localisation) << t;
    ASSERT_EQ(s.gospa_missed, g.missed) << t;
    ASSERT_EQ(s.gospa_false, g.false_targets) << t;
  }
}

TEST(RunMetrics, EmptyRunHasZeroMean) {
  const RunMetrics run = evaluate_run(Truth{}, EstimateHistory{});
  EXPECT_TRUE(run.scans.empty());
  EXPECT_EQ(run.mean.ospa, 0.0);
  EXPECT_EQ(run.mean.gospa, 0.0);
}

TEST(RunMetrics, RejectsMismatchedScanCountsAndBadParameters) {
  Truth truth;
  EstimateHistory est;
  make_three_scan_case(truth, est);
  EstimateHistory shorter = est;
  shorter.scans.pop_back();
  EXPECT_THROW(evaluate_run(truth, shorter), InvalidArgument);

  MetricParameters out_of_range;
  out_of_range.position_indices = {0, 4};
  EXPECT_THROW(evaluate_run(truth, est, out_of_range), InvalidArgument);
  MetricParameters none;
  none.position_indices = {};
  EXPECT_THROW(evaluate_run(truth, est, none), InvalidArgument);
  MetricParameters bad_c;
  bad_c.c = 0.0;
  EXPECT_THROW(evaluate_run(Truth{}, EstimateHistory{}, bad_c), InvalidArgument);
  // c^p beyond double: refused up front, naming both, before any scan is scored.
  MetricParameters huge_p;
  huge_p.p = 300.0;
  try {
    validate(huge_p);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("c = 20"), std::string::npos) << message;
    EXPECT_NE(message.find("p = 300"), std::string::npos) << message;
  }
  EXPECT_THROW(evaluate_run(Truth{}, EstimateHistory{}, huge_p), InvalidArgument);
  huge_p.p = 236.0;
  EXPECT_NO_THROW(validate(huge_p));
  // c^p below the normal doubles would print GOSPA parts of 0: refused too, naming both.
  MetricParameters tiny_c;
  tiny_c.c = 1e-200;
  tiny_c.p = 2.0;
  try {
    validate(tiny_c);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("c = 1e-200"), std::string::npos) << message;
    EXPECT_NE(message.find("smallest normal"), std::string::npos) << message;
  }
  tiny_c.p = 1.0;
  EXPECT_NO_THROW(validate(tiny_c));
}

}  // namespace
}  // namespace imfphd
