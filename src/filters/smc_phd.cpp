// The particle PHD filter of ALGORITHMS.md section 5, on fixed 4/2 or dynamic sizes.
#include "imfphd/filters/smc_phd.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>

#include "imfphd/core/error.hpp"
#include "imfphd/filters/gm_engine.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/gaussian/kalman.hpp"
#include "measurement_checks.hpp"

namespace imfphd {

double ParticleSet::mass() const {
  double total = 0.0;
  for (double v : w) total += v;
  return total;
}

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

template <int N>
using SquareMatrix = Eigen::Matrix<double, N, N>;
template <int N>
using ColumnVector = Eigen::Matrix<double, N, 1>;

// A square root A of a positive semi-definite P (A A' = P): its Cholesky factor, or the
// symmetric eigen root when P is singular (for example Q = 0 for deterministic motion).
template <int N>
SquareMatrix<N> square_root(const SquareMatrix<N>& P) {
  const Eigen::LLT<SquareMatrix<N>> llt(P);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  const Eigen::SelfAdjointEigenSolver<SquareMatrix<N>> eig(P);
  const ColumnVector<N> root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal();
}

// The shape of a Gaussian N(m, P) without its mean: the lower Cholesky factor L (for drawing),
// its inverse and the log normaliser, so that log N(x; m, P) costs one small product.
template <int NX>
struct GaussianShape {
  StateCovariance<NX> L, L_inv;
  double log_norm = 0.0;  // -(nx log 2 pi + log det P) / 2
  bool valid = false;

  static GaussianShape from(const StateCovariance<NX>& P) {
    GaussianShape s;
    const Eigen::LLT<StateCovariance<NX>> llt(P);
    if (llt.info() != Eigen::Success) return s;
    s.L = llt.matrixL();
    s.L_inv =
        s.L.template triangularView<Eigen::Lower>().solve(StateCovariance<NX>::Identity(P.rows(), P.cols()));
    double log_det = 0.0;
    for (Eigen::Index i = 0; i < P.rows(); ++i) log_det += 2.0 * std::log(s.L(i, i));
    s.log_norm = -0.5 * (static_cast<double>(P.rows()) * kLogTwoPi + log_det);
    s.valid = s.L.allFinite() && s.L_inv.allFinite() && std::isfinite(s.log_norm);
    return s;
  }

  // d and e are scratch vectors, so the dynamic-size path allocates nothing per call.
  double log_pdf(const StateVector<NX>& x, const StateVector<NX>& m, StateVector<NX>& d,
                 StateVector<NX>& e) const {
    d = x - m;
    e.noalias() = L_inv.template triangularView<Eigen::Lower>() * d;
    return log_norm - 0.5 * e.squaredNorm();
  }
};

// Everything the filter needs from the TrackingModel, converted once and shared by clones.
template <int NX, int NZ>
struct SmcModel {
  struct Spawn {
    double w = 0.0;
    StateCovariance<NX> F, Q_root;
    StateVector<NX> d;
  };
  struct Birth {
    double w = 0.0;
    double log_w = 0.0;
    StateVector<NX> m;
    StateCovariance<NX> P;
    GaussianShape<NX> shape;
  };
  struct Noise {
    double log_c = 0.0;  // log delta_u - (nz log 2 pi + log det R_u) / 2
    MeasurementVector<NZ> mu;
    MeasurementCovariance<NZ> R_inv;
  };

  Eigen::Index nx = 0, nz = 0;
  StateCovariance<NX> F, Q_root;
  double p_S = 1.0;
  std::vector<Spawn> spawns;
  std::vector<Birth> births;
  double birth_mass = 0.0;               // |gamma| = sum w_b
  std::vector<double> birth_cumulative;  // of w_b / |gamma|, for drawing a component
  MeasurementMatrix<NZ, NX> H;
  double p_D = 1.0;
  std::vector<Noise> noise;
  double log_kappa = kNegInf;
  double gate_threshold = std::numeric_limits<double>::infinity();
  double extraction_threshold = 0.5;
  // Birth component b conditioned on noise model u, index b * L + u: the Kalman terms and the
  // shape of the posterior covariance; only the mean depends on the measurement.
  std::vector<UpdateTerms<NX, NZ>> birth_terms;
  std::vector<GaussianShape<NX>> birth_posterior_shapes;
  std::size_t rho = 1, birth_particles = 0, max_particles = 1;

