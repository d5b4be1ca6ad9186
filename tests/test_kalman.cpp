// The Kalman update terms flag, rather than hand on, a gain or posterior covariance that is not
// finite, and all_finite, which decides it, tells finite from infinite and NaN exactly. The
// position-sensor path (an H that reads state axes) gives the general path's terms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "imfphd/gaussian/kalman.hpp"

namespace imfphd {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(AllFinite, TellsFiniteFromInfiniteAndNaNAtEveryPosition) {
  const double largest = std::numeric_limits<double>::max();
  StateCovariance<4> M;
  for (int i = 0; i < 16; ++i) M.data()[i] = (i % 2 ? -largest : largest);  // their sum overflows
  EXPECT_TRUE(all_finite(M));
  M(1, 1) = std::numeric_limits<double>::denorm_min();
  M(2, 3) = -0.0;
  EXPECT_TRUE(all_finite(M));
  for (int i = 0; i < 16; ++i)
    for (const double bad : {kInf, -kInf, kNaN}) {
      StateCovariance<4> B = M;
      B.data()[i] = bad;
      EXPECT_FALSE(all_finite(B)) << "coefficient " << i << " = " << bad;
      const Matrix dynamic = B;
      EXPECT_FALSE(all_finite(dynamic)) << "coefficient " << i << " = " << bad;
    }
  EXPECT_TRUE(all_finite(Matrix(0, 0)));
}

// The constant-velocity model's position measurement, with covariances whose innovation terms
// are finite but whose gain, or posterior covariance, overflows.
TEST(KalmanUpdateTerms, AreInvalidWhenTheGainOrPosteriorIsNotFinite) {
  MeasurementMatrix<2, 4> H = MeasurementMatrix<2, 4>::Zero();
  H(0, 0) = H(1, 2) = 1.0;
  const MeasurementVector<2> mu = MeasurementVector<2>::Zero();
  const StateVector<4> m = StateVector<4>::Zero();

  const UpdateTerms<4, 2> good = kalman_update_terms<4, 2>(m, StateCovariance<4>::Identity(), H, mu,
                                                           MeasurementCovariance<2>::Identity());
  EXPECT_TRUE(good.valid);

  // S = diag(2e-300, 2) is fine, but K(1, 0) = 1e100 / 2e-300 overflows.
  StateCovariance<4> P = StateCovariance<4>::Identity();
  P(0, 0) = 1e-300;
  P(0, 1) = P(1, 0) = 1e100;
  MeasurementCovariance<2> R = MeasurementCovariance<2>::Identity();
  R(0, 0) = 1e-300;
  EXPECT_TRUE((kalman_innovation_terms<4, 2>(m, P, H, mu, R).valid));
  const UpdateTerms<4, 2> gain_overflows = kalman_update_terms<4, 2>(m, P, H, mu, R);
  EXPECT_FALSE(gain_overflows.valid);
  EXPECT_FALSE(gain_overflows.K.allFinite());

  // S = 2 I and K are finite (K(1, 0) is half the largest double), but (I - K H) P is not.
  P = StateCovariance<4>::Identity();
  P(0, 1) = P(1, 0) = std::numeric_limits<double>::max();
  R = MeasurementCovariance<2>::Identity();
  EXPECT_TRUE((kalman_innovation_terms<4, 2>(m, P, H, mu, R).valid));
  const UpdateTerms<4, 2> posterior_overflows = kalman_update_terms<4, 2>(m, P, H, mu, R);
  EXPECT_FALSE(posterior_overflows.valid);
  EXPECT_TRUE(posterior_overflows.K.allFinite());
  EXPECT_FALSE(posterior_overflows.P_post.allFinite());
}

// The fixed 2 x 2 closed form keeps far-out scales: its determinant of entries near 1e160 or
// 1e-165 overflows or underflows, and the terms then come from S_00 and the Schur complement,
// as the dynamic size's Cholesky factor gives them; a correlated S stays exact too, and an S
// that is not positive definite stays invalid at any scale.
TEST(KalmanInnovationTerms, TwoByTwoClosedFormHoldsAtScalesWhereItsDeterminantFails) {
  MeasurementMatrix<2, 4> H = MeasurementMatrix<2, 4>::Zero();
  H(0, 0) = H(1, 2) = 1.0;
  const Matrix H_dynamic = H;
  const MeasurementVector<2> mu = MeasurementVector<2>::Zero();
  const StateVector<4> m = StateVector<4>::Zero();
  StateCovariance<4> shape = StateCovariance<4>::Identity();
  shape(0, 2) = shape(2, 0) = 0.6;  // correlated positions: S_01 != 0
  for (const double scale : {1e-300, 1e-200, 1e-165, 1e-150, 1.0, 1e150, 1e160, 1e200, 1e300}) {
    const StateCovariance<4> P = scale * shape;
    const MeasurementCovariance<2> R = scale * MeasurementCovariance<2>::Identity();
    const auto fixed = kalman_innovation_terms<4, 2>(m, P, H, mu, R);
    const auto dynamic = kalman_innovation_terms<Eigen::Dynamic, Eigen::Dynamic>(
        Vector(m), Matrix(P), H_dynamic, Vector(mu), Matrix(R));
    ASSERT_TRUE(fixed.valid) << "scale " << scale;
    ASSERT_TRUE(dynamic.valid) << "scale " << scale;
    // log N(0; 0, S) = -log(2 pi) - log det S / 2, det S = scale^2 (2 2 - 0.6^2).
    const double expected = -std::log(2.0 * std::numbers::pi) - std::log(scale) - 0.5 * std::log(4.0 - 0.36);
    EXPECT_NEAR(fixed.log_norm, expected, 1e-12 * std::max(1.0, std::abs(expected))) << "scale " << scale;
    EXPECT_NEAR(fixed.log_norm, dynamic.log_norm, 1e-12 * std::max(1.0, std::abs(expected)))
        << "scale " << scale;
    const Eigen::Matrix2d unit_inverse = (Eigen::Matrix2d() << 2.0, 0.6, 0.6, 2.0).finished().inverse();
    EXPECT_LE((fixed.S_inv * scale - unit_inverse).norm(), 1e-13) << "scale " << scale;
    EXPECT_LE((Matrix(dynamic.S_inv) * scale - Matrix(unit_inverse)).norm(), 1e-13) << "scale " << scale;

    StateCovariance<4> not_pd = P;
    not_pd(0, 2) = not_pd(2, 0) = 3.0 * scale;  // S = scale [[2, 3], [3, 2]]: det < 0
    EXPECT_FALSE((kalman_innovation_terms<4, 2>(m, not_pd, H, mu, R).valid)) << "scale " << scale;
  }
}

// A random symmetric positive definite n x n matrix with eigenvalues spread over `decades`.
template <int N>
Eigen::Matrix<double, N, N> random_spd(std::mt19937_64& rng, Eigen::Index n, double decades) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit;
  Eigen::Matrix<double, N, N> A(n, n);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
  const Eigen::HouseholderQR<Eigen::Matrix<double, N, N>> qr(A);
  const Eigen::Matrix<double, N, N> Q = qr.householderQ();
  Eigen::Matrix<double, N, 1> eig(n);
  for (Eigen::Index i = 0; i < n; ++i) eig[i] = std::pow(10.0, decades * unit(rng));
  Eigen::Matrix<double, N, N> P = Q * eig.asDiagonal() * Q.transpose();
  symmetrize(P);
  return P;
}

