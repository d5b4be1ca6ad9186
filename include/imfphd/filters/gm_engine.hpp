#pragma once
// The Gaussian-mixture PHD engine shared by GM-PHD, the exact mixture-likelihood GM-PHD and
// IMF-GM-PHD (ALGORITHMS.md sections 2-4). Predict, gate, reduce and extract are common; the
// filters differ only in how an update combines the per-model scores:
//  - kMixture: every (component, measurement, model) becomes a component, normalised over all
//    of them (section 4); with one noise model this is the classic GM-PHD update (section 2);
//  - kImf: one GM-PHD update per model, normalised per model, fused per (component,
//    measurement) with model probabilities computed in the log domain (section 3);
//  - kImfJoint: the fused terms of kImf, weighted with the joint normaliser of the whole mixture
//    likelihood (section 3b): the exact update with each pair's model terms merged at once.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "imfphd/core/buffer_reuse.hpp"
#include "imfphd/core/estimate.hpp"
#include "imfphd/core/parallel_for.hpp"
#include "imfphd/filters/gating.hpp"
#include "imfphd/filters/gm_model.hpp"
#include "imfphd/reduction/reduction.hpp"

namespace imfphd {

enum class GmUpdateRule { kMixture, kImf, kImfJoint };

// Streaming log-sum-exp: the PHD normaliser kappa + p_D sum w q accumulated in the log domain.
class LogSumAccumulator {
 public:
  explicit LogSumAccumulator(double log_first = -std::numeric_limits<double>::infinity())
      : peak_(log_first), sum_(log_first > -std::numeric_limits<double>::infinity() ? 1.0 : 0.0) {}
  // Either the term is below the peak (sum += exp(term - peak)) or it is the new peak (sum =
  // sum exp(peak - term) + 1); both exponents are -|term - peak|. Which case holds is a coin toss
  // for the terms of a scan, so the case is chosen by masks, not by a branch.
  void add(double log_term) {
    if (!(log_term > -std::numeric_limits<double>::infinity())) return;
    const bool below = log_term <= peak_;
    const double e = std::exp(-std::abs(log_term - peak_));
    sum_ = choose(below, sum_ + e, sum_ * e + 1.0);
    peak_ = choose(below, peak_, log_term);
  }
  // +inf once a term is +inf (its exp(term - peak) is NaN), -inf without terms; NaN terms are skipped.
  double value() const {
    if (peak_ == std::numeric_limits<double>::infinity()) return peak_;
    return sum_ > 0.0 ? peak_ + std::log(sum_) : -std::numeric_limits<double>::infinity();
  }

 private:
  static double choose(bool first, double a, double b) {
    const std::uint64_t mask = std::uint64_t{0} - static_cast<std::uint64_t>(first);
    return std::bit_cast<double>((std::bit_cast<std::uint64_t>(a) & mask) |
                                 (std::bit_cast<std::uint64_t>(b) & ~mask));
  }

  double peak_;
  double sum_;
};

template <int NX, int NZ>
class GmPhdEngine {
 public:
  using Component = GmComponent<NX>;
  using Model = GmModel<NX, NZ>;

  GmPhdEngine(Model model, GmUpdateRule rule)
      : model_(std::move(model)),
        rule_(rule),
        log_T_bound_(std::log(model_.reduction.prune_threshold) - 1e-9) {
    for (const auto& n : model_.noise) log_delta_.push_back(std::log(n.delta));
  }

  // A copy is the filter's state (model, mixture, labels) without the scratch buffers, which a
  // scan rebuilds: copying them cost several times a paper scan, most of it in page faults.
  GmPhdEngine(const GmPhdEngine& other)
      : model_(other.model_),
        rule_(other.rule_),
        log_T_bound_(other.log_T_bound_),
        log_delta_(other.log_delta_),
        components_(other.components_),
        next_label_(other.next_label_),
        last_updated_size_(other.last_updated_size_),
        reducer_(other.reducer_.settings()),
        pruned_(other.pruned_) {}
  GmPhdEngine& operator=(const GmPhdEngine& other) {
    if (this != &other) *this = GmPhdEngine(other);
    return *this;
  }
  GmPhdEngine(GmPhdEngine&&) noexcept = default;
  GmPhdEngine& operator=(GmPhdEngine&&) noexcept = default;
  ~GmPhdEngine() = default;