  explicit SmcModel(const TrackingModel& model) {
    model.validate();
    nx = model.state_dim();
    nz = model.measurement_dim();
    F = model.motion.F;
    Q_root = square_root<NX>(model.motion.Q);
    p_S = model.motion.p_S;
    for (const auto& s : model.spawns) {
      Spawn out;
      out.w = s.w;
      out.F = s.F;
      out.Q_root = square_root<NX>(s.Q);
      out.d = s.d;
      spawns.push_back(std::move(out));
    }
    H = model.measurement.H;
    p_D = model.measurement.p_D;
    for (const auto& n : model.measurement.noise.components) {
      const MeasurementCovariance<NZ> R = n.covariance;
      const Eigen::LLT<MeasurementCovariance<NZ>> llt(R);
      double log_det = 0.0;
      for (Eigen::Index i = 0; i < R.rows(); ++i) log_det += 2.0 * std::log(llt.matrixLLT()(i, i));
      Noise out;
      out.log_c = std::log(n.weight) - 0.5 * (static_cast<double>(nz) * kLogTwoPi + log_det);
      out.mu = n.mean;
      out.R_inv = llt.solve(MeasurementCovariance<NZ>::Identity(nz, nz));
      symmetrize(out.R_inv);
      noise.push_back(std::move(out));
    }
    log_kappa = std::log(model.clutter.intensity());
    if (model.gating.enabled)
      gate_threshold = chi2_inverse_cdf(model.gating.probability, static_cast<int>(nz));
    extraction_threshold = model.extraction.weight_threshold;

    for (const auto& b : model.birth.components) {
      Birth out;
      out.w = b.weight;
      out.log_w = std::log(b.weight);
      out.m = b.mean;
      out.P = b.covariance;
      out.shape = GaussianShape<NX>::from(out.P);
      birth_mass += b.weight;
      births.push_back(std::move(out));
    }
    double cumulative = 0.0;
    for (const auto& b : births) {
      cumulative += birth_mass > 0.0 ? b.w / birth_mass : 0.0;
      birth_cumulative.push_back(cumulative);
    }
    if (!birth_cumulative.empty()) birth_cumulative.back() = 1.0;
    for (const auto& b : births)
      for (const auto& n : model.measurement.noise.components) {
        const MeasurementVector<NZ> mu = n.mean;
        const MeasurementCovariance<NZ> R = n.covariance;
        birth_terms.push_back(kalman_update_terms<NX, NZ>(b.m, b.P, H, mu, R));
        birth_posterior_shapes.push_back(birth_terms.back().valid
                                             ? GaussianShape<NX>::from(birth_terms.back().P_post)
                                             : GaussianShape<NX>{});
      }

    rho = model.smc.particles_per_target;
    birth_particles = model.smc.birth_particles_per_component;
    max_particles = model.smc.max_particles;
  }

  std::size_t L() const { return noise.size(); }
};

template <int NX>
struct Particles {
  Eigen::Matrix<double, NX, Eigen::Dynamic> x;
  std::vector<double> w;
  std::vector<Label> label;