// The axes, in row order, of an H whose rows are unit rows; nothing for any other H.
TEST(MeasurementAxes, AreFoundOnlyForUnitRowsOnDistinctAxes) {
  MeasurementMatrix<2, 4> H = MeasurementMatrix<2, 4>::Zero();
  H(0, 2) = H(1, 0) = 1.0;  // rows in either order
  const auto axes = measurement_axes<2, 4>(H);
  ASSERT_TRUE(axes.has_value());
  EXPECT_EQ((*axes)[0], 2);
  EXPECT_EQ((*axes)[1], 0);
  MeasurementMatrix<2, 4> scaled = H;
  scaled(1, 0) = 2.0;
  EXPECT_FALSE((measurement_axes<2, 4>(scaled).has_value()));
  MeasurementMatrix<2, 4> mixed = H;
  mixed(0, 1) = 1e-300;
  EXPECT_FALSE((measurement_axes<2, 4>(mixed).has_value()));
  MeasurementMatrix<2, 4> same_axis = MeasurementMatrix<2, 4>::Zero();
  same_axis(0, 1) = same_axis(1, 1) = 1.0;
  EXPECT_FALSE((measurement_axes<2, 4>(same_axis).has_value()));
  MeasurementMatrix<2, 4> nan_row = H;
  nan_row(0, 3) = kNaN;
  EXPECT_FALSE((measurement_axes<2, 4>(nan_row).has_value()));
  const Matrix dynamic = Matrix::Identity(3, 6);
  const auto dynamic_axes = measurement_axes<Eigen::Dynamic, Eigen::Dynamic>(dynamic);
  ASSERT_TRUE(dynamic_axes.has_value());
  EXPECT_EQ(dynamic_axes->size(), 3);
}

