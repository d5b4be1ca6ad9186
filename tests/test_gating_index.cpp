// The grid-indexed gate returns exactly the brute-force gate's pairs (same order, same scores),
// for any thread count, in one and two measurement dimensions.
#include <gtest/gtest.h>

#include <cmath>

#include "imfphd/filters/gating.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {
namespace {

template <int NX, int NZ>
std::vector<UpdateTerms<NX, NZ>> random_terms(Rng& rng, std::size_t J, std::size_t L, int nx, int nz,
                                              double extent) {
  std::vector<UpdateTerms<NX, NZ>> terms;
  MeasurementMatrix<NZ, NX> H = MeasurementMatrix<NZ, NX>::Zero(nz, nx);
  for (int k = 0; k < nz; ++k) H(k, 2 * k) = 1.0;
  for (std::size_t j = 0; j < J; ++j) {
    StateVector<NX> m(nx);
    for (int i = 0; i < nx; ++i) m[i] = extent * uniform01(rng);
    StateCovariance<NX> A(nx, nx);
    for (int r = 0; r < nx; ++r)
      for (int c = 0; c < nx; ++c) A(r, c) = standard_normal(rng);
    const double scale = std::pow(10.0, 3.0 * uniform01(rng) - 1.0);
    const StateCovariance<NX> P = scale * (A * A.transpose() + StateCovariance<NX>::Identity(nx, nx));
    for (std::size_t u = 0; u < L; ++u) {
      const MeasurementVector<NZ> mu = MeasurementVector<NZ>::Constant(nz, u == 0 ? 0.0 : 3.0);
      const MeasurementCovariance<NZ> R =
          (u == 0 ? 0.01 : 100.0) * MeasurementCovariance<NZ>::Identity(nz, nz);
      terms.push_back(kalman_update_terms<NX, NZ>(m, P, H, mu, R));
    }
  }
  return terms;
}

template <int NZ>
MeasurementColumns<NZ> random_measurements(Rng& rng, std::size_t M, int nz, double extent) {
  MeasurementColumns<NZ> Z(nz, static_cast<Eigen::Index>(M));
  for (Eigen::Index i = 0; i < Z.cols(); ++i)
    for (int k = 0; k < nz; ++k) Z(k, i) = extent * uniform01(rng);
  return Z;
}

void expect_equal(const GatedPairs& a, const GatedPairs& b) {
  ASSERT_EQ(a.models, b.models);
  ASSERT_EQ(a.offsets, b.offsets);
  ASSERT_EQ(a.z, b.z);
  ASSERT_EQ(a.log_q.size(), b.log_q.size());
  for (std::size_t i = 0; i < a.log_q.size(); ++i)  // equal, or NaN on both (a NaN model's score)
    ASSERT_TRUE(a.log_q[i] == b.log_q[i] || (std::isnan(a.log_q[i]) && std::isnan(b.log_q[i]))) << i;
}

TEST(GatingIndex, IndexedGateEqualsBruteForceInTwoDimensions) {
  Rng rng(5);
  const double gamma = chi2_inverse_cdf(0.999, 2);
  for (std::size_t L : {std::size_t{1}, std::size_t{2}}) {
    const auto terms = random_terms<4, 2>(rng, 300, L, 4, 2, 500.0);
    const auto Z = random_measurements<2>(rng, 400, 2, 500.0);
    const GatedPairs oracle = gate_brute_force<4, 2>(terms, L, Z, gamma);
    ASSERT_GT(oracle.pair_count(), 100u);              // many pairs pass...
    ASSERT_LT(oracle.pair_count(), 300u * 400u / 4u);  // ...and many are gated out
    expect_equal(oracle, gate_indexed<4, 2>(terms, L, Z, gamma, 1));
    expect_equal(oracle, gate_indexed<4, 2>(terms, L, Z, gamma, 2));
    expect_equal(oracle, gate_indexed<4, 2>(terms, L, Z, gamma, 3));
  }
}

TEST(GatingIndex, IndexedGateEqualsBruteForceInOneAndThreeDimensions) {
  Rng rng(9);
  for (int nz : {1, 3}) {
    const double gamma = chi2_inverse_cdf(0.99, nz);
    const auto terms = random_terms<Eigen::Dynamic, Eigen::Dynamic>(rng, 200, 2, 2 * nz, nz, 300.0);
    const auto Z = random_measurements<Eigen::Dynamic>(rng, 150, nz, 300.0);
    const GatedPairs oracle = gate_brute_force<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma);
    ASSERT_GT(oracle.pair_count(), 10u);
    expect_equal(oracle, gate_indexed<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma, 1));
    expect_equal(oracle, gate_indexed<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma, 2));
  }
}