  std::size_t size() const { return w.size(); }
  void resize(Eigen::Index nx, std::size_t n) {
    x.conservativeResize(nx, static_cast<Eigen::Index>(n));
    w.resize(n);
    label.resize(n, kNoLabel);
  }
};

// log sum exp(v) skipping the terms below e^-40 of the largest (they change the sum by less
// than the rounding error), which saves most exps when the terms are far apart.
double log_sum_exp_negligible_cut(const double* v, std::size_t n) {
  double peak = kNegInf;
  for (std::size_t i = 0; i < n; ++i) peak = std::max(peak, v[i]);
  if (!(peak > kNegInf) || !std::isfinite(peak)) return peak;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (v[i] > peak - 40.0) sum += std::exp(v[i] - peak);
  return peak + std::log(sum);
}

template <int NX>
void fill_standard_normal(Rng& rng, StateVector<NX>& white) {
  for (Eigen::Index i = 0; i < white.size(); ++i) white[i] = standard_normal(rng);
}

// Section 5 birth: N = N_b * B particles from q = a gamma / |gamma| + (1 - a) / C sum_c N(x; m_c, P_c),
// a = 1/2 (a = 1 when no pair is gated), where c runs over the gated (birth component,
// measurement, noise model) triples and N(m_c, P_c) is the Kalman-conditioned birth component;
// weight gamma(x) / (N q(x)). Labels: first_label + b for prior draws, first_label + B + j for
// draws conditioned on measurement j. Appends to `out`.
template <int NX, int NZ>
void draw_births(const SmcModel<NX, NZ>& model, const Eigen::Matrix<double, NZ, Eigen::Dynamic>& Z, Rng& rng,
                 Label first_label, Particles<NX>& out) {
  const std::size_t B = model.births.size();
  if (B == 0 || model.birth_particles == 0 || !(model.birth_mass > 0.0)) return;
  const std::size_t L = model.L();
  struct Conditioned {
    StateVector<NX> m;
    std::size_t shape;
    Label label;
  };
  std::vector<Conditioned> conditioned;
  for (Eigen::Index j = 0; j < Z.cols(); ++j) {
    const MeasurementVector<NZ> z = Z.col(j);
    for (std::size_t b = 0; b < B; ++b)
      for (std::size_t u = 0; u < L; ++u) {
        const auto& t = model.birth_terms[b * L + u];
        if (!t.valid || !model.birth_posterior_shapes[b * L + u].valid) continue;
        if (!(t.distance_squared(z) <= model.gate_threshold)) continue;
        conditioned.push_back({model.births[b].m + t.K * (z - t.eta), b * L + u,
                               first_label + static_cast<Label>(B) + static_cast<Label>(j)});
      }
  }
  const std::size_t C = conditioned.size();
  const double a = C > 0 ? 0.5 : 1.0;
  const double log_prior_part = std::log(a) - std::log(model.birth_mass);
  const double log_conditioned_part = C > 0 ? std::log((1.0 - a) / static_cast<double>(C)) : kNegInf;
  const std::size_t N = model.birth_particles * B;
  const double log_N = std::log(static_cast<double>(N));

  const std::size_t first = out.size();
  out.resize(model.nx, first + N);
  StateVector<NX> white(model.nx), x(model.nx), d(model.nx), e(model.nx);
  std::vector<double> log_terms(std::max(B, C + 1));
  for (std::size_t n = 0; n < N; ++n) {
    Label label;
    if (C > 0 && uniform01(rng) < 1.0 - a) {
      const auto c = std::min(C - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(C)));
      fill_standard_normal<NX>(rng, white);
      x = conditioned[c].m;
      x.noalias() += model.birth_posterior_shapes[conditioned[c].shape].L * white;
      label = conditioned[c].label;
    } else {
      const double r = uniform01(rng);
      const auto b =
          std::min(B - 1, static_cast<std::size_t>(std::upper_bound(model.birth_cumulative.begin(),
                                                                    model.birth_cumulative.end(), r) -
                                                   model.birth_cumulative.begin()));
      fill_standard_normal<NX>(rng, white);
      x = model.births[b].m;
      x.noalias() += model.births[b].shape.L * white;
      label = first_label + static_cast<Label>(b);
    }
    for (std::size_t b = 0; b < B; ++b)
      log_terms[b] = model.births[b].log_w + model.births[b].shape.log_pdf(x, model.births[b].m, d, e);
    const double log_gamma = log_sum_exp_negligible_cut(log_terms.data(), B);
    log_terms[0] = log_prior_part + log_gamma;
    for (std::size_t c = 0; c < C; ++c)
      log_terms[c + 1] = log_conditioned_part + model.birth_posterior_shapes[conditioned[c].shape].log_pdf(
                                                    x, conditioned[c].m, d, e);
    const double log_q = log_sum_exp_negligible_cut(log_terms.data(), C + 1);
    const auto i = static_cast<Eigen::Index>(first + n);
    out.x.col(i) = x;
    out.w[first + n] = std::exp(log_gamma - log_N - log_q);
    out.label[first + n] = label;
  }
}

template <int NX, int NZ>
class SmcFilter final : public SmcPhdFilter {
 public:
  using Model = SmcModel<NX, NZ>;
  using MeasurementColumns = Eigen::Matrix<double, NZ, Eigen::Dynamic>;