// The innovation terms of the axes path are the general path's bit for bit (H m and H P H' of a
// unit-row H add exact zeros), and its gain and Joseph posterior agree to round-off.
template <int NX, int NZ>
void expect_axes_path_matches_general(Eigen::Index nx, Eigen::Index nz, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Eigen::Index> perm(static_cast<std::size_t>(nx));
    for (Eigen::Index i = 0; i < nx; ++i) perm[static_cast<std::size_t>(i)] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    MeasurementMatrix<NZ, NX> H = MeasurementMatrix<NZ, NX>::Zero(nz, nx);
    for (Eigen::Index r = 0; r < nz; ++r) H(r, perm[static_cast<std::size_t>(r)]) = 1.0;
    const MeasurementAxes<NZ> axes = *measurement_axes<NZ, NX>(H);
    StateVector<NX> m(nx);
    for (Eigen::Index i = 0; i < nx; ++i) m[i] = 1e3 * normal(rng);
    MeasurementVector<NZ> mu(nz);
    for (Eigen::Index i = 0; i < nz; ++i) mu[i] = normal(rng);
    const StateCovariance<NX> P = random_spd<NX>(rng, nx, 6.0);
    const MeasurementCovariance<NZ> R = random_spd<NZ>(rng, nz, 3.0);

    UpdateTerms<NX, NZ> general, on_axes;
    kalman_innovation_terms<NX, NZ>(general, m, P, H, mu, R);
    kalman_innovation_terms<NX, NZ>(on_axes, m, P, axes, mu, R);
    ASSERT_TRUE(general.valid);
    ASSERT_TRUE(on_axes.valid);
    EXPECT_EQ(on_axes.eta, general.eta) << "trial " << trial;
    EXPECT_EQ(on_axes.S_inv, general.S_inv) << "trial " << trial;
    EXPECT_EQ(on_axes.S_diag, general.S_diag) << "trial " << trial;
    EXPECT_EQ(on_axes.log_norm, general.log_norm) << "trial " << trial;

    kalman_gain_terms<NX, NZ>(general, P, H, R);
    kalman_gain_terms<NX, NZ>(on_axes, P, axes, R);
    ASSERT_TRUE(on_axes.valid);
    EXPECT_EQ(on_axes.K, general.K) << "trial " << trial;
    const double scale = P.norm();
    EXPECT_LE((on_axes.P_post - general.P_post).norm(), 1e-11 * scale) << "trial " << trial;
    EXPECT_EQ(on_axes.P_post, on_axes.P_post.transpose()) << "trial " << trial;
  }
}