// Pairs that name their measurement's slot (what the filters use) are the brute force's once
// each slot is mapped back through the grid, and the slot columns hold the scan's columns, in
// one, two and three dimensions and on 1 to 3 threads. Below kIndexMeasurementsFrom no grid is
// built and the pairs name the measurement itself.
TEST(GatingIndex, PairsNamingSlotsMapBackToTheBruteForcePairs) {
  Rng rng(21);
  for (int nz : {1, 2, 3}) {
    const double gamma = chi2_inverse_cdf(0.999, nz);
    const auto terms = random_terms<Eigen::Dynamic, Eigen::Dynamic>(rng, 250, 2, 2 * nz, nz, 300.0);
    const auto Z = random_measurements<Eigen::Dynamic>(rng, 300, nz, 300.0);
    const GatedPairs oracle = gate_brute_force<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma);
    ASSERT_GT(oracle.pair_count(), 10u);
    for (std::size_t threads : {std::size_t{1}, std::size_t{2}, std::size_t{3}}) {
      GatedPairs by_slot;
      GatingWorkspace ws;
      gate_indexed<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma, threads, by_slot, ws,
                                                   PairIndex::kSlot);
      ASSERT_TRUE(by_slot.in_slots);
      const auto& items = ws.grid.items();
      ASSERT_EQ(ws.slot_z.size(), Z.size());
      for (std::size_t s = 0; s < items.size(); ++s)
        for (int k = 0; k < nz; ++k)
          ASSERT_EQ(ws.slot_z[s * static_cast<std::size_t>(nz) + static_cast<std::size_t>(k)],
                    Z(k, static_cast<Eigen::Index>(items[s])));
      GatedPairs mapped = by_slot;
      for (auto& z : mapped.z) z = items[z];
      ASSERT_NE(mapped.z, by_slot.z);  // the slots are not the indices
      expect_equal(oracle, mapped);
    }
  }
  Rng rng2(22);
  const auto terms = random_terms<4, 2>(rng2, 50, 2, 4, 2, 100.0);
  const auto Z = random_measurements<2>(rng2, kIndexMeasurementsFrom - 1, 2, 100.0);
  GatedPairs small;
  GatingWorkspace ws;
  gate_indexed<4, 2>(terms, 2, Z, chi2_inverse_cdf(0.999, 2), 1, small, ws, PairIndex::kSlot);
  EXPECT_FALSE(small.in_slots);
  expect_equal(gate_brute_force<4, 2>(terms, 2, Z, chi2_inverse_cdf(0.999, 2)), small);
}

// Under kIndexMeasurementsFrom measurements no grid is built: every component box-tests every
// measurement. The same pairs as the brute force, in one, two and three dimensions, with a
// component whose models are all invalid and one with a NaN predicted measurement.
TEST(GatingIndex, SmallScanBoxTestEqualsBruteForce) {
  Rng rng(13);
  for (int nz : {1, 2, 3}) {
    const double gamma = chi2_inverse_cdf(0.999, nz);
    auto terms = random_terms<Eigen::Dynamic, Eigen::Dynamic>(rng, 120, 2, 2 * nz, nz, 300.0);
    terms[0].valid = terms[1].valid = false;  // component 0: no valid model
    terms[2].eta[0] = std::numeric_limits<double>::quiet_NaN();
    terms[4].S_diag[0] = std::numeric_limits<double>::quiet_NaN();  // an unbounded box
    for (std::size_t M : {std::size_t{1}, std::size_t{13}, kIndexMeasurementsFrom - 1}) {
      const auto Z = random_measurements<Eigen::Dynamic>(rng, M, nz, 300.0);
      const GatedPairs oracle = gate_brute_force<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma);
      if (M > 1) {
        ASSERT_GT(oracle.pair_count(), 0u);
        ASSERT_LT(oracle.pair_count(), 120u * M / 2u);  // the boxes rule out pairs
      }
      expect_equal(oracle, gate_indexed<Eigen::Dynamic, Eigen::Dynamic>(terms, 2, Z, gamma, 1));
    }
  }
  Rng rng2(14);
  const auto terms = random_terms<4, 2>(rng2, 200, 2, 4, 2, 100.0);
  const auto Z = random_measurements<2>(rng2, 14, 2, 100.0);
  expect_equal(gate_brute_force<4, 2>(terms, 2, Z, chi2_inverse_cdf(0.999, 2)),
               gate_indexed<4, 2>(terms, 2, Z, chi2_inverse_cdf(0.999, 2), 1));
}

TEST(GatingIndex, EmptyScanAndNoGateFallBackCorrectly) {
  Rng rng(2);
  const auto terms = random_terms<4, 2>(rng, 20, 2, 4, 2, 100.0);
  const MeasurementColumns<2> none(2, 0);
  const GatedPairs empty = gate_indexed<4, 2>(terms, 2, none, 9.0, 2);
  EXPECT_EQ(empty.pair_count(), 0u);
  EXPECT_EQ(empty.offsets.size(), 21u);
  const auto Z = random_measurements<2>(rng, 30, 2, 100.0);
  const double inf = std::numeric_limits<double>::infinity();
  const GatedPairs all = gate_indexed<4, 2>(terms, 2, Z, inf, 2);
  EXPECT_EQ(all.pair_count(), 20u * 30u);
}

TEST(GridIndex, VisitFindsEveryPointInTheBox) {
  Rng rng(4);
  const std::size_t n = 1000;
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 1000.0 * uniform01(rng);
    y[i] = i % 10 == 0 ? 5.0 : 50.0 * uniform01(rng);  // uneven extents and a dense row
  }
  GridIndex grid;
  grid.build(x.data(), y.data(), n);
  for (int q = 0; q < 50; ++q) {
    const double x0 = 1100.0 * uniform01(rng) - 50.0, y0 = 60.0 * uniform01(rng) - 5.0;
    const double x1 = x0 + 80.0 * uniform01(rng), y1 = y0 + 10.0 * uniform01(rng);
    std::vector<bool> seen(n, false);
    grid.visit(x0, x1, y0, y1, [&](std::uint32_t i) {
      EXPECT_FALSE(seen[i]);
      seen[i] = true;
    });
    for (std::size_t i = 0; i < n; ++i) {
      if (x[i] >= x0 && x[i] <= x1 && y[i] >= y0 && y[i] <= y1) {
        EXPECT_TRUE(seen[i]) << i;
      }
    }
  }
}

}  // namespace
}  // namespace imfphd