  explicit SmcFilter(const TrackingModel& model)
      : model_(std::make_shared<const Model>(model)), rng_(model.smc.seed) {
    particles_.x.resize(model_->nx, 0);
  }

  FilterKind kind() const override { return FilterKind::kSmcPhd; }

  // Section 5 predict: survival with process noise and weight times p_S; one spawned particle
  // per (particle, spawn term). Births are drawn by the next update, which knows Z.
  void predict() override {
    const Model& M = *model_;
    const std::size_t N = particles_.size();
    StateVector<NX> white(M.nx), x(M.nx);
    Particles<NX> spawned;
    if (!M.spawns.empty()) {
      spawned.resize(M.nx, N * M.spawns.size());
      std::size_t n = 0;
      for (std::size_t i = 0; i < N; ++i)
        for (std::size_t s = 0; s < M.spawns.size(); ++s, ++n) {
          const auto& sp = M.spawns[s];
          fill_standard_normal<NX>(rng_, white);
          x.noalias() = sp.F * particles_.x.col(static_cast<Eigen::Index>(i));
          x += sp.d;
          x.noalias() += sp.Q_root * white;
          spawned.x.col(static_cast<Eigen::Index>(n)) = x;
          spawned.w[n] = particles_.w[i] * sp.w;
          spawned.label[n] = next_label_ + static_cast<Label>(s);
        }
      next_label_ += static_cast<Label>(M.spawns.size());
    }
    for (std::size_t i = 0; i < N; ++i) {
      const auto col = static_cast<Eigen::Index>(i);
      fill_standard_normal<NX>(rng_, white);
      x.noalias() = M.F * particles_.x.col(col);
      x.noalias() += M.Q_root * white;
      particles_.x.col(col) = x;
      particles_.w[i] *= M.p_S;
    }
    if (spawned.size() > 0) {
      particles_.resize(M.nx, N + spawned.size());
      particles_.x.rightCols(static_cast<Eigen::Index>(spawned.size())) = spawned.x;
      std::copy(spawned.w.begin(), spawned.w.end(), particles_.w.begin() + static_cast<std::ptrdiff_t>(N));
      std::copy(spawned.label.begin(), spawned.label.end(),
                particles_.label.begin() + static_cast<std::ptrdiff_t>(N));
    }
    births_pending_ = true;
    estimates_.clear();
  }

