#pragma once
// The Gaussian-mixture PHD engine shared by GM-PHD, the exact mixture-likelihood GM-PHD and
// IMF-GM-PHD (ALGORITHMS.md sections 2-4). Predict, gate, reduce and extract are common; the
// filters differ only in how an update combines the per-model scores:
//  - kMixture: every (component, measurement, model) becomes a component, normalised over all
//    of them (section 4); with one noise model this is the classic GM-PHD update (section 2);
//  - kImf: one GM-PHD update per model, normalised per model, fused per (component,
//    measurement) with model probabilities computed in the log domain (section 3).
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <vector>

#include "imfphd/filters/estimate.hpp"
#include "imfphd/filters/gating.hpp"
#include "imfphd/filters/gm_model.hpp"
#include "imfphd/filters/parallel_for.hpp"
#include "imfphd/reduction/reduction.hpp"

namespace imfphd {

enum class GmUpdateRule { kMixture, kImf };

// Streaming log-sum-exp: the PHD normaliser kappa + p_D sum w q accumulated in the log domain.
class LogSumAccumulator {
 public:
  explicit LogSumAccumulator(double log_first = -std::numeric_limits<double>::infinity())
      : peak_(log_first), sum_(std::isfinite(log_first) ? 1.0 : 0.0) {}
  void add(double log_term) {
    if (!(log_term > -std::numeric_limits<double>::infinity())) return;
    if (log_term <= peak_) {
      sum_ += std::exp(log_term - peak_);
    } else {
      sum_ = sum_ * std::exp(peak_ - log_term) + 1.0;
      peak_ = log_term;
    }
  }
  double value() const {
    return sum_ > 0.0 ? peak_ + std::log(sum_) : -std::numeric_limits<double>::infinity();
  }

 private:
  double peak_;
  double sum_;
};

template <int NX, int NZ>
class GmPhdEngine {
 public:
  using Component = GmComponent<NX>;
  using Model = GmModel<NX, NZ>;

  GmPhdEngine(Model model, GmUpdateRule rule) : model_(std::move(model)), rule_(rule) {
    for (const auto& n : model_.noise) log_delta_.push_back(std::log(n.delta));
  }

  const Model& model() const { return model_; }
  GmUpdateRule rule() const { return rule_; }
  std::vector<Component>& components() { return components_; }
  const std::vector<Component>& components() const { return components_; }
  Label next_label() const { return next_label_; }
  void set_next_label(Label label) { next_label_ = label; }

  // Carries per-model moments between scans only for IMF under a non-default transition matrix.
  bool tracks_models() const { return rule_ == GmUpdateRule::kImf && !model_.default_transition; }

  // Survival, spawning and birth (section 2 "Predict"; section 3 steps 1-3 for IMF).
  void predict() {
    std::vector<Component> predicted;
    predicted.reserve(components_.size() * (1 + model_.spawns.size()) + model_.births.size());
    for (auto& c : components_) {
      if (tracks_models()) interact(c);
      for (const auto& s : model_.spawns) predicted.push_back(spawn(c, s));
      c.w *= model_.p_S;
      kalman_predict<NX>(c.m, c.P, model_.F, model_.Q);
      for (auto& mu : c.models) kalman_predict<NX>(mu.m, mu.P, model_.F, model_.Q);
      predicted.push_back(std::move(c));
    }
    for (const auto& b : model_.births) {
      Component c = b;
      c.label = next_label_++;
      if (tracks_models()) interact(c);
      predicted.push_back(std::move(c));
    }
    components_ = std::move(predicted);
  }

  // The scan's update: missed-detection terms followed by the gated detection terms. Terms, gating
  // and the updated components are computed per component in chunks (threads); each chunk writes
  // its own slot and the slots are joined in order, so the result does not depend on the threads.
  void update(const MeasurementColumns<NZ>& Z) {
    const std::size_t L = model_.noise.size();
    const std::size_t J = components_.size();
    std::vector<UpdateTerms<NX, NZ>> terms(J * L);
    const auto moments = [&](std::size_t j, std::size_t u) -> std::pair<const StateVector<NX>&, const StateCovariance<NX>&> {
      const auto& c = components_[j];
      if (c.models.empty()) return {c.m, c.P};
      return {c.models[u].m, c.models[u].P};
    };
    parallel_chunks(J, chunk_count(J, model_.threads), [&](std::size_t, std::size_t first, std::size_t last) {
      for (std::size_t j = first; j < last; ++j)
        for (std::size_t u = 0; u < L; ++u) {
          const auto& n = model_.noise[u];
          const auto [m, P] = moments(j, u);
          terms[j * L + u] = kalman_innovation_terms<NX, NZ>(m, P, model_.H, n.mu, n.R);
        }
    });
    const GatedPairs pairs = model_.brute_force
                                 ? gate_brute_force<NX, NZ>(terms, L, Z, model_.gate_threshold)
                                 : gate_indexed<NX, NZ>(terms, L, Z, model_.gate_threshold, model_.threads);
    // Gains and posterior covariances only where a measurement gated.
    parallel_chunks(J, chunk_count(J, model_.threads), [&](std::size_t, std::size_t first, std::size_t last) {
      for (std::size_t j = first; j < last; ++j) {
        if (pairs.offsets[j] == pairs.offsets[j + 1]) continue;
        for (std::size_t u = 0; u < L; ++u) {
          const auto [m, P] = moments(j, u);
          kalman_gain_terms<NX, NZ>(terms[j * L + u], P, model_.H, model_.noise[u].R);
        }
      }
    });
    if (rule_ == GmUpdateRule::kImf)
      update_imf(Z, terms, pairs);
    else
      update_mixture(Z, terms, pairs);
  }

