#include "imfphd/noise/mixture_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "imfphd/core/error.hpp"
#include "imfphd/gaussian/gaussian.hpp"
#include "imfphd/gaussian/random.hpp"

namespace imfphd {

namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();
// M-steps each restart gets before the most likely one is run on to convergence.
constexpr std::size_t kScreeningIterations = 20;

// What every EM run shares: the samples (N x d, so each coordinate is a contiguous column and the
// steps below are vectorised passes over N), the floor and the spread used to re-seed.
struct FitData {
  Matrix X;
  Eigen::Index d = 0;
  Eigen::Index N = 0;
  Vector floor;   // per axis, absolute: covariance_floor times the axis's variance
  Matrix spread;  // overall covariance (second moment about 0 under zero_mean), floored
  bool zero_mean = false;
};

// Parameters of one run, with each R_l's Cholesky factor kept for the next E-step.
struct Params {
  std::vector<double> delta;
  std::vector<Vector> mu;
  std::vector<Matrix> R;
  std::vector<Matrix> whiten;  // inverse of R_l's lower Cholesky factor
  std::vector<double> log_det;

  std::size_t size() const { return delta.size(); }
};

// One EM run between steps: parameters, the E-step that goes with them, and its bookkeeping.
struct Run {
  Params params;
  Matrix resp;
  Vector log_p;
  double log_likelihood = kNegInf;
  std::size_t reseeds_left = 0;
  std::size_t iterations = 0;
  bool converged = false;
};

// Stores R (after symmetrising and adding diag(floor)) and its factor. R + diag(floor) is SPD in exact
// arithmetic; the growing jitter only guards against round-off in extreme data.
void set_covariance(Params& params, std::size_t l, Matrix R, const Vector& floor) {
  symmetrize(R);
  const Eigen::Index d = R.rows();
  double jitter = 1.0;
  for (int attempt = 0; attempt < 30; ++attempt, jitter *= 10.0) {
    Matrix candidate = R;
    candidate.diagonal() += jitter * floor;
    const Eigen::LLT<Matrix> llt(candidate);
    if (llt.info() == Eigen::Success) {
      const Matrix L = llt.matrixL();
      params.log_det[l] = 2.0 * L.diagonal().array().log().sum();
      params.whiten[l] = L.triangularView<Eigen::Lower>().solve(Matrix::Identity(d, d));
      params.R[l] = std::move(candidate);
      return;
    }
  }
  throw InvalidArgument(
      "fit_mixture: a fitted covariance could not be made positive definite (axes whose spreads differ by "
      "more than a double's range, near 1e150 apart?)");
}

void resize(Params& params, std::size_t L) {
  params.delta.assign(L, 0.0);
  params.mu.assign(L, Vector());
  params.R.assign(L, Matrix());
  params.whiten.assign(L, Matrix());
  params.log_det.assign(L, 0.0);
}

void erase_component(Params& params, std::size_t l) {
  const auto at = static_cast<std::ptrdiff_t>(l);
  params.delta.erase(params.delta.begin() + at);
  params.mu.erase(params.mu.begin() + at);
  params.R.erase(params.R.begin() + at);
  params.whiten.erase(params.whiten.begin() + at);
  params.log_det.erase(params.log_det.begin() + at);
}

// E-step: r_nl = delta_l N(x_n; mu_l, R_l) / p(x_n), formed in the log domain (log-sum-exp over l).
// Returns the log-likelihood; log_p(n) = log p(x_n).
double e_step(const FitData& data, const Params& params, Matrix& resp, Vector& log_p) {
  const auto L = static_cast<Eigen::Index>(params.size());
  const Eigen::Index d = data.d;
  resp.resize(data.N, L);
  const double half_d_log_2pi = 0.5 * static_cast<double>(d) * kLogTwoPi;
  Eigen::ArrayXd white(data.N), maha(data.N);
  for (Eigen::Index l = 0; l < L; ++l) {
    const auto ul = static_cast<std::size_t>(l);
    const Matrix& W = params.whiten[ul];
    const Vector c = W * params.mu[ul];
    // Mahalanobis distance |W (x - mu)|^2, one whitened coordinate at a time.
    maha.setZero();
    for (Eigen::Index i = 0; i < d; ++i) {
      white = -c[i] + W(i, 0) * data.X.col(0).array();
      for (Eigen::Index j = 1; j <= i; ++j) white += W(i, j) * data.X.col(j).array();
      maha += white.square();
    }
    const double constant = std::log(params.delta[ul]) - half_d_log_2pi - 0.5 * params.log_det[ul];
    resp.col(l) = (constant - 0.5 * maha).matrix();
  }
  Eigen::ArrayXd row_max = resp.col(0).array();
  for (Eigen::Index l = 1; l < L; ++l) row_max = row_max.max(resp.col(l).array());
  Eigen::ArrayXd row_sum = Eigen::ArrayXd::Zero(data.N);
  for (Eigen::Index l = 0; l < L; ++l) {
    // exp(-700) ~ 1e-304 is already nothing next to the largest term (which is 1); the clamp keeps
    // exp off libm's slow underflow path.
    resp.col(l) = (resp.col(l).array() - row_max).max(-700.0).exp().matrix();
    row_sum += resp.col(l).array();
  }
  log_p = (row_max + row_sum.log()).matrix();
  const Eigen::ArrayXd inverse_sum = row_sum.inverse();
  for (Eigen::Index l = 0; l < L; ++l) resp.col(l).array() *= inverse_sum;
  return log_p.sum();
}

// M-step from responsibilities. A component whose support sum_n r_nl falls below d + 1 (too few
// points for a full covariance) is re-seeded at the worst-explained sample not yet used, with the
// overall spread, while `reseeds_left` lasts; after that it is dropped. `badness` ranks samples
// (larger = worse explained). Returns true when the component set was changed by a re-seed or drop.
bool m_step(const FitData& data, const Matrix& resp, Vector badness, Params& params,
            std::size_t& reseeds_left) {
  const auto L = static_cast<std::size_t>(resp.cols());
  const Eigen::Index d = data.d;
  resize(params, L);
  const double min_support = static_cast<double>(d + 1);
  const double N = static_cast<double>(data.N);
  std::vector<std::size_t> collapsed;
  Matrix centred(data.N, d);
  Eigen::ArrayXd weighted(data.N);
  for (std::size_t l = 0; l < L; ++l) {
    const auto r = resp.col(static_cast<Eigen::Index>(l));
    const double Nl = r.sum();
    if (!(Nl >= min_support)) {
      collapsed.push_back(l);
      continue;
    }
    params.delta[l] = Nl / N;
    Vector mu = Vector::Zero(d);
    if (!data.zero_mean)
      for (Eigen::Index i = 0; i < d; ++i) mu[i] = r.dot(data.X.col(i)) / Nl;
    // R_l = sum r (x - mu)(x - mu)' / N_l, about mu_l = 0 under zero_mean.
    Matrix R(d, d);
    for (Eigen::Index i = 0; i < d; ++i) centred.col(i).array() = data.X.col(i).array() - mu[i];
    for (Eigen::Index i = 0; i < d; ++i) {
      weighted = r.array() * centred.col(i).array();
      for (Eigen::Index j = 0; j <= i; ++j)
        R(i, j) = R(j, i) = (weighted * centred.col(j).array()).sum() / Nl;
    }
    params.mu[l] = std::move(mu);
    set_covariance(params, l, std::move(R), data.floor);
  }
  if (collapsed.empty()) return false;
  std::vector<std::size_t> dropped;
  for (const std::size_t l : collapsed) {
    if (reseeds_left == 0) {
      dropped.push_back(l);
      continue;
    }
    --reseeds_left;
    Eigen::Index worst = 0;
    badness.maxCoeff(&worst);
    badness[worst] = kNegInf;  // the next re-seed in this step takes another sample
    params.delta[l] = 1.0 / static_cast<double>(L);
    params.mu[l] = data.zero_mean ? Vector::Zero(data.d) : Vector(data.X.row(worst).transpose());
    set_covariance(params, l, data.spread, data.floor);
  }
  for (auto it = dropped.rbegin(); it != dropped.rend(); ++it) erase_component(params, *it);
  if (params.size() == 0)  // the samples' support is too small for even one component
    throw InvalidArgument("fit_mixture: every component lost its support (sum of responsibilities < d + 1)");
  double total = 0.0;
  for (const double w : params.delta) total += w;
  for (double& w : params.delta) w /= total;
  return true;
}

// k-means++ seeding (centres drawn with probability proportional to the squared distance to the
// nearest centre chosen so far), then a hard assignment of every sample to its nearest centre.
// `badness` receives each sample's squared distance to its centre.
Matrix kmeanspp_assignment(const FitData& data, std::size_t L, Rng& rng, Vector& badness) {
  const Eigen::Index N = data.N;
  auto pick_uniform = [&]() {
    return std::min(static_cast<Eigen::Index>(uniform01(rng) * static_cast<double>(N)), N - 1);
  };
  auto squared_distance_to = [&](Eigen::Index centre) {
    Eigen::ArrayXd D = Eigen::ArrayXd::Zero(N);
    for (Eigen::Index i = 0; i < data.d; ++i) D += (data.X.col(i).array() - data.X(centre, i)).square();
    return D;
  };
  Eigen::ArrayXd D2 = squared_distance_to(pick_uniform());
  Eigen::VectorXi nearest = Eigen::VectorXi::Zero(N);
  for (std::size_t c = 1; c < L; ++c) {
    const double total = D2.sum();
    Eigen::Index next = 0;
    if (total > 0.0) {
      const double target = uniform01(rng) * total;
      double cumulative = 0.0;
      next = N - 1;
      for (Eigen::Index n = 0; n < N; ++n) {
        cumulative += D2[n];
        if (cumulative > target && D2[n] > 0.0) {
          next = n;
          break;
        }
      }
    } else {
      next = pick_uniform();  // fewer distinct samples than centres: any will do
    }
    const Eigen::ArrayXd dist = squared_distance_to(next);
    for (Eigen::Index n = 0; n < N; ++n) {
      if (dist[n] < D2[n]) {
        D2[n] = dist[n];
        nearest[n] = static_cast<int>(c);
      }
    }
  }
  Matrix resp = Matrix::Zero(N, static_cast<Eigen::Index>(L));
  for (Eigen::Index n = 0; n < N; ++n) resp(n, nearest[n]) = 1.0;
  badness = D2.matrix();
  return resp;
}

// The change per sample: a change of units shifts logL by N d log(unit) and leaves its steps
// alone, so this is the same test in any units (relative to |logL|, the test was as many times
// looser as that shift made logL larger: samples in units of 1e-20 stopped 1.1 nats short).
bool converged_by(double previous, double current, double tolerance, Eigen::Index N) {
  return std::abs(current - previous) <= tolerance * static_cast<double>(N);
}

Run start_run(const FitData& data, std::size_t L, Rng& rng) {
  Run run;
  Vector badness;
  const Matrix initial = kmeanspp_assignment(data, L, rng, badness);
  run.reseeds_left = L;
  m_step(data, initial, badness, run.params, run.reseeds_left);
  run.log_likelihood = e_step(data, run.params, run.resp, run.log_p);
  return run;
}

// A co-centred start: every component at the samples' mean (0 under zero_mean) with equal
// weights and the overall spread scaled by factors from 10^low to 10^high. Measurement noise is
// often a scale mixture (a narrow core and wide glint or outliers about one centre), where
// k-means++ splits the samples by position and EM can stay in that split from every restart; from
// here it separates the components by spread.
Run start_co_centred(const FitData& data, std::size_t L, double low, double high) {
  Run run;
  resize(run.params, L);
  const Vector centre =
      data.zero_mean ? Vector(Vector::Zero(data.d)) : Vector(data.X.colwise().mean().transpose());
  for (std::size_t l = 0; l < L; ++l) {
    const double exponent =
        L == 1 ? 0.0 : low + (high - low) * static_cast<double>(l) / static_cast<double>(L - 1);
    run.params.delta[l] = 1.0 / static_cast<double>(L);
    run.params.mu[l] = centre;
    set_covariance(run.params, l, Matrix(data.spread * std::pow(10.0, exponent)), data.floor);
  }
  run.reseeds_left = L;
  run.log_likelihood = e_step(data, run.params, run.resp, run.log_p);
  return run;
}

void throw_if_cancelled(const std::atomic<bool>* cancel) {
  if (cancel != nullptr && cancel->load(std::memory_order_relaxed)) throw Cancelled("fit_mixture: cancelled");
}

// EM steps until converged or `limit` M-steps in all.
void advance(const FitData& data, Run& run, std::size_t limit, double tolerance,
             const std::atomic<bool>* cancel) {
  while (!run.converged && run.iterations < limit) {
    throw_if_cancelled(cancel);
    const bool changed = m_step(data, run.resp, -run.log_p, run.params, run.reseeds_left);
    ++run.iterations;
    const double next = e_step(data, run.params, run.resp, run.log_p);
    run.converged = !changed && converged_by(run.log_likelihood, next, tolerance, data.N);
    run.log_likelihood = next;
  }
}

void validate_input(const Matrix& samples, const MixtureFitOptions& options) {
  if (samples.cols() < 1)
    throw InvalidArgument("fit_mixture: samples must have at least one column (d >= 1)");
  for (Eigen::Index n = 0; n < samples.rows(); ++n)
    if (!samples.row(n).allFinite())
      throw InvalidArgument("fit_mixture: sample " + std::to_string(n + 1) + " is not finite");
  if (options.components && *options.components < 1)
    throw InvalidArgument("fit_mixture: components must be at least 1");
  if (!options.components && options.max_components < 1)
    throw InvalidArgument("fit_mixture: max_components must be at least 1");
  if (options.restarts < 1) throw InvalidArgument("fit_mixture: restarts must be at least 1");
  if (options.max_iterations < 1) throw InvalidArgument("fit_mixture: max_iterations must be at least 1");
  if (!(options.tolerance >= 0.0 && std::isfinite(options.tolerance)))
    throw InvalidArgument("fit_mixture: tolerance must be finite and >= 0");
  if (!(options.covariance_floor > 0.0 && std::isfinite(options.covariance_floor)))
    throw InvalidArgument("fit_mixture: covariance_floor must be finite and > 0");
}

// The largest L tried: the fixed L, or max_components cut to what the samples can support (BIC then
// chooses among those). Throws when even that L has fewer than L (d + 1) samples.
std::size_t largest_components(const Matrix& samples, const MixtureFitOptions& options) {
  const auto d = static_cast<std::size_t>(samples.cols());
  const auto N = static_cast<std::size_t>(samples.rows());
  const std::size_t L_max = options.components
                                ? *options.components
                                : std::max<std::size_t>(1, std::min(options.max_components, N / (d + 1)));
  if (N < L_max * (d + 1))
    throw InvalidArgument("fit_mixture: " + std::to_string(N) + " samples are too few for L = " +
                          std::to_string(L_max) + " components in d = " + std::to_string(d) +
                          " (need at least L (d + 1) = " + std::to_string(L_max * (d + 1)) + ")");
  return L_max;
}

// The mean of each column, summed in long double: no sum of finite doubles overflows it, and N
// equal samples average to themselves.
Vector column_means(const Matrix& samples) {
  Vector mean(samples.cols());
  for (Eigen::Index a = 0; a < samples.cols(); ++a) {
    long double sum = 0.0L;
    for (Eigen::Index n = 0; n < samples.rows(); ++n) sum += samples(n, a);
    mean[a] = static_cast<double>(sum / static_cast<long double>(samples.rows()));
  }
  return mean;
}

// EM's sums of squares overflow for samples beyond about 1e154 and underflow below about 1e-154. The
// fit is equivariant under scaling, so samples outside [2^-100, 2^100] in magnitude are fitted at a
// power-of-two scale (exact in floating point) and the result is scaled back. Returns the exponent e
// of the samples' scale 2^e; the fit sees the samples times 2^-e.
int scale_exponent(const Matrix& samples) {
  const double peak = samples.size() > 0 ? samples.cwiseAbs().maxCoeff() : 0.0;
  if (!(peak > 0.0) || (peak <= 0x1p100 && peak >= 0x1p-100)) return 0;
  int exponent = 0;
  std::frexp(peak, &exponent);
  return exponent;
}

// The fit of samples scaled by 2^-e, back at the samples' scale: means times 2^e, covariances times
// 2^2e, and each log-density lower by d e log 2. Throws when a covariance is then beyond double.
void scale_back(MixtureFit& fit, int exponent, Eigen::Index N, Eigen::Index d) {
  for (auto& c : fit.mixture.components) {
    // Checked at the fit's scale too: a variance that lost its digits there (an axis far below
    // another) would be scaled back into the normal range, wrong.
    if (exponent > 0 && !(c.covariance.diagonal().minCoeff() >= std::numeric_limits<double>::min()))
      throw InvalidArgument(
          "fit_mixture: the samples' spread is too small on one axis beside another: a fitted variance falls "
          "below the smallest normal double at the samples' common scale 2^" +
          std::to_string(exponent));
    c.mean *= std::ldexp(1.0, exponent);
    c.covariance *= std::ldexp(1.0, 2 * exponent);
    if (!c.mean.allFinite() || !c.covariance.allFinite())
      throw InvalidArgument(
          "fit_mixture: the samples' spread is too large: a fitted covariance exceeds the "
          "largest double (samples of magnitude 2^" +
          std::to_string(exponent) + ")");
    // A variance below the smallest normal double (samples near 1e-160 and smaller) has lost its
    // digits, or is 0: not a covariance a filter can use.
    if (!(c.covariance.diagonal().minCoeff() >= std::numeric_limits<double>::min()) ||
        !is_symmetric_positive_definite(c.covariance))
      throw InvalidArgument(
          "fit_mixture: the samples' spread is too small: a fitted variance falls below the "
          "smallest normal double (" +
          (exponent != 0
               ? "samples of magnitude 2^" + std::to_string(exponent)
               : std::string("an axis whose spread is near 1e-154 or below, or far below another's")) +
          ")");
  }
  if (exponent == 0) return;
  const double shift = static_cast<double>(N * d * exponent) * std::log(2.0);
  fit.log_likelihood -= shift;
  fit.bic += 2.0 * shift;
  for (auto& [L, bic] : fit.bic_by_components) bic += 2.0 * shift;
}

GaussianMixture to_mixture(const Params& params) {
  GaussianMixture mixture;
  for (std::size_t l = 0; l < params.size(); ++l)
    mixture.components.push_back(WeightedGaussian{params.delta[l], params.mu[l], params.R[l]});
  std::stable_sort(mixture.components.begin(), mixture.components.end(),
                   [](const WeightedGaussian& a, const WeightedGaussian& b) { return a.weight > b.weight; });
  return mixture;
}

}  // namespace