  void check_measurements(const MeasurementSet& Z) const override {
    require_valid_measurements(Z, model_->nz, "update");
  }
  void update(const MeasurementSet& Z_in) override {
    const Model& M = *model_;
    check_measurements(Z_in);
    MeasurementColumns Z(M.nz, Z_in.cols());
    if (Z_in.cols() > 0) Z = Z_in;
    if (births_pending_) {
      draw_births<NX, NZ>(M, Z, rng_, next_label_, particles_);
      next_label_ += static_cast<Label>(M.births.size()) + static_cast<Label>(Z.cols());
      births_pending_ = false;
    }
    estimates_.clear();
    const std::size_t N = particles_.size();
    const auto m = static_cast<std::size_t>(Z.cols());
    const std::size_t L = M.L();
    if (m == 0) {
      for (auto& w : particles_.w) w *= 1.0 - M.p_D;
      return;
    }

    // With g(z_j|x_i) = sum_u delta_u N(z_j; H x_i + mu_u, R_u), the weighted likelihood w_i g is
    // kept as e_ij = w_i g(z_j|x_i) / exp(c_j), c_j the largest weighted log term log w_i +
    // log delta_u N(.) over particles and models, so the best term is 1 and nothing is 0/0 when
    // every likelihood underflows. The scale is weighted: a particle without weight (w_i = 0)
    // that sat on z_j would otherwise set c_j, the weighted terms far below it would be skipped,
    // and z_j would count for nothing. The normaliser D_j = kappa + p_D exp(c_j) sum_i e_ij is
    // combined in the log domain, and r_j = p_D exp(c_j) / D_j turns e_ij into the share
    // w_i p_D g / D_j.
    //
    // The measurements are taken in blocks, so that e holds at most about kBlockEntries values
    // (N particles by all m measurements was 3.2 GB for one scan of 20,000). Every sum runs in the
    // order it would without blocks (over particles for a measurement, over measurements for a
    // particle), so the result does not depend on the block size.
    Eigen::Matrix<double, NZ, Eigen::Dynamic> Hx(M.nz, static_cast<Eigen::Index>(N));
    for (std::size_t i = 0; i < N; ++i)
      Hx.col(static_cast<Eigen::Index>(i)).noalias() = M.H * particles_.x.col(static_cast<Eigen::Index>(i));
    MeasurementVector<NZ> nu(M.nz);
    const auto log_term = [&](std::size_t i, std::size_t u, std::size_t j) {
      nu = Z.col(static_cast<Eigen::Index>(j)) - (Hx.col(static_cast<Eigen::Index>(i)) + M.noise[u].mu);
      return M.noise[u].log_c - 0.5 * nu.dot(M.noise[u].R_inv * nu);
    };
    const std::size_t block = std::clamp<std::size_t>(kBlockEntries / std::max<std::size_t>(N, 1), 1, m);
    std::vector<double> w_updated(N);
    for (std::size_t i = 0; i < N; ++i) w_updated[i] = particles_.w[i] * (1.0 - M.p_D);
    std::vector<double> c, e, sum_we, r, W;
    Eigen::Matrix<double, NX, Eigen::Dynamic> weighted_sum;
    // Per particle: the estimate of its own label it gave the largest share to (-1: none), and
    // that share (see distinguish_estimate_labels).
    best_estimate_.assign(N, -1);
    best_share_.assign(N, 0.0);
    std::unordered_map<Label, double> label_share;
    std::vector<double> log_w(N);
    for (std::size_t i = 0; i < N; ++i)
      log_w[i] = particles_.w[i] > 0.0 ? std::log(particles_.w[i]) : kNegInf;
    for (std::size_t j0 = 0; j0 < m; j0 += block) {
      const std::size_t B = std::min(block, m - j0);
      c.assign(B, kNegInf);
      for (std::size_t i = 0; i < N; ++i) {
        if (log_w[i] == kNegInf) continue;
        for (std::size_t b = 0; b < B; ++b)
          for (std::size_t u = 0; u < L; ++u) c[b] = std::max(c[b], log_w[i] + log_term(i, u, j0 + b));
      }
      e.assign(N * B, 0.0);
      sum_we.assign(B, 0.0);
      for (std::size_t i = 0; i < N; ++i) {
        if (log_w[i] == kNegInf) continue;
        double* row = e.data() + i * B;
        for (std::size_t b = 0; b < B; ++b) {
          if (c[b] == kNegInf) continue;
          double we = 0.0;
          for (std::size_t u = 0; u < L; ++u) {
            // Below e^-700 of the largest weighted term a term is negligible in every sum: skip its exp.
            const double log_ratio = log_w[i] + log_term(i, u, j0 + b) - c[b];
            if (log_ratio > -700.0) we += std::exp(log_ratio);
          }
          row[b] = we;
          sum_we[b] += we;
        }
      }
      // r_j = 1 / (kappa exp(-c_j) / p_D + sum_i e_ij), with the clutter term from the log
      // domain (adding logs would lose sum_i w_i e_ij to rounding when c_j is huge).
      r.assign(B, 0.0);
      for (std::size_t b = 0; b < B; ++b) {
        if (!(sum_we[b] > 0.0) || c[b] == kNegInf || M.p_D == 0.0) continue;
        const double log_clutter = M.log_kappa - std::log(M.p_D) - c[b];
        const double clutter =
            log_clutter > 700.0 ? std::numeric_limits<double>::infinity() : std::exp(log_clutter);
        r[b] = 1.0 / (clutter + sum_we[b]);
      }

      // w_i <- w_i (1 - p_D) + sum_j w_i p_D g(z_j|x_i) / D_j; W_j sums the shares of z_j, and
      // the share-weighted particle sums give the extracted means.
      W.assign(B, 0.0);
      weighted_sum.setZero(M.nx, static_cast<Eigen::Index>(B));
      const auto share_of = [&](std::size_t i, std::size_t b) { return e[i * B + b] * r[b]; };
      for (std::size_t i = 0; i < N; ++i) {
        double w = w_updated[i];
        for (std::size_t b = 0; b < B; ++b) {
          const double share = share_of(i, b);
          if (share == 0.0) continue;
          w += share;
          W[b] += share;
          weighted_sum.col(static_cast<Eigen::Index>(b)) +=
              share * particles_.x.col(static_cast<Eigen::Index>(i));
        }
        w_updated[i] = w;
      }

      // Extraction (Ristic, Clark & Vo 2010): W_j above the threshold gives the mean of the
      // particles weighted by their share of W_j; its label is the label with the largest share.
      for (std::size_t b = 0; b < B; ++b) {
        if (!(W[b] > M.extraction_threshold)) continue;
        label_share.clear();
        for (std::size_t i = 0; i < N; ++i) {
          const double share = share_of(i, b);
          if (share > 0.0) label_share[particles_.label[i]] += share;
        }
        Label best = kNoLabel;
        double best_share = -1.0;
        for (const auto& [label, share] : label_share)
          if (share > best_share || (share == best_share && label < best)) {
            best = label;
            best_share = share;
          }
        TargetEstimate est;
        est.x = weighted_sum.col(static_cast<Eigen::Index>(b)) / W[b];
        est.label = best;
        est.w = W[b];
        const auto q = static_cast<std::ptrdiff_t>(estimates_.size());
        estimates_.push_back(std::move(est));
        if (best == kNoLabel) continue;
        // Ties go to the heavier estimate, then to the earlier: the order in which
        // distinguish_estimate_labels lets them keep the label.
        for (std::size_t i = 0; i < N; ++i) {
          if (particles_.label[i] != best) continue;
          const double share = share_of(i, b);
          const std::ptrdiff_t held = best_estimate_[i];
          if (share > 0.0 &&
              (held < 0 || share > best_share_[i] ||
               (share == best_share_[i] && W[b] > estimates_[static_cast<std::size_t>(held)].w))) {
            best_estimate_[i] = q;
            best_share_[i] = share;
          }
        }
      }
    }
    distinguish_estimate_labels();
    particles_.w = std::move(w_updated);
  }