  void reduce() {
    if (model_.brute_force)
      reduce_brute_force(components_, model_.reduction);
    else
      reduce_bucketed(components_, model_.reduction, model_.merge_axes[0], model_.merge_axes[1]);
  }

  // Every component with w above the threshold gives round(w) copies of its mean (Vo & Ma).
  std::vector<TargetEstimate> extract() const {
    std::vector<TargetEstimate> out;
    for (const auto& c : components_) {
      if (!(c.w > model_.extraction_threshold)) continue;
      const auto copies = std::max<long>(1, std::lround(c.w));
      for (long n = 0; n < copies; ++n) out.push_back({Vector(c.m), c.label, c.w});
    }
    return out;
  }

  double total_mass() const {
    double total = 0.0;
    for (const auto& c : components_) total += c.w;
    return total;
  }

 private:
  // Section 3 step 2: c_u = sum_l P~_lu theta_l, mixed moments m^u, P^u; models[u].theta := c_u.
  void interact(Component& c) const {
    const std::size_t L = model_.noise.size();
    if (c.models.empty()) {
      c.models.resize(L);
      for (std::size_t l = 0; l < L; ++l) c.models[l] = {model_.noise[l].delta, c.m, c.P};
    }
    std::vector<ModelMoments<NX>> mixed(L);
    for (std::size_t u = 0; u < L; ++u) {
      double c_u = 0.0;
      for (std::size_t l = 0; l < L; ++l)
        c_u +=
            model_.transition(static_cast<Eigen::Index>(l), static_cast<Eigen::Index>(u)) * c.models[l].theta;
      auto& out = mixed[u];
      out.theta = c_u;
      out.m = StateVector<NX>::Zero(c.m.size());
      out.P = StateCovariance<NX>::Zero(c.P.rows(), c.P.cols());
      if (!(c_u > 0.0)) {
        out.m = c.m;
        out.P = c.P;
        continue;
      }
      for (std::size_t l = 0; l < L; ++l)
        out.m += model_.transition(static_cast<Eigen::Index>(l), static_cast<Eigen::Index>(u)) *
                 c.models[l].theta / c_u * c.models[l].m;
      for (std::size_t l = 0; l < L; ++l) {
        const double a = model_.transition(static_cast<Eigen::Index>(l), static_cast<Eigen::Index>(u)) *
                         c.models[l].theta / c_u;
        const StateVector<NX> d = c.models[l].m - out.m;
        out.P += a * (c.models[l].P + d * d.transpose());
      }
      symmetrize(out.P);
    }
    c.models = std::move(mixed);
  }

  Component spawn(const Component& parent, const SpawnTerm<NX>& s) {
    Component c;
    c.w = parent.w * s.w;
    c.m = s.F * parent.m + s.d;
    c.P = s.Q + s.F * parent.P * s.F.transpose();
    symmetrize(c.P);
    c.label = next_label_++;
    for (const auto& mu : parent.models) {
      ModelMoments<NX> out{mu.theta, s.F * mu.m + s.d, s.Q + s.F * mu.P * s.F.transpose()};
      symmetrize(out.P);
      c.models.push_back(std::move(out));
    }
    return c;
  }

  // Prior model probability c_u of component c (section 3, steps 2 and 4).
  double log_prior_model(const Component& c, std::size_t u) const {
    return c.models.empty() ? log_delta_[u] : std::log(c.models[u].theta);
  }