  const Model& model() const { return model_; }
  GmUpdateRule rule() const { return rule_; }
  // Handing out the mixture for change voids what update() vouched for (see pruned_).
  std::vector<Component>& components() {
    pruned_ = false;
    reported_valid_ = false;
    return components_;
  }
  const std::vector<Component>& components() const { return components_; }
  Label next_label() const { return next_label_; }
  void set_next_label(Label label) { next_label_ = label; }

  // Carries per-model moments between scans only for IMF under a non-default transition matrix.
  bool tracks_models() const { return fuses_models() && !model_.default_transition; }
  // IMF, with either normaliser: one fused term per (component, measurement).
  bool fuses_models() const { return rule_ == GmUpdateRule::kImf || rule_ == GmUpdateRule::kImfJoint; }

  // Survival, spawning and birth (section 2 "Predict"; section 3 steps 1-3 for IMF).
  void predict() {
    pruned_ = false;  // p_S may take weights below T
    reported_valid_ = false;
    const auto survive = [&](Component& c) {
      if (tracks_models()) interact(c);
      c.w *= model_.p_S;
      kalman_predict<NX>(c.m, c.P, model_.F, model_.Q);
      for (auto& mu : c.models) kalman_predict<NX>(mu.m, mu.P, model_.F, model_.Q);
    };
    if (model_.spawns.empty()) {
      // In place, in parallel: each component's prediction depends on it alone.
      const std::size_t J = components_.size();
      parallel_chunks(J, chunk_plan(J, model_.threads, 256),
                      [&](std::size_t, std::size_t first, std::size_t last) {
                        for (std::size_t j = first; j < last; ++j) survive(components_[j]);
                      });
    } else {
      next_.clear();
      next_.reserve(components_.size() * (1 + model_.spawns.size()) + model_.births.size());
      for (auto& c : components_) {
        if (tracks_models()) interact(c);
        for (const auto& s : model_.spawns) next_.push_back(spawn(c, s));
        c.w *= model_.p_S;
        kalman_predict<NX>(c.m, c.P, model_.F, model_.Q);
        for (auto& mu : c.models) kalman_predict<NX>(mu.m, mu.P, model_.F, model_.Q);
        next_.push_back(std::move(c));
      }
      components_.swap(next_);
    }
    for (const auto& b : model_.births) {
      Component c = b;
      c.label = next_label_++;
      if (tracks_models()) interact(c);
      components_.push_back(std::move(c));
    }
  }