  // One cluster can explain two measurements, so two estimates can take one label. The heaviest
  // (ties: the first) keeps it; each other takes a fresh label, and so do the particles of that
  // label whose largest share among the estimates holding it went to that estimate
  // (best_estimate_), so the new label stays with its part of the cluster when it is resampled
  // (ALGORITHMS.md section 5, decision on labels). The estimates of one scan then carry distinct
  // labels.
  void distinguish_estimate_labels() {
    const std::size_t E = estimates_.size();
    std::vector<std::size_t> by_label(E);
    for (std::size_t q = 0; q < E; ++q) by_label[q] = q;
    std::sort(by_label.begin(), by_label.end(), [&](std::size_t a, std::size_t b) {
      const TargetEstimate &x = estimates_[a], &y = estimates_[b];
      if (x.label != y.label) return x.label < y.label;
      return x.w > y.w || (x.w == y.w && a < b);  // the label's keeper first
    });
    bool renamed = false;
    for (std::size_t first = 0; first < E;) {
      std::size_t last = first + 1;
      while (last < E && estimates_[by_label[last]].label == estimates_[by_label[first]].label) ++last;
      if (last - first > 1 && estimates_[by_label[first]].label != kNoLabel) {
        for (std::size_t g = first + 1; g < last; ++g) estimates_[by_label[g]].label = next_label_++;
        renamed = true;
      }
      first = last;
    }
    if (!renamed) return;
    for (std::size_t i = 0; i < particles_.size(); ++i)
      if (best_estimate_[i] >= 0)
        particles_.label[i] = estimates_[static_cast<std::size_t>(best_estimate_[i])].label;
  }

  // Section 5 resample: systematic, to min(ceil(rho W), N_max) particles of weight W / N.
  void reduce() override {
    const Model& M = *model_;
    const double W = total_mass();
    if (!(W > 0.0) || !std::isfinite(W)) {
      particles_.resize(M.nx, 0);
      return;
    }
    // ceil(rho W), ignoring rounding error in W (a mass of 1 + 1e-15 keeps rho particles).
    const double rho_W = static_cast<double>(M.rho) * W;
    const double wanted =
        std::min(static_cast<double>(M.max_particles), std::ceil(rho_W - 1e-9 * std::max(1.0, rho_W)));
    const auto n_out = static_cast<std::size_t>(std::max(1.0, wanted));
    const std::size_t N = particles_.size();
    Particles<NX> out;
    out.resize(M.nx, n_out);
    const double step = W / static_cast<double>(n_out);
    const double start = uniform01(rng_) * step;
    std::size_t i = 0;
    double cumulative = particles_.w[0];
    for (std::size_t n = 0; n < n_out; ++n) {
      const double position = start + static_cast<double>(n) * step;
      while (position >= cumulative && i + 1 < N) cumulative += particles_.w[++i];
      out.x.col(static_cast<Eigen::Index>(n)) = particles_.x.col(static_cast<Eigen::Index>(i));
      out.w[n] = step;
      out.label[n] = particles_.label[i];
    }
    particles_ = std::move(out);
  }