  // Per-measurement normalisers kappa + p_D sum w q, accumulated for every measurement in the
  // order (component, model) as the serial loop over the pairs would: each measurement's pairs are
  // gathered in component order (a counting sort), and the measurements run in parallel.
  template <class LogTerm>
  std::vector<double> log_normalisers(std::size_t M, std::size_t slots, const GatedPairs& pairs,
                                      LogTerm&& log_term) const {
    const std::size_t J = components_.size();
    const std::size_t P = pairs.pair_count();
    std::vector<std::size_t> start(M + 1, 0);
    for (std::size_t p = 0; p < P; ++p) ++start[pairs.z[p] + 1];
    for (std::size_t i = 0; i < M; ++i) start[i + 1] += start[i];
    std::vector<std::uint32_t> owner(P), pair_of(P);
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t j = 0; j < J; ++j)
      for (std::size_t p = pairs.offsets[j]; p < pairs.offsets[j + 1]; ++p) {
        const std::size_t k = fill[pairs.z[p]]++;
        owner[k] = static_cast<std::uint32_t>(j);
        pair_of[k] = static_cast<std::uint32_t>(p);
      }
    const double log_kappa = std::log(model_.kappa);
    std::vector<double> out(M * slots);
    parallel_chunks(M, chunk_count(M, model_.threads, 256),
                    [&](std::size_t, std::size_t first, std::size_t last) {
                      std::vector<LogSumAccumulator> acc(slots, LogSumAccumulator(log_kappa));
                      for (std::size_t i = first; i < last; ++i) {
                        std::fill(acc.begin(), acc.end(), LogSumAccumulator(log_kappa));
                        for (std::size_t k = start[i]; k < start[i + 1]; ++k)
                          log_term(owner[k], pair_of[k], acc.data());
                        for (std::size_t s2 = 0; s2 < slots; ++s2) out[i * slots + s2] = acc[s2].value();
                      }
                    });
    return out;
  }

  // log(p_D w_j) of every predicted component: the detection terms' common factor.
  std::vector<double> detection_log_weights() const {
    const double log_pD = std::log(model_.p_D);
    std::vector<double> log_w(components_.size());
    for (std::size_t j = 0; j < components_.size(); ++j) log_w[j] = log_pD + std::log(components_[j].w);
    return log_w;
  }

  // Section 4 (and section 2 when L = 1).
  void update_mixture(const MeasurementColumns<NZ>& Z, const std::vector<UpdateTerms<NX, NZ>>& terms,
                      const GatedPairs& pairs) {
    const std::size_t L = model_.noise.size();
    const std::size_t J = components_.size();
    const auto M = static_cast<std::size_t>(Z.cols());
    const std::vector<double> log_w = detection_log_weights();
    const std::vector<double> log_denominator =
        log_normalisers(M, 1, pairs, [&](std::size_t j, std::size_t p, LogSumAccumulator* acc) {
          for (std::size_t u = 0; u < L; ++u) acc[0].add(log_w[j] + log_delta_[u] + pairs.log_q_of(p)[u]);
        });

    const std::size_t chunks = chunk_count(J, model_.threads);
    std::vector<std::vector<Component>> parts(chunks);
    parallel_chunks(J, chunks, [&](std::size_t part, std::size_t first, std::size_t last) {
      auto& out_part = parts[part];
      out_part.reserve((pairs.offsets[last] - pairs.offsets[first]) * L);
      for (std::size_t j = first; j < last; ++j) {
        const Component& c = components_[j];
        for (std::size_t p = pairs.offsets[j]; p < pairs.offsets[j + 1]; ++p) {
          const MeasurementVector<NZ> z = Z.col(pairs.z[p]);
          for (std::size_t u = 0; u < L; ++u) {
            const auto& t = terms[j * L + u];
            if (!t.valid) continue;
            Component out;
            out.w = std::exp(log_w[j] + log_delta_[u] + pairs.log_q_of(p)[u] - log_denominator[pairs.z[p]]);
            out.m = c.m + t.K * (z - t.eta);
            out.P = t.P_post;
            out.label = c.label;
            out_part.push_back(std::move(out));
          }
        }
      }
    });
    std::size_t total = J;
    for (const auto& part : parts) total += part.size();
    std::vector<Component> updated;
    updated.reserve(total);
    for (const auto& c : components_) {
      Component missed = c;
      missed.w *= 1.0 - model_.p_D;
      updated.push_back(std::move(missed));
    }
    for (auto& part : parts) std::move(part.begin(), part.end(), std::back_inserter(updated));
    components_ = std::move(updated);
  }