std::size_t mixture_parameter_count(std::size_t L, std::size_t d, bool zero_mean) {
  return (L - 1) + (zero_mean ? 0 : L * d) + L * d * (d + 1) / 2;
}

MixtureFit fit_mixture(const Matrix& samples, const MixtureFitOptions& options) {
  const std::size_t L_min = options.components.value_or(1);
  validate_input(samples, options);
  const std::size_t L_max = largest_components(samples, options);
  // The samples about their mean (unless the means are held at 0): EM's whitened residuals
  // W x - W mu lose the digits of x / sigma, and a sensor's offset (a bias, UTM coordinates) made
  // samples near 1e12 fit 12 nats below their optimum, and near 1e14 a core of variance 0.01 fit as 6.4.
  const Vector centre = options.zero_mean ? Vector::Zero(samples.cols()) : column_means(samples);
  const Matrix about_centre = options.zero_mean ? samples : Matrix(samples.rowwise() - centre.transpose());
  const int exponent = scale_exponent(about_centre);

  FitData data;
  // Scaled entry by entry (ldexp): 2^-e itself overflows for subnormal samples (e below -1022).
  data.X = exponent == 0
               ? about_centre
               : Matrix(about_centre.unaryExpr([exponent](double x) { return std::ldexp(x, -exponent); }));
  data.N = data.X.rows();
  data.d = data.X.cols();
  data.zero_mean = options.zero_mean;
  const double N = static_cast<double>(data.N);
  const Matrix centred = data.X.rowwise() - data.X.colwise().mean();
  const Matrix covariance = centred.transpose() * centred / N;
  // Per axis, so that an axis with a small spread (a bearing beside a range, say) is not swamped by
  // the others'; an axis without spread takes the mean variance of the others (or 1).
  const double s2 = covariance.trace() / static_cast<double>(data.d);
  data.floor.resize(data.d);
  for (Eigen::Index a = 0; a < data.d; ++a) {
    const double v = covariance(a, a);
    data.floor[a] = options.covariance_floor * (v > 0.0 ? v : (s2 > 0.0 ? s2 : 1.0));
  }
  data.spread = options.zero_mean ? Matrix(data.X.transpose() * data.X / N) : covariance;
  // No spread on any axis: a point, which no Gaussian fits (its covariance would be the floor,
  // which is then relative to nothing).
  if (!(data.spread.diagonal().maxCoeff() > 0.0))
    throw InvalidArgument("fit_mixture: the samples have no spread: all " + std::to_string(data.N) +
                          (options.zero_mean ? " are 0" : " are equal") +
                          " on every axis, and no Gaussian fits a point");

  MixtureFit best;
  best.bic = std::numeric_limits<double>::infinity();
  for (std::size_t L = L_min; L <= L_max; ++L) {
    // One component has a closed-form optimum, so restarts would repeat it.
    const std::size_t restarts = L == 1 ? 1 : options.restarts;
    // Short EM (Biernacki et al. 2003): every restart runs a few steps, and only the most likely
    // is run on to convergence; overfitted L converge slowly, so full runs would cost restarts x more.
    const std::size_t screening =
        restarts == 1 ? options.max_iterations : std::min(options.max_iterations, kScreeningIterations);
    // The k-means++ restarts, then (for L > 1) the co-centred start; ties keep the earlier.
    Run winner;
    for (std::size_t r = 0; r < restarts; ++r) {
      Rng rng(derive_seed(derive_seed(options.seed, L), r));
      throw_if_cancelled(options.cancel);
      Run run = start_run(data, L, rng);
      advance(data, run, screening, options.tolerance, options.cancel);
      if (r == 0 || run.log_likelihood > winner.log_likelihood) winner = std::move(run);
    }
    // Two ladders of spreads: 1/10 to 10 times the overall spread, and 1/1000 to 1 times, for a
    // core far narrower than a spread its outliers dominate (0.01 against about 30 in the paper's
    // noise; 0.01 against 11 in a zero-mean fit where the first ladder's EM stayed 3,570 nats
    // below the second's).
    if (L > 1)
      for (const auto& [low, high] : {std::pair{-1.0, 1.0}, std::pair{-3.0, 0.0}}) {
        Run run = start_co_centred(data, L, low, high);
        advance(data, run, screening, options.tolerance, options.cancel);
        if (run.log_likelihood > winner.log_likelihood) winner = std::move(run);
      }
    advance(data, winner, options.max_iterations, options.tolerance, options.cancel);
    const auto p =
        mixture_parameter_count(winner.params.size(), static_cast<std::size_t>(data.d), options.zero_mean);
    const double bic = -2.0 * winner.log_likelihood + static_cast<double>(p) * std::log(N);
    best.bic_by_components.emplace_back(L, bic);
    best.kept_by_components.push_back(winner.params.size());
    if (bic < best.bic) {
      best.mixture = to_mixture(winner.params);
      best.log_likelihood = winner.log_likelihood;
      best.bic = bic;
      best.iterations = winner.iterations;
      best.converged = winner.converged;
    }
  }
  scale_back(best, exponent, data.N, data.d);
  for (auto& c : best.mixture.components) c.mean += centre;
  return best;
}

}  // namespace imfphd