  std::vector<TargetEstimate> extract() const override { return estimates_; }
  double expected_target_count() const override { return total_mass(); }
  std::size_t size() const override { return particles_.size(); }
  std::unique_ptr<PhdFilter> clone() const override { return std::make_unique<SmcFilter>(*this); }

  ParticleSet particles() const override {
    ParticleSet out;
    out.x = particles_.x;
    out.w = particles_.w;
    out.label = particles_.label;
    return out;
  }

  void set_particles(const ParticleSet& p) override {
    const Model& M = *model_;
    if (p.x.rows() != M.nx || static_cast<std::size_t>(p.x.cols()) != p.w.size())
      throw InvalidArgument("set_particles: expected " + std::to_string(M.nx) + " x N states and N weights");
    if (!p.label.empty() && p.label.size() != p.w.size())
      throw InvalidArgument("set_particles: labels must be empty or one per particle");
    if (!p.x.allFinite()) throw InvalidArgument("set_particles: states must be finite");
    for (double w : p.w)
      if (!(w >= 0.0) || !std::isfinite(w))
        throw InvalidArgument("set_particles: weights must be finite and >= 0");
    particles_.x = p.x;
    particles_.w = p.w;
    particles_.label = p.label.empty() ? std::vector<Label>(p.w.size(), kNoLabel) : p.label;
    for (Label l : particles_.label) next_label_ = std::max(next_label_, l + 1);
    births_pending_ = false;
    estimates_.clear();
  }

 private:
  double total_mass() const {
    double total = 0.0;
    for (double w : particles_.w) total += w;
    return total;
  }

  std::shared_ptr<const Model> model_;
  Rng rng_;
  Particles<NX> particles_;
  Label next_label_ = 1;
  bool births_pending_ = false;
  std::vector<TargetEstimate> estimates_;
  // Per particle, in the last update: see its extraction.
  std::vector<std::ptrdiff_t> best_estimate_;
  std::vector<double> best_share_;
  static constexpr std::size_t kBlockEntries = std::size_t{1} << 22;  // 32 MB of likelihood ratios
};

template <int NX, int NZ>
ParticleSet draw_births_as_set(const TrackingModel& model, const MeasurementSet& Z, Rng& rng) {
  const SmcModel<NX, NZ> m(model);
  require_valid_measurements(Z, m.nz, "draw_birth_particles");
  Eigen::Matrix<double, NZ, Eigen::Dynamic> columns(m.nz, Z.cols());
  if (Z.cols() > 0) columns = Z;
  Particles<NX> out;
  out.x.resize(m.nx, 0);
  draw_births<NX, NZ>(m, columns, rng, 1, out);
  ParticleSet set;
  set.x = out.x;
  set.w = std::move(out.w);
  set.label = std::move(out.label);
  return set;
}

bool fixed_4_2(const TrackingModel& model) {
  return model.state_dim() == 4 && model.measurement_dim() == 2;
}

}  // namespace

std::unique_ptr<SmcPhdFilter> make_smc_phd_filter(const TrackingModel& model) {
  if (fixed_4_2(model)) return std::make_unique<SmcFilter<4, 2>>(model);
  return std::make_unique<SmcFilter<Eigen::Dynamic, Eigen::Dynamic>>(model);
}

ParticleSet draw_birth_particles(const TrackingModel& model, const MeasurementSet& Z, Rng& rng) {
  if (fixed_4_2(model)) return draw_births_as_set<4, 2>(model, Z, rng);
  return draw_births_as_set<Eigen::Dynamic, Eigen::Dynamic>(model, Z, rng);
}

}  // namespace imfphd