  // The scan's update: for each predicted component its missed-detection term followed by its
  // gated detection terms. Terms below the prune threshold T are not built at all: prune, the
  // first step of reduce(), would drop them, and nothing before it reads them. Terms, gating and
  // the updated components are computed per component in chunks (threads); each chunk writes its
  // own slot and the slots are joined in order, so the result does not depend on the threads.
  void update(const MeasurementColumns<NZ>& Z) {
    const std::size_t L = model_.noise.size();
    const std::size_t J = components_.size();
    terms_.resize(J * L);
    // log(p_D w_j) of every predicted component: the detection terms' common factor.
    log_w_.resize(J);
    const double log_pD = std::log(model_.p_D);
    parallel_chunks(J, chunk_plan(J, model_.threads, 256),
                    [&](std::size_t, std::size_t first, std::size_t last) {
                      for (std::size_t j = first; j < last; ++j)
                        log_w_[j] = log_pD + std::log(components_[j].w);
                      for (std::size_t j = first; j < last; ++j)
                        for (std::size_t u = 0; u < L; ++u) {
                          const auto& n = model_.noise[u];
                          const auto [m, P] = moments(j, u);
                          if (model_.axes)
                            kalman_innovation_terms<NX, NZ>(terms_[j * L + u], m, P, *model_.axes, n.mu, n.R);
                          else
                            kalman_innovation_terms<NX, NZ>(terms_[j * L + u], m, P, model_.H, n.mu, n.R);
                        }
                    });
    if (model_.brute_force)
      gate_brute_force<NX, NZ>(terms_, L, Z, model_.gate_threshold, pairs_);
    else
      gate_indexed<NX, NZ>(terms_, L, Z, model_.gate_threshold, model_.threads, pairs_, gating_,
                           PairIndex::kSlot);
    // The columns the pairs name (pairs_.z), for the normalisers and the emit step.
    const GatedColumns gated_Z = pairs_.in_slots ? GatedColumns(gating_.slot_z.data(), Z.rows(), Z.cols())
                                                 : GatedColumns(Z.data(), Z.rows(), Z.cols());

    const auto M = static_cast<std::size_t>(Z.cols());
    if (rule_ == GmUpdateRule::kImf) {
      // Per-model normalisers kappa + p_D sum_t w_t q^u_t(z), indexed [z * L + u].
      if (L == 2)  // the paper's fitted noise: the loop over the models written out
        log_normalisers(M, L, [&](std::size_t j, std::size_t p, double* log_terms) {
          const double* log_q = pairs_.log_q_of(p);
          log_terms[0] = log_w_[j] + log_q[0];
          log_terms[1] = log_w_[j] + log_q[1];
        });
      else
        log_normalisers(M, L, [&](std::size_t j, std::size_t p, double* log_terms) {
          for (std::size_t u = 0; u < L; ++u) log_terms[u] = log_w_[j] + pairs_.log_q_of(p)[u];
        });
    } else if (rule_ == GmUpdateRule::kImfJoint) {
      // One normaliser kappa + p_D sum_t w_t sum_u c^t_u q^u_t(z) per measurement (section 3b).
      log_normalisers(M, 1, [&](std::size_t j, std::size_t p, double* log_terms) {
        const Component& c = components_[j];
        for (std::size_t u = 0; u < L; ++u)
          log_terms[u] = log_w_[j] + log_prior_model(c, u) + pairs_.log_q_of(p)[u];
      });
    } else {
      log_normalisers(M, 1, [&](std::size_t j, std::size_t p, double* log_terms) {
        for (std::size_t u = 0; u < L; ++u) log_terms[u] = log_w_[j] + log_delta_[u] + pairs_.log_q_of(p)[u];
      });
    }

    const ChunkPlan plan = chunk_plan(J, model_.threads);
    if (plan.chunks == 1) {
      if (next_.capacity() < last_updated_size_) next_.reserve(last_updated_size_ + last_updated_size_ / 4);
      Appender out(next_);
      emit_updated_for_models(gated_Z, 0, J, scratch_, out);
      out.finish();
    } else {
      // Every chunk writes into its own part (kept between scans, so they stop growing); the
      // parts are then moved to their places in next_, each chunk moving its own. next_ keeps
      // the elements it holds, so few are constructed only to be overwritten.
      parts_.resize(plan.chunks);
      chunk_scratch_.resize(plan.chunks);
      parallel_chunks(J, plan, [&](std::size_t part, std::size_t first, std::size_t last) {
        Appender out(parts_[part].value);
        emit_updated_for_models(gated_Z, first, last, chunk_scratch_[part].value, out);
        out.finish();
      });
      part_base_.resize(plan.chunks + 1);
      part_base_[0] = 0;
      for (std::size_t c = 0; c < plan.chunks; ++c)
        part_base_[c + 1] = part_base_[c] + parts_[c].value.size();
      resize_for_overwrite(next_, part_base_.back());
      parallel_chunks(plan.chunks, {plan.chunks, plan.threads}, [&](std::size_t c, std::size_t, std::size_t) {
        std::move(parts_[c].value.begin(), parts_[c].value.end(),
                  next_.begin() + static_cast<std::ptrdiff_t>(part_base_[c]));
      });
    }
    last_updated_size_ = next_.size();
    components_.swap(next_);
    pruned_ = true;  // emit_updated built no term below T (nor a NaN weight)
    reported_valid_ = false;
  }

  // Leaves the mixture in the reducer's spatial order (MixtureReducer::reduce), on the merge axes,
  // with distinct labels on the components extract() reports.
  void reduce() {
    if (model_.brute_force)
      reducer_.reduce(components_, model_.reduction, model_.merge_axes[0], model_.merge_axes[1], 1, false,
                      MergeSearch::kEveryPair);
    else
      reducer_.reduce(components_, model_.reduction, model_.merge_axes[0], model_.merge_axes[1],
                      model_.threads, pruned_);
    pruned_ = false;
    // next_ (the last scan's mixture, now spent) trades places with the buffer that held this
    // reduction's input, the size of the next update's output.
    next_.swap(reducer_.spare());
    reported_ = reported();
    reported_valid_ = true;
    distinguish_reported_labels();
  }

