#pragma once
// Kalman predict and update for linear-Gaussian models, written for any Eigen sizes so the
// filters can use fixed-size types for the common 4-state / 2-measurement model.
#include <Eigen/Dense>
#include <cmath>

#include "imfphd/gaussian/gaussian.hpp"

namespace imfphd {

template <int NX>
using StateVector = Eigen::Matrix<double, NX, 1>;
template <int NX>
using StateCovariance = Eigen::Matrix<double, NX, NX>;
template <int NZ>
using MeasurementVector = Eigen::Matrix<double, NZ, 1>;
template <int NZ>
using MeasurementCovariance = Eigen::Matrix<double, NZ, NZ>;
template <int NZ, int NX>
using MeasurementMatrix = Eigen::Matrix<double, NZ, NX>;
template <int NX, int NZ>
using GainMatrix = Eigen::Matrix<double, NX, NZ>;

// m <- F m, P <- F P F' + Q (kept exactly symmetric). The products go through named
// temporaries: written as one expression, Eigen evaluated the 4 x 4 triple product several
// times slower, coefficient by coefficient.
template <int NX>
void kalman_predict(StateVector<NX>& m, StateCovariance<NX>& P, const StateCovariance<NX>& F,
                    const StateCovariance<NX>& Q) {
  const StateVector<NX> Fm = F * m;
  m = Fm;
  StateCovariance<NX> FP;
  FP.noalias() = F * P;
  P = Q;
  P.noalias() += FP * F.transpose();
  symmetrize(P);
}

// What gating and the likelihood of one predicted Gaussian under one noise model (mu, R) need,
// computed once and shared by every measurement: predicted measurement eta = H m + mu and the
// innovation covariance S (its inverse, diagonal and log-normaliser). A scan keeps one per
// component and model, read by several passes, so it holds nothing else (80 bytes for 4/2).
template <int NX, int NZ>
struct InnovationTerms {
  MeasurementVector<NZ> eta;
  MeasurementCovariance<NZ> S_inv;
  MeasurementVector<NZ>
      S_diag;             // diagonal of S: the gate ellipse's per-axis half-widths are sqrt(gamma S_ii)
  double log_norm = 0.0;  // -(nz log 2 pi + log det S) / 2
  bool valid = false;     // false if S was not positive definite (the component is not updated)

  // Squared Mahalanobis distance of z from eta under S.
  double distance_squared(const MeasurementVector<NZ>& z) const {
    const MeasurementVector<NZ> nu = z - eta;
    return nu.dot(S_inv * nu);
  }
  double log_likelihood_at(double d2) const { return log_norm - 0.5 * d2; }
};

// The innovation terms completed with the gain K and the Joseph-form posterior covariance: all
// the update of one predicted Gaussian under one noise model needs.
template <int NX, int NZ>
struct UpdateTerms : InnovationTerms<NX, NZ> {
  GainMatrix<NX, NZ> K;
  StateCovariance<NX> P_post;
};

// The innovation part of the terms (eta, S^-1, log-normaliser): all that gating and the
// likelihood need. Cheap, so it is computed for every component; the gain and posterior
// covariance follow only for components that gate at least one measurement.
template <int NX, int NZ>
void kalman_innovation_terms(InnovationTerms<NX, NZ>& t, const StateVector<NX>& m,
                             const StateCovariance<NX>& P, const MeasurementMatrix<NZ, NX>& H,
                             const MeasurementVector<NZ>& mu, const MeasurementCovariance<NZ>& R) {
  t.valid = false;
  t.log_norm = 0.0;
  t.eta.noalias() = H * m;
  t.eta += mu;
  const Eigen::Matrix<double, NZ, NX> HP = H * P;
  MeasurementCovariance<NZ> S = R;
  S.noalias() += HP * H.transpose();
  symmetrize(S);
  t.S_diag = S.diagonal();
  if constexpr (NZ == 2) {
    // Closed form: S is positive definite iff S_00 > 0 and det S > 0 (Sylvester's criterion).
    const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(0, 1);
    if (!(S(0, 0) > 0.0) || !(det > 0.0) || !std::isfinite(det)) return;
    t.log_norm = -0.5 * (2.0 * kLogTwoPi + std::log(det));
    t.S_inv << S(1, 1) / det, -S(0, 1) / det, -S(0, 1) / det, S(0, 0) / det;
    t.valid = all_finite(t.S_inv) && std::isfinite(t.log_norm);
    return;
  }
  const Eigen::LLT<MeasurementCovariance<NZ>> llt(S);
  if (llt.info() != Eigen::Success) return;
  const auto nz = static_cast<double>(S.rows());
  double log_det = 0.0;
  for (Eigen::Index i = 0; i < S.rows(); ++i) log_det += std::log(llt.matrixLLT()(i, i));
  t.log_norm = -0.5 * (nz * kLogTwoPi + 2.0 * log_det);
  if constexpr (NZ != Eigen::Dynamic && NZ <= 4) {
    t.S_inv = S.inverse();  // closed form for small fixed sizes; S is known positive definite here
  } else {
    t.S_inv = llt.solve(MeasurementCovariance<NZ>::Identity(S.rows(), S.cols()));
  }
  symmetrize(t.S_inv);
  t.valid = all_finite(t.S_inv) && std::isfinite(t.log_norm);
}

template <int NX, int NZ>
InnovationTerms<NX, NZ> kalman_innovation_terms(const StateVector<NX>& m, const StateCovariance<NX>& P,
                                                const MeasurementMatrix<NZ, NX>& H,
                                                const MeasurementVector<NZ>& mu,
                                                const MeasurementCovariance<NZ>& R) {
  InnovationTerms<NX, NZ> t;
  kalman_innovation_terms<NX, NZ>(t, m, P, H, mu, R);
  return t;
}

// Completes innovation terms with the gain K = P H' S^-1 and the Joseph-form posterior covariance.
template <int NX, int NZ>
void kalman_gain_terms(UpdateTerms<NX, NZ>& t, const StateCovariance<NX>& P,
                       const MeasurementMatrix<NZ, NX>& H, const MeasurementCovariance<NZ>& R) {
  if (!t.valid) return;
  const GainMatrix<NX, NZ> PHt = P * H.transpose();
  t.K.noalias() = PHt * t.S_inv;
  // Joseph form: (I - K H) P (I - K H)' + K R K' stays symmetric positive definite under round-off.
  StateCovariance<NX> I_KH = StateCovariance<NX>::Identity(P.rows(), P.cols());
  I_KH.noalias() -= t.K * H;
  StateCovariance<NX> I_KH_P;
  I_KH_P.noalias() = I_KH * P;
  const GainMatrix<NX, NZ> KR = t.K * R;
  t.P_post.noalias() = I_KH_P * I_KH.transpose();
  t.P_post.noalias() += KR * t.K.transpose();
  symmetrize(t.P_post);
  t.valid = all_finite(t.K) && all_finite(t.P_post);
}

template <int NX, int NZ>
UpdateTerms<NX, NZ> kalman_update_terms(const StateVector<NX>& m, const StateCovariance<NX>& P,
                                        const MeasurementMatrix<NZ, NX>& H, const MeasurementVector<NZ>& mu,
                                        const MeasurementCovariance<NZ>& R) {
  UpdateTerms<NX, NZ> t;
  kalman_innovation_terms<NX, NZ>(t, m, P, H, mu, R);
  kalman_gain_terms<NX, NZ>(t, P, H, R);
  return t;
}

}  // namespace imfphd