TEST(KalmanOnAxes, GivesTheGeneralTermsForTheFixedAndDynamicSizes) {
  expect_axes_path_matches_general<4, 2>(4, 2, 1);
  expect_axes_path_matches_general<Eigen::Dynamic, Eigen::Dynamic>(6, 3, 2);
  expect_axes_path_matches_general<Eigen::Dynamic, Eigen::Dynamic>(3, 1, 3);
}

// The Joseph form holds for any gain, not only the optimal one (that is what keeps it positive
// definite when K carries round-off): with a gain far from P H' S^-1 it still equals
// (I - K H) P (I - K H)' + K R K', where the short form P - K H P does not.
TEST(KalmanOnAxes, JosephPosteriorHoldsForAGainThatIsNotOptimal) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  MeasurementMatrix<2, 4> H = MeasurementMatrix<2, 4>::Zero();
  H(0, 0) = H(1, 2) = 1.0;
  const MeasurementAxes<2> axes = *measurement_axes<2, 4>(H);
  for (int trial = 0; trial < 100; ++trial) {
    const StateCovariance<4> P = random_spd<4>(rng, 4, 4.0);
    const MeasurementCovariance<2> R = random_spd<2>(rng, 2, 2.0);
    GainMatrix<4, 2> K;
    for (Eigen::Index i = 0; i < K.size(); ++i) K.data()[i] = normal(rng);
    const StateCovariance<4> A = StateCovariance<4>::Identity() - K * H;
    const StateCovariance<4> product_form = A * P * A.transpose() + K * R * K.transpose();
    const StateCovariance<4> joseph = joseph_posterior<4, 2>(P, K, axes, R);
    const double scale = product_form.norm();
    EXPECT_LE((joseph - product_form).norm(), 1e-12 * scale) << "trial " << trial;
    const StateCovariance<4> short_form = P - K * H * P;
    EXPECT_GT((short_form - product_form).norm(), 1e-6 * scale) << "trial " << trial;
  }
}

// A general H makes the terms non-finite or invalid when m or P holds a non-finite coefficient
// on any axis, read or not; so does the axes path.
TEST(KalmanOnAxes, NonFiniteCoefficientsOnAxesNotReadStillInvalidate) {
  MeasurementMatrix<2, 4> H = MeasurementMatrix<2, 4>::Zero();
  H(0, 0) = H(1, 2) = 1.0;
  const MeasurementAxes<2> axes = *measurement_axes<2, 4>(H);
  const MeasurementVector<2> mu = MeasurementVector<2>::Zero();
  const MeasurementCovariance<2> R = MeasurementCovariance<2>::Identity();
  for (const double bad : {kInf, kNaN}) {
    StateCovariance<4> P = StateCovariance<4>::Identity();
    P(1, 3) = P(3, 1) = bad;  // velocities only
    InnovationTerms<4, 2> general, on_axes;
    kalman_innovation_terms<4, 2>(general, StateVector<4>::Zero(), P, H, mu, R);
    kalman_innovation_terms<4, 2>(on_axes, StateVector<4>::Zero(), P, axes, mu, R);
    EXPECT_FALSE(general.valid);
    EXPECT_FALSE(on_axes.valid) << bad;

    StateVector<4> m = StateVector<4>::Zero();
    m[3] = bad;
    kalman_innovation_terms<4, 2>(general, m, StateCovariance<4>::Identity(), H, mu, R);
    kalman_innovation_terms<4, 2>(on_axes, m, StateCovariance<4>::Identity(), axes, mu, R);
    EXPECT_FALSE(general.eta.allFinite());
    EXPECT_FALSE(on_axes.eta.allFinite()) << bad;
  }
}

}  // namespace
}  // namespace imfphd