  // Every component with w above the threshold gives round(w) copies of its mean (Vo & Ma), and
  // at least one (a threshold below 0.5 would otherwise report nothing more; docs/ALGORITHMS.md),
  // heaviest first (ties in mixture order), whatever order the mixture is kept in. A weight that
  // has run away (beyond kMaxCopiesPerComponent, where lround would also overflow) gives that many.
  static constexpr double kMaxCopiesPerComponent = 10000.0;
  std::vector<TargetEstimate> extract() const {
    std::vector<std::pair<double, std::size_t>> fresh;
    const auto& order = reported_valid_ ? reported_ : (fresh = reported());
    std::vector<TargetEstimate> out;
    for (const auto& [w, j] : order) {
      const auto& c = components_[j];
      const auto copies = std::max<long>(1, std::lround(std::min(w, kMaxCopiesPerComponent)));
      for (long n = 0; n < copies; ++n) out.push_back({Vector(c.m), c.label, w});
    }
    return out;
  }

  double total_mass() const {
    double total = 0.0;
    for (const auto& c : components_) total += c.w;
    return total;
  }

 private:
  // The scan's measurement columns, in the order the gated pairs name them (GatedPairs::in_slots).
  using GatedColumns = Eigen::Map<const MeasurementColumns<NZ>>;

  // The components extract() reports, as (weight, index) pairs, heaviest first and ties by index:
  // sorting them reads no component, and the index makes the order strict.
  std::vector<std::pair<double, std::size_t>> reported() const {
    std::vector<std::pair<double, std::size_t>> out;
    for (std::size_t j = 0; j < components_.size(); ++j)
      if (components_[j].w > model_.extraction_threshold) out.emplace_back(components_[j].w, j);
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    return out;
  }

  // Labels are inherited (a component's missed-detection and detection terms keep its label), so
  // two reported components can carry one label. The heavier keeps it and the lighter takes a fresh
  // one, which then stays with it: the labels of the estimates after a reduce() are distinct, and
  // a label names one track. (Copies of one component, w >= 1.5, share its label.)
  void distinguish_reported_labels() {
    const auto& order = reported_;
    // (label, rank in the report): sorted, each label's first entry is its heaviest holder.
    std::vector<std::pair<Label, std::size_t>> by_label(order.size());
    for (std::size_t r = 0; r < order.size(); ++r) by_label[r] = {components_[order[r].second].label, r};
    std::sort(by_label.begin(), by_label.end());
    std::vector<bool> renamed(order.size(), false);
    for (std::size_t i = 1; i < by_label.size(); ++i)
      renamed[by_label[i].second] = by_label[i].first == by_label[i - 1].first;
    for (std::size_t r = 0; r < order.size(); ++r)  // fresh labels in report order
      if (renamed[r]) components_[order[r].second].label = next_label_++;
  }

