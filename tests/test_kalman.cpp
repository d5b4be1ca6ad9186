// The Kalman update terms flag, rather than hand on, a gain or posterior covariance that is not
// finite, and all_finite, which decides it, tells finite from infinite and NaN exactly.
#include <gtest/gtest.h>

#include <limits>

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

}  // namespace
}  // namespace imfphd