  // Section 3 steps 3-5.
  void update_imf(const MeasurementColumns<NZ>& Z, const std::vector<UpdateTerms<NX, NZ>>& terms,
                  const GatedPairs& pairs) {
    const std::size_t L = model_.noise.size();
    const std::size_t J = components_.size();
    const auto M = static_cast<std::size_t>(Z.cols());
    const std::vector<double> log_w = detection_log_weights();
    // Per-model normalisers kappa + p_D sum_t w_t q^u_t(z), indexed [z * L + u].
    const std::vector<double> log_denominator =
        log_normalisers(M, L, pairs, [&](std::size_t j, std::size_t p, LogSumAccumulator* acc) {
          for (std::size_t u = 0; u < L; ++u) acc[u].add(log_w[j] + pairs.log_q_of(p)[u]);
        });

    const std::size_t chunks = chunk_count(J, model_.threads);
    std::vector<std::vector<Component>> parts(chunks);
    parallel_chunks(J, chunks, [&](std::size_t part, std::size_t first, std::size_t last) {
      auto& out_part = parts[part];
      out_part.reserve(pairs.offsets[last] - pairs.offsets[first]);
      std::vector<double> log_theta(L), theta(L), w_u(L);
      std::vector<StateVector<NX>> m_u(L);
      for (std::size_t j = first; j < last; ++j) {
        const Component& c = components_[j];
        for (std::size_t p = pairs.offsets[j]; p < pairs.offsets[j + 1]; ++p) {
          const std::size_t zi = pairs.z[p];
          const MeasurementVector<NZ> z = Z.col(static_cast<Eigen::Index>(zi));
          const double* log_q = pairs.log_q_of(p);
          // Model likelihoods Lambda^u = c_u N(z; eta^u, S^u), normalised in the log domain.
          // A model whose innovation covariance failed contributes nothing (theta^u = 0).
          for (std::size_t u = 0; u < L; ++u)
            log_theta[u] = terms[j * L + u].valid ? log_prior_model(c, u) + log_q[u]
                                                  : -std::numeric_limits<double>::infinity();
          const double log_total = log_sum_exp(log_theta.data(), L);
          if (!std::isfinite(log_total)) continue;
          Component out;
          out.label = c.label;
          out.w = 0.0;
          out.m = StateVector<NX>::Zero(c.m.size());
          for (std::size_t u = 0; u < L; ++u) {
            const auto& t = terms[j * L + u];
            log_theta[u] -= log_total;
            w_u[u] = std::exp(log_w[j] + log_q[u] - log_denominator[zi * L + u]);
            const StateVector<NX>& prior = c.models.empty() ? c.m : c.models[u].m;
            m_u[u] = t.valid ? StateVector<NX>(prior + t.K * (z - t.eta)) : prior;
            theta[u] = std::exp(log_theta[u]);
            out.w += theta[u] * w_u[u];
            out.m += theta[u] * m_u[u];
          }
          out.P = StateCovariance<NX>::Zero(c.P.rows(), c.P.cols());
          for (std::size_t u = 0; u < L; ++u) {
            if (theta[u] == 0.0) continue;
            const StateVector<NX> d = m_u[u] - out.m;
            out.P += theta[u] * (terms[j * L + u].P_post + d * d.transpose());
          }
          symmetrize(out.P);
          if (tracks_models()) {
            out.models.resize(L);
            for (std::size_t u = 0; u < L; ++u)
              out.models[u] = {theta[u], m_u[u], terms[j * L + u].valid ? terms[j * L + u].P_post : c.models[u].P};
          }
          out_part.push_back(std::move(out));
        }
      }
    });
    std::size_t total = J;
    for (const auto& part : parts) total += part.size();
    std::vector<Component> updated;
    updated.reserve(total);
    for (const auto& c : components_) updated.push_back(missed_detection(c));
    for (auto& part : parts) std::move(part.begin(), part.end(), std::back_inserter(updated));
    components_ = std::move(updated);
  }

  // Missed detection under IMF: theta^u = c_u, so the fused weight is (1 - p_D) w and the fused
  // moments are the c-weighted mixture of the model-conditioned ones.
  Component missed_detection(const Component& c) const {
    Component out = c;
    out.w *= 1.0 - model_.p_D;
    if (c.models.empty()) return out;
    out.m = StateVector<NX>::Zero(c.m.size());
    double total = 0.0;
    for (const auto& mu : c.models) {
      out.m += mu.theta * mu.m;
      total += mu.theta;
    }
    out.m /= total;
    out.P = StateCovariance<NX>::Zero(c.P.rows(), c.P.cols());
    for (auto& mu : out.models) {
      const StateVector<NX> d = mu.m - out.m;
      out.P += mu.theta / total * (mu.P + d * d.transpose());
    }
    symmetrize(out.P);
    return out;
  }

  Model model_;
  GmUpdateRule rule_;
  std::vector<double> log_delta_;
  std::vector<Component> components_;
  Label next_label_ = 1;
};

}  // namespace imfphd
