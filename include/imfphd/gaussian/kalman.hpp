#pragma once
// Kalman predict and update for linear-Gaussian models, written for any Eigen sizes so the
// filters can use fixed-size types for the common 4-state / 2-measurement model.
#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <optional>

#include "imfphd/gaussian/gaussian.hpp"

// Inlines every call made by a small hot kernel: GCC left pieces of Eigen's fixed-size products
// and assignments out of line, and which ones depended on the translation unit whose copy of the
// template the linker kept. Not under the sanitizers: flattening their instrumented code made one
// test file take 17 minutes to compile, and their build is for checks, not speed.
#if (defined(__GNUC__) || defined(__clang__)) && !defined(IMFPHD_NO_FLATTEN)
#define IMFPHD_FLATTEN [[gnu::flatten]]
#else
#define IMFPHD_FLATTEN
#endif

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
IMFPHD_FLATTEN void kalman_predict(StateVector<NX>& m, StateCovariance<NX>& P, const StateCovariance<NX>& F,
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

// The rest of the innovation terms from the innovation covariance S: its diagonal, and, when S
// is positive definite, its inverse and log-normaliser (valid stays false otherwise).
template <int NX, int NZ>
void complete_innovation_terms(InnovationTerms<NX, NZ>& t, MeasurementCovariance<NZ>& S) {
  symmetrize(S);
  t.S_diag = S.diagonal();
  if constexpr (NZ == 2) {
    // Closed form: S is positive definite iff S_00 > 0 and det S > 0 (Sylvester's criterion).
    const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(0, 1);
    if (S(0, 0) > 0.0 && det >= std::numeric_limits<double>::min() && std::isfinite(det)) {
      t.log_norm = -0.5 * (2.0 * kLogTwoPi + std::log(det));
      t.S_inv << S(1, 1) / det, -S(0, 1) / det, -S(0, 1) / det, S(0, 0) / det;
      t.valid = all_finite(t.S_inv) && std::isfinite(t.log_norm);
      return;
    }
    // The determinant overflowed or underflowed (entries beyond about 1e154, or below about
    // 1e-154), or S is not positive definite. Factored as S_00 times the Schur complement
    // s = S_11 - S_01^2 / S_00, nothing is squared: S is positive definite iff both are positive,
    // log det S = log S_00 + log s, and the inverse follows from r = S_01 / S_00.
    if (!(S(0, 0) > 0.0)) return;
    const double r = S(0, 1) / S(0, 0);
    const double schur = S(1, 1) - r * S(0, 1);
    if (!(schur > 0.0)) return;
    t.log_norm = -0.5 * (2.0 * kLogTwoPi + std::log(S(0, 0)) + std::log(schur));
    t.S_inv << 1.0 / S(0, 0) + r * (r / schur), -r / schur, -r / schur, 1.0 / schur;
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
  complete_innovation_terms<NX, NZ>(t, S);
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

// The state axes a measurement matrix reads, when each of its rows is a unit row (one coefficient
// 1, the others 0) and no two rows read the same axis: a position sensor's H. Then H m, H P H'
// and P H' are picks of coefficients, and the Joseph update can skip its products with H.
template <int NZ>
using MeasurementAxes = Eigen::Matrix<Eigen::Index, NZ, 1>;

template <int NZ, int NX>
std::optional<MeasurementAxes<NZ>> measurement_axes(const MeasurementMatrix<NZ, NX>& H) {
  MeasurementAxes<NZ> axes(H.rows());
  for (Eigen::Index r = 0; r < H.rows(); ++r) {
    Eigen::Index ones = 0, zeros = 0;
    for (Eigen::Index c = 0; c < H.cols(); ++c) {
      if (H(r, c) == 1.0) {
        ++ones;
        axes[r] = c;
      } else if (H(r, c) == 0.0) {
        ++zeros;
      }
    }
    if (ones != 1 || zeros != H.cols() - 1) return std::nullopt;
    for (Eigen::Index q = 0; q < r; ++q)
      if (axes[q] == axes[r]) return std::nullopt;
  }
  return axes;
}

// kalman_innovation_terms for an H that reads the given axes. The same values: H m and H P H' of
// such an H add exact zeros to the picked coefficients. A general H makes eta non-finite when m
// is, and S when P is, wherever the non-finite coefficient sits; so do these terms.
template <int NX, int NZ>
IMFPHD_FLATTEN void kalman_innovation_terms(InnovationTerms<NX, NZ>& t, const StateVector<NX>& m,
                                            const StateCovariance<NX>& P, const MeasurementAxes<NZ>& axes,
                                            const MeasurementVector<NZ>& mu,
                                            const MeasurementCovariance<NZ>& R) {
  t.valid = false;
  t.log_norm = 0.0;
  const double m_zero = (m.array() * 0.0).sum();  // 0, or NaN when m is not finite
  t.eta.resize(axes.size());
  MeasurementCovariance<NZ> S = R;
  for (Eigen::Index r = 0; r < axes.size(); ++r) {
    t.eta[r] = m[axes[r]] + m_zero + mu[r];
    for (Eigen::Index q = 0; q < axes.size(); ++q) S(r, q) += P(axes[r], axes[q]);
  }
  if (!all_finite(P)) S.setConstant(std::numeric_limits<double>::quiet_NaN());
  complete_innovation_terms<NX, NZ>(t, S);
}

// The Joseph form (I - K H) P (I - K H)' + K R K' for an H that reads the given axes, for any K
// (not only the optimal gain), without forming I - K H: with B = (I - K H) P = P - K (H P), it is
// B - B H' K' + K R K' = B - (B H' - K R) K'. About 80 multiplications for 4/2 where the products
// with I - K H take 200.
template <int NX, int NZ>
IMFPHD_FLATTEN StateCovariance<NX> joseph_posterior(const StateCovariance<NX>& P, const GainMatrix<NX, NZ>& K,
                                                    const MeasurementAxes<NZ>& axes,
                                                    const MeasurementCovariance<NZ>& R) {
  Eigen::Matrix<double, NZ, NX> HP(axes.size(), P.cols());
  for (Eigen::Index r = 0; r < axes.size(); ++r) HP.row(r) = P.row(axes[r]);
  StateCovariance<NX> B = P;
  B.noalias() -= K * HP;
  GainMatrix<NX, NZ> C(P.rows(), axes.size());
  for (Eigen::Index r = 0; r < axes.size(); ++r) C.col(r) = B.col(axes[r]);
  C.noalias() -= K * R;
  StateCovariance<NX> out = B;
  out.noalias() -= C * K.transpose();
  symmetrize(out);
  return out;
}

// kalman_gain_terms for an H that reads the given axes: K = P H' S^-1 picks P's columns, and the
// Joseph-form posterior is joseph_posterior.
template <int NX, int NZ>
IMFPHD_FLATTEN void kalman_gain_terms(UpdateTerms<NX, NZ>& t, const StateCovariance<NX>& P,
                                      const MeasurementAxes<NZ>& axes, const MeasurementCovariance<NZ>& R) {
  if (!t.valid) return;
  GainMatrix<NX, NZ> PHt(P.rows(), axes.size());
  for (Eigen::Index r = 0; r < axes.size(); ++r) PHt.col(r) = P.col(axes[r]);
  t.K.noalias() = PHt * t.S_inv;
  t.P_post = joseph_posterior<NX, NZ>(P, t.K, axes, R);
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