  // Section 3 step 2: c_u = sum_l P~_lu theta_l, mixed moments m^u, P^u; models[u].theta := c_u.
  void interact(Component& c) const {
    const std::size_t L = model_.noise.size();
    if (c.models.empty()) {
      c.models.resize(L);
      for (std::size_t l = 0; l < L; ++l) c.models[l] = {model_.noise[l].delta, c.m, c.P};
    }
    CompactVector<ModelMoments<NX>> mixed;
    mixed.resize(L);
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

  // The moments component j is updated with under model u.
  std::pair<const StateVector<NX>&, const StateCovariance<NX>&> moments(std::size_t j, std::size_t u) const {
    const auto& c = components_[j];
    if (c.models.empty()) return {c.m, c.P};
    return {c.models[u].m, c.models[u].P};
  }

  // Per-measurement normalisers kappa + p_D sum w q into log_denominator_[z * slots + s]:
  // log_terms(j, p, out) writes the L log terms of pair p (of component j), term u going to
  // slot u (slots == L) or all to slot 0 (slots == 1). They are accumulated for every measurement
  // in the order (component, model) as the serial loop over the pairs would: each measurement's
  // terms are gathered in component order (a counting sort, each chunk of components counting and
  // placing its own pairs after the earlier chunks'), and the measurements run in parallel. The
  // terms themselves are placed, not the pairs they come from: summing then reads memory in
  // order, where looking the pairs up read the terms of a large scan from all over memory.
  template <class LogTerms>
  void log_normalisers(std::size_t M, std::size_t slots, LogTerms&& log_terms) {
    const std::size_t J = components_.size();
    const std::size_t P = pairs_.pair_count();
    const std::size_t L = model_.noise.size();
    const ChunkPlan plan = chunk_plan(J, model_.threads, 4096);
    // by_z_fill_[c * M + i]: chunk c's count of pairs with measurement i, then its first slot.
    by_z_fill_.assign(plan.chunks * M, 0);
    parallel_chunks(J, plan, [&](std::size_t c, std::size_t first, std::size_t last) {
      std::size_t* count = by_z_fill_.data() + c * M;
      for (std::size_t p = pairs_.offsets[first]; p < pairs_.offsets[last]; ++p) ++count[pairs_.z[p]];
    });
    by_z_start_.resize(M + 1);
    std::size_t next = 0;
    for (std::size_t i = 0; i < M; ++i) {
      by_z_start_[i] = next;
      for (std::size_t c = 0; c < plan.chunks; ++c) {
        const std::size_t n = by_z_fill_[c * M + i];
        by_z_fill_[c * M + i] = next;
        next += n;
      }
    }
    by_z_start_[M] = next;
    resize_for_overwrite(by_z_log_terms_, P * L);
    parallel_chunks(J, plan, [&](std::size_t c, std::size_t first, std::size_t last) {
      std::size_t* fill = by_z_fill_.data() + c * M;
      for (std::size_t j = first; j < last; ++j)
        for (std::size_t p = pairs_.offsets[j]; p < pairs_.offsets[j + 1]; ++p)
          log_terms(j, p, by_z_log_terms_.data() + fill[pairs_.z[p]]++ * L);
    });
    const double log_kappa = std::log(model_.kappa);
    log_denominator_.resize(M * slots);
    parallel_chunks(M, chunk_plan(M, model_.threads, 256),
                    [&](std::size_t, std::size_t first, std::size_t last) {
                      if (L == 2 && slots == 2)
                        sum_normalisers<2, 2>(first, last, slots, log_kappa);
                      else if (L == 2 && slots == 1)
                        sum_normalisers<2, 1>(first, last, slots, log_kappa);
                      else
                        sum_normalisers<0, 0>(first, last, slots, log_kappa);
                    });
  }

  // The log-sums of log_normalisers for measurements first..last-1. With the model and slot
  // counts fixed at compile time (LS, SLOTS > 0) the accumulators live in registers; the terms are
  // added in the same order either way.
  template <std::size_t LS, std::size_t SLOTS>
  void sum_normalisers(std::size_t first, std::size_t last, std::size_t run_time_slots, double log_kappa) {
    const std::size_t L = model_count<LS>();
    const std::size_t slots = SLOTS > 0 ? SLOTS : run_time_slots;
    std::conditional_t<(SLOTS > 0), std::array<LogSumAccumulator, SLOTS>, std::vector<LogSumAccumulator>> acc;
    if constexpr (SLOTS == 0) acc.resize(slots);
    for (std::size_t i = first; i < last; ++i) {
      std::fill(acc.begin(), acc.end(), LogSumAccumulator(log_kappa));
      const double* term = by_z_log_terms_.data() + by_z_start_[i] * L;
      for (std::size_t k = by_z_start_[i]; k < by_z_start_[i + 1]; ++k)
        for (std::size_t u = 0; u < L; ++u) acc[slots == 1 ? 0 : u].add(*term++);
      for (std::size_t s2 = 0; s2 < slots; ++s2) log_denominator_[i * slots + s2] = acc[s2].value();
    }
  }

  // At least n elements: the scratch is sized per component, and only ever needs to grow.
  static void grow_to(std::vector<double>& v, std::size_t n) {
    if (v.size() < n) v.resize(n);
  }

  // Per-chunk buffers of the emit step.
  struct EmitScratch {
    std::vector<double> weight;              // per output term: its weight
    std::vector<double> theta;               // IMF: per pair and model, the posterior model probability
    std::vector<double> log_prior;           // IMF: per model, log c_u of the component at hand
    std::vector<UpdateTerms<NX, NZ>> gains;  // per model: the full update terms of the component
    std::vector<StateVector<NX>> m_u;
  };

  // Hands out a buffer's elements in order to be overwritten, then appends: one whose size stays
  // about the same from scan to scan constructs and destroys next to nothing, where clearing and
  // refilling it destroyed and constructed every element, each a cache miss, one thread only. Every
  // field of an element handed out must be written. finish() cuts the buffer to what was handed out.
  class Appender {
   public:
    explicit Appender(std::vector<Component>& v) : v_(v) {}
    Component& add() {
      if (n_ == v_.size()) v_.emplace_back();
      return v_[n_++];
    }
    void finish() { v_.resize(n_); }

   private:
    std::vector<Component>& v_;
    std::size_t n_ = 0;
  };

  // emit_updated with the model count fixed at compile time for two models (the paper's fitted
  // noise), so that its per-model loops unroll and their terms stay in registers; the same
  // operations in the same order as with a run-time count.
  void emit_updated_for_models(const GatedColumns& Z, std::size_t first, std::size_t last, EmitScratch& s,
                               Appender& out) const {
    if (model_.noise.size() == 2)
      emit_updated<2>(Z, first, last, s, out);
    else
      emit_updated<0>(Z, first, last, s, out);
  }

  // The number of models: LS when it is fixed at compile time (LS > 0), else the model's.
  template <std::size_t LS>
  std::size_t model_count() const {
    if constexpr (LS > 0)
      return LS;
    else
      return model_.noise.size();
  }

  // The updated components of predicted components first..last-1, in order, added to out.
  template <std::size_t LS>
  IMFPHD_FLATTEN void emit_updated(const GatedColumns& Z, std::size_t first, std::size_t last, EmitScratch& s,
                                   Appender& out) const {
    const std::size_t L = model_count<LS>();
    const double T = model_.reduction.prune_threshold;
    s.gains.resize(L);
    s.m_u.resize(L);
    s.log_prior.resize(L);
    for (std::size_t j = first; j < last; ++j) {
      const Component& c = components_[j];
      if (c.w * (1.0 - model_.p_D) >= T) {
        if (fuses_models() && !c.models.empty())
          out.add() = missed_detection(c);
        else {  // without per-model moments the IMF missed-detection term is this one too
          Component& o = out.add();
          o = c;
          o.w *= 1.0 - model_.p_D;
        }
      }
      const std::size_t p0 = pairs_.offsets[j], p1 = pairs_.offsets[j + 1];
      if (p0 == p1) continue;
      // The weights need only the innovation terms; the gains follow if any term is kept. A gain
      // that fails (non-finite K or P_post) makes its model invalid, and the weights are redone.
      for (std::size_t u = 0; u < L; ++u) s.gains[u].valid = terms_[j * L + u].valid;
      if (!any_kept<LS>(j, p0, p1, s)) continue;
      bool gains_changed = false;
      for (std::size_t u = 0; u < L; ++u) {
        if (!terms_[j * L + u].valid) continue;
        static_cast<InnovationTerms<NX, NZ>&>(s.gains[u]) = terms_[j * L + u];
        if (model_.axes)
          kalman_gain_terms<NX, NZ>(s.gains[u], moments(j, u).second, *model_.axes, model_.noise[u].R);
        else
          kalman_gain_terms<NX, NZ>(s.gains[u], moments(j, u).second, model_.H, model_.noise[u].R);
        gains_changed = gains_changed || !s.gains[u].valid;
      }
      if (gains_changed && !any_kept<LS>(j, p0, p1, s)) continue;
      if (fuses_models())
        emit_imf<LS>(Z, j, p0, p1, s, out);
      else
        emit_mixture(Z, j, p0, p1, s, out);
    }
  }

  // Fills s.weight (and s.theta) for component j's pairs p0..p1-1 under the validity flags in
  // s.gains; true if any weight reaches the prune threshold.
  template <std::size_t LS>
  bool any_kept(std::size_t j, std::size_t p0, std::size_t p1, EmitScratch& s) const {
    const std::size_t L = model_count<LS>();
    const double T = model_.reduction.prune_threshold;
    const double ninf = -std::numeric_limits<double>::infinity();
    // A weight whose log lies below log T by far more than exp's round-off is surely below T:
    // it is recorded as 0 without calling exp, and emit skips it as it would the exact value.
    // With T = 0 the bound is -inf and nothing is skipped.
    const double log_T_bound = log_T_bound_;
    bool kept = false;
    if (rule_ == GmUpdateRule::kMixture) {
      grow_to(s.weight, (p1 - p0) * L);
      for (std::size_t p = p0; p < p1; ++p) {
        const double log_den = log_denominator_[pairs_.z[p]];
        const double* log_q = pairs_.log_q_of(p);
        for (std::size_t u = 0; u < L; ++u) {
          const double log_weight = log_w_[j] + log_delta_[u] + log_q[u] - log_den;
          const double w = !s.gains[u].valid          ? std::numeric_limits<double>::quiet_NaN()  // no term
                           : log_weight < log_T_bound ? 0.0
                                                      : std::exp(log_weight);
          s.weight[(p - p0) * L + u] = w;
          kept |= w >= T;  // no branch: whether a term is kept is a coin toss
        }
      }
      return kept;
    }
    const Component& c = components_[j];
    for (std::size_t u = 0; u < L; ++u) s.log_prior[u] = log_prior_model(c, u);
    grow_to(s.weight, p1 - p0);
    grow_to(s.theta, (p1 - p0) * L);
    if (rule_ == GmUpdateRule::kImfJoint) return joint_weights<LS>(j, p0, p1, s);
    for (std::size_t p = p0; p < p1; ++p) {
      const std::size_t zi = pairs_.z[p];
      const double* log_q = pairs_.log_q_of(p);
      double* theta = s.theta.data() + (p - p0) * L;
      // w is a theta-weighted mean of exp(a_u), so it is at most the largest of them (a NaN
      // a_u rules the shortcut out).
      double a_max = ninf;
      for (std::size_t u = 0; u < L; ++u) {
        if (!s.gains[u].valid) continue;
        const double a = log_w_[j] + log_q[u] - log_denominator_[zi * L + u];
        if (!(a <= a_max)) a_max = a;
      }
      if (a_max < log_T_bound) {
        s.weight[p - p0] = 0.0;
        continue;
      }
      const double peak = log_model_likelihoods<LS>(theta, s, log_q);
      double w = std::numeric_limits<double>::quiet_NaN();  // no finite Lambda: not a term at all
      if (std::isfinite(peak)) {
        model_probabilities<LS>(theta, peak);
        w = 0.0;
        for (std::size_t u = 0; u < L; ++u)
          if (theta[u] > 0.0) w += theta[u] * std::exp(log_w_[j] + log_q[u] - log_denominator_[zi * L + u]);
      }
      s.weight[p - p0] = w;
      kept |= w >= T;  // no branch: whether a term is kept is a coin toss
    }
    return kept;
  }

  // Section 3 step 4: the log model likelihoods l_u = log Lambda^u = log c_u + log q^u of one pair
  // into theta (-inf for a model whose update failed, so it gets theta^u = 0); returns the largest.
  template <std::size_t LS>
  double log_model_likelihoods(double* theta, const EmitScratch& s, const double* log_q) const {
    const std::size_t L = model_count<LS>();
    double peak = -std::numeric_limits<double>::infinity();
    for (std::size_t u = 0; u < L; ++u) {
      theta[u] = s.gains[u].valid ? s.log_prior[u] + log_q[u] : -std::numeric_limits<double>::infinity();
      peak = std::max(peak, theta[u]);
    }
    return peak;
  }

  // The model probabilities theta^u = exp(l_u - peak) / sum_v exp(l_v - peak), in place of the log
  // likelihoods, given their finite peak; returns the sum (at least 1). The peak's own term is
  // exp(0) = 1 exactly, so its exp is not called.
  template <std::size_t LS>
  double model_probabilities(double* theta, double peak) const {
    const std::size_t L = model_count<LS>();
    double total = 0.0;
    for (std::size_t u = 0; u < L; ++u)
      total += theta[u] = theta[u] == peak ? 1.0 : std::exp(theta[u] - peak);
    for (std::size_t u = 0; u < L; ++u) theta[u] /= total;
    return total;
  }

  // Section 3b, the joint normaliser: theta^u = Lambda^u / sum_v Lambda^v as in IMF, and the
  // weight p_D w_j sum_u Lambda^u / (kappa + p_D sum_t w_t sum_u Lambda^u_t), from log terms.
  // Fills s.weight and s.theta for component j's pairs; true if any weight reaches T.
  template <std::size_t LS>
  bool joint_weights(std::size_t j, std::size_t p0, std::size_t p1, EmitScratch& s) const {
    const std::size_t L = model_count<LS>();
    const double T = model_.reduction.prune_threshold;
    const double log_L = std::log(static_cast<double>(L));
    bool kept = false;
    for (std::size_t p = p0; p < p1; ++p) {
      const double* log_q = pairs_.log_q_of(p);
      double* theta = s.theta.data() + (p - p0) * L;
      const double peak = log_model_likelihoods<LS>(theta, s, log_q);
      if (!std::isfinite(peak)) {  // no finite Lambda: not a term at all
        s.weight[p - p0] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      const double log_scale = log_w_[j] - log_denominator_[pairs_.z[p]];
      // sum_u Lambda^u <= L exp(peak): a weight surely below T is recorded as 0 without exp.
      if (log_scale + peak + log_L < log_T_bound_) {
        s.weight[p - p0] = 0.0;
        continue;
      }
      const double total = model_probabilities<LS>(theta, peak);
      const double w = std::exp(log_scale + peak + std::log(total));
      s.weight[p - p0] = w;
      kept |= w >= T;
    }
    return kept;
  }

  // Section 4 (and section 2 when L = 1): one term per gated (measurement, model).
  void emit_mixture(const GatedColumns& Z, std::size_t j, std::size_t p0, std::size_t p1,
                    const EmitScratch& s, Appender& out) const {
    const std::size_t L = model_.noise.size();
    const double T = model_.reduction.prune_threshold;
    const Component& c = components_[j];
    for (std::size_t p = p0; p < p1; ++p) {
      const MeasurementVector<NZ> z = Z.col(static_cast<Eigen::Index>(pairs_.z[p]));
      for (std::size_t u = 0; u < L; ++u) {
        const double w = s.weight[(p - p0) * L + u];
        if (!(w >= T)) continue;
        const auto& t = s.gains[u];
        Component& o = out.add();
        o.w = w;
        o.m = c.m;
        o.m.noalias() += t.K * (z - t.eta);
        o.P = t.P_post;
        o.label = c.label;
        o.models.clear();
      }
    }
  }

  // Section 3 steps 3-5: one fused term per gated measurement.
  template <std::size_t LS>
  IMFPHD_FLATTEN void emit_imf(const GatedColumns& Z, std::size_t j, std::size_t p0, std::size_t p1,
                               EmitScratch& s, Appender& out) const {
    const std::size_t L = model_count<LS>();
    const double T = model_.reduction.prune_threshold;
    const Component& c = components_[j];
    for (std::size_t p = p0; p < p1; ++p) {
      const double w = s.weight[p - p0];
      if (!(w >= T)) continue;
      const MeasurementVector<NZ> z = Z.col(static_cast<Eigen::Index>(pairs_.z[p]));
      const double* theta = s.theta.data() + (p - p0) * L;
      Component& o = out.add();
      o.label = c.label;
      o.w = w;
      o.m = StateVector<NX>::Zero(c.m.size());
      for (std::size_t u = 0; u < L; ++u) {
        const auto& t = s.gains[u];
        const StateVector<NX>& prior = c.models.empty() ? c.m : c.models[u].m;
        s.m_u[u] = prior;
        if (t.valid) s.m_u[u].noalias() += t.K * (z - t.eta);
        o.m += theta[u] * s.m_u[u];
      }
      o.P = StateCovariance<NX>::Zero(c.P.rows(), c.P.cols());
      for (std::size_t u = 0; u < L; ++u) {
        if (theta[u] == 0.0) continue;
        const StateVector<NX> d = s.m_u[u] - o.m;
        o.P.noalias() += theta[u] * (s.gains[u].P_post + d * d.transpose());
      }
      symmetrize(o.P);
      if (tracks_models()) {
        o.models.resize(L);
        for (std::size_t u = 0; u < L; ++u)
          o.models[u] = {theta[u], s.m_u[u], s.gains[u].valid ? s.gains[u].P_post : c.models[u].P};
      } else {
        o.models.clear();
      }
    }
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
  // A weight whose log lies below log T by far more than exp's round-off is surely below T (see
  // any_kept); with T = 0 the bound is -inf.
  double log_T_bound_;
  std::vector<double> log_delta_;
  std::vector<Component> components_;
  Label next_label_ = 1;

  // Scratch kept between scans, so a filter in its steady state does not allocate.
  std::vector<Component> next_;
  std::vector<InnovationTerms<NX, NZ>> terms_;  // per component and model; the gains follow per component
  GatedPairs pairs_;
  GatingWorkspace gating_;
  std::vector<double> log_w_, log_denominator_;
  std::vector<std::size_t> by_z_start_, by_z_fill_;
  std::vector<double> by_z_log_terms_;  // L per pair, in measurement order
  EmitScratch scratch_;
  std::vector<PerChunk<EmitScratch>> chunk_scratch_;
  std::vector<PerChunk<std::vector<Component>>> parts_;
  std::vector<std::size_t> part_base_;
  std::size_t last_updated_size_ = 0;
  MixtureReducer<NX> reducer_;
  // True from update() until the mixture may have changed: every weight is then >= T, so
  // reduce() need not prune (a pass over every component that would drop nothing).
  bool pruned_ = false;
  // What extract() reports, found by reduce() (which tells their labels apart), until the mixture
  // changes; not copied with the engine.
  std::vector<std::pair<double, std::size_t>> reported_;
  bool reported_valid_ = false;
};

}  // namespace imfphd
