#pragma once
// Mixture reduction of Vo & Ma (2006) Table II: prune, greedy merge, cap (ALGORITHMS.md section 2).
// MixtureReducer keeps its scratch buffers between calls, so a filter reducing every scan does
// not allocate once its buffers have grown to the scan's size.
#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <span>
#include <thread>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "imfphd/core/buffer_reuse.hpp"
#include "imfphd/gaussian/gm_component.hpp"
#include "imfphd/core/parallel_for.hpp"
#include "imfphd/models/filter_parameters.hpp"
#include "imfphd/reduction/weight_rank.hpp"
#include "imfphd/spatial/grid_index.hpp"

namespace imfphd {

// Drops every component with w < T (and any NaN weight); the dropped mass is not redistributed.
template <int NX>
void prune(std::vector<GmComponent<NX>>& components, double T) {
  std::erase_if(components, [T](const GmComponent<NX>& c) { return !(c.w >= T); });
}

namespace detail {
// floor(log2 w) of a finite w > 0, from its bits (no library call: it runs once per merge). A
// subnormal counts as -1023, above its true exponent, which is all merge_members needs.
inline int binary_exponent(double w) {
  return static_cast<int>((std::bit_cast<std::uint64_t>(w) >> 52) & 0x7ff) - 1023;
}
// 2^e with e held within -1000..1000, so that it is a normal double and scaling by it is exact.
inline double power_of_two(int e) {
  return std::bit_cast<double>(static_cast<std::uint64_t>(std::clamp(e, -1000, 1000) + 1023) << 52);
}
}  // namespace detail

// Moment-matched merge of the components at `members` (the first is the heaviest, whose label
// is kept). Per-model moments are merged too when the components carry them (section 3, step 6).
template <int NX, class Index>
IMFPHD_FLATTEN GmComponent<NX> merge_members(const std::vector<GmComponent<NX>>& components,
                                             std::span<const Index> members) {
  const GmComponent<NX>& head = components[members.front()];
  // The moments are weighted by w / 2^e, 2^e about the head's weight (a power of two, held
  // within 2^-1000..2^1000 so that it is a normal double): scaling by it is exact, so the result is the
  // unscaled sums' bit for bit wherever those neither underflow nor overflow, and subnormal
  // weights (T = 0 keeps them) or weights near DBL_MAX no longer round w m and w P away (a
  // covariance so matched was not positive definite).
  const double scale =
      std::isfinite(head.w) && head.w > 0.0 ? detail::power_of_two(-detail::binary_exponent(head.w)) : 1.0;
  const auto weight = [&](auto i) { return components[i].w * scale; };
  GmComponent<NX> out;
  out.label = head.label;
  out.w = 0.0;
  double scaled_w = 0.0;
  out.m = StateVector<NX>::Zero(head.m.size());
  for (auto i : members) {
    out.w += components[i].w;
    scaled_w += weight(i);
    out.m += weight(i) * components[i].m;
  }
  if (!(out.w > 0.0)) {  // weightless members (T = 0 keeps them): no moments to match, so the head's
    const double w = out.w;
    out = head;
    out.w = w;
    return out;
  }
  out.m /= scaled_w;
  out.P = StateCovariance<NX>::Zero(head.P.rows(), head.P.cols());
  for (auto i : members) {
    const StateVector<NX> d = components[i].m - out.m;
    out.P.noalias() += weight(i) * (components[i].P + d * d.transpose());
  }
  out.P /= scaled_w;
  symmetrize(out.P);

  const std::size_t L = head.models.size();
  if (L == 0) return out;
  out.models.resize(L);
  for (std::size_t u = 0; u < L; ++u) {
    auto& mu = out.models[u];
    // The model's moments are weighted by w theta scaled again, by a power of two about the
    // largest of them (its exponent from the factors', which do not round): a theta that
    // underflowed to a subnormal (emit's exp) would otherwise round its model's covariance away.
    // Exact scaling again, so wherever nothing underflows the moments are the unscaled sums'.
    int exponent = std::numeric_limits<int>::min();
    for (auto i : members) {
      const double w = weight(i), theta = components[i].models[u].theta;
      if (w > 0.0 && theta > 0.0 && std::isfinite(w) && std::isfinite(theta))
        exponent = std::max(exponent, detail::binary_exponent(w) + detail::binary_exponent(theta));
    }
    const double model_scale =
        exponent == std::numeric_limits<int>::min() ? 1.0 : detail::power_of_two(-exponent);
    const auto model_weight = [&](auto i) { return weight(i) * model_scale * components[i].models[u].theta; };
    double mass = 0.0, scaled_mass = 0.0;
    mu.m = StateVector<NX>::Zero(head.m.size());
    for (auto i : members) {
      mass += weight(i) * components[i].models[u].theta;
      scaled_mass += model_weight(i);
      mu.m += model_weight(i) * components[i].models[u].m;
    }
    mu.theta = mass / scaled_w;
    if (scaled_mass > 0.0) {
      mu.m /= scaled_mass;
      mu.P = StateCovariance<NX>::Zero(head.P.rows(), head.P.cols());
      for (auto i : members) {
        const StateVector<NX> d = components[i].models[u].m - mu.m;
        mu.P.noalias() += model_weight(i) * (components[i].models[u].P + d * d.transpose());
      }
      mu.P /= scaled_mass;
      symmetrize(mu.P);
    } else {
      mu.m = out.m;
      mu.P = out.P;
    }
  }
  return out;
}

template <int NX, class Index>
GmComponent<NX> merge_members(const std::vector<GmComponent<NX>>& components,
                              const std::vector<Index>& members) {
  return merge_members<NX, Index>(components, std::span<const Index>(members));
}

// Squared Mahalanobis distance test (m_i - m_j)' P_j^-1 (m_i - m_j) <= U. The factorisation
// P_j = L D L' (L unit lower triangular, D diagonal) is formed once per head, and each test solves
// L y = m_i - m_j by forward substitution, d' P^-1 d being sum y_k^2 / D_k: no inverse is formed,
// which was most of a gate's cost, and the factorisation checks that P_j is positive definite
// (every D_k > 0). A head whose covariance is not (or whose factor is not finite) admits nothing
// but itself.
template <int NX>
class MergeGate {
 public:
  MergeGate(const GmComponent<NX>& head, double U) : MergeGate(head.m, head.P, U) {}
  template <class Mean, class Covariance>
  MergeGate(const Mean& m, const Covariance& P, double U)
      : m_(m), L_(m.size(), m.size()), pivot_(m.size()), inverse_pivot_(m.size()), y_(m.size()), U_(U) {
    ok_ = factor(P);
  }
  bool admits(const GmComponent<NX>& c) const { return admits_mean(c.m); }
  template <class Mean>
  bool admits_mean(const Mean& m) const {
    if (!ok_) return false;
    const Eigen::Index n = size();
    double d2 = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      double v = m[i] - m_[i];
      for (Eigen::Index k = 0; k < i; ++k) v -= L_(i, k) * y_[k];
      y_[i] = v;
      d2 += v * v * inverse_pivot_[i];
    }
    return d2 <= U_;
  }

 private:
  // A compile-time size for the fixed-size types, so the loops unroll.
  Eigen::Index size() const { return NX == Eigen::Dynamic ? m_.size() : NX; }

  // L and 1 / D from P's lower triangle, column by column. Written out because a gate is formed
  // for nearly every component of a large merge, and Eigen's factorisations, built for any size,
  // took about three times as long on the fixed 4 x 4. L D L' rather than Cholesky's L L': the
  // pivots need no square root, and a column waits on one division, not on a root and a division.
  // False if P is not positive definite (a pivot <= 0 or NaN) or the factor is not finite.
  template <class Covariance>
  bool factor(const Covariance& P) {
    const Eigen::Index n = size();
    bool finite = true;
    for (Eigen::Index j = 0; j < n; ++j) {
      // y_ holds row j of L D, the factor column j needs.
      for (Eigen::Index k = 0; k < j; ++k) y_[k] = L_(j, k) * pivot_[k];
      double pivot = P(j, j);
      for (Eigen::Index k = 0; k < j; ++k) pivot -= L_(j, k) * y_[k];
      if (!(pivot > 0.0)) return false;
      // 0 for a pivot of +inf, +inf for one below about 1e-308: either fails the check.
      const double inverse = 1.0 / pivot;
      pivot_[j] = pivot;
      inverse_pivot_[j] = inverse;
      finite &= inverse > 0.0 && inverse < std::numeric_limits<double>::infinity();
      for (Eigen::Index i = j + 1; i < n; ++i) {
        double v = P(i, j);
        for (Eigen::Index k = 0; k < j; ++k) v -= L_(i, k) * y_[k];
        v *= inverse;
        finite &= std::isfinite(v);
        L_(i, j) = v;
      }
    }
    return finite;
  }

  StateVector<NX> m_;
  StateCovariance<NX> L_;                  // strictly lower triangle only; the diagonal is 1
  StateVector<NX> pivot_, inverse_pivot_;  // D_k and 1 / D_k
  mutable StateVector<NX> y_;              // the solve's scratch, so a dynamic-size test does not allocate
  double U_;
  bool ok_ = false;
};

// How the merge finds each head's candidates: in a grid (about J log J), or by testing every
// remaining component (Table II as written, O(J^2): the reference the grid is tested against).
enum class MergeSearch { kIndexed, kEveryPair };

template <int NX>
class MixtureReducer {
 public:
  using Component = GmComponent<NX>;

  // Below this many components the three-pass merge is slower on 2 threads than the head loop
  // on one (measured: 2,500 and 10,000 components slower, 47,000 faster), so they get the loop.
  static constexpr std::size_t kDefaultParallelMergeFrom = 32768;
  // On one thread the three-pass merge does more gate tests but reads memory in order, which
  // wins once the mixture is far larger than the cache. Measured with the tiled paper world's
  // scan-30 mixture (minimum of 11-15 merges, head loop against three passes): 230,000
  // components 119-124 against 126-129 ms, 371,000 228-245 against 177-187 ms, 585,000 373-458
  // against 297-360 ms. Measured again with 192-byte components and packed slot covariances
  // (`imfphd bench --scans 10`, three interleaved pairs, ms per scan, head loop against three
  // passes): 500 tiles (about 128,000 components into the merge) 73.8-77.8 against 76.1-78.3,
  // 1,000 tiles (about 256,000) 191-206 against 158-168.
  static constexpr std::size_t kDefaultSerialPassesFrom = 131072;

  explicit MixtureReducer(std::size_t parallel_merge_from = kDefaultParallelMergeFrom,
                          std::size_t serial_passes_from = kDefaultSerialPassesFrom)
      : parallel_merge_from_(parallel_merge_from), serial_passes_from_(serial_passes_from) {}

  // A reducer with the same thresholds and no scratch (the buffers only ever hold one call's work).
  MixtureReducer settings() const { return MixtureReducer(parallel_merge_from_, serial_passes_from_); }

  // Greedy merge, heaviest first (ALGORITHMS.md section 2), consuming `in` (its contents are left
  // unspecified) and writing the merged components to `out` in head order, in place of what it held.
  //
  // With axis0 >= 0 and a finite U the candidates of each component are looked up in a grid over
  // two state axes (axis1 < 0: one axis). A component i can pass the head j's test only if
  // (m_i - m_j)_a^2 <= U P_j,aa on every axis a (d' P^-1 d >= d_a^2 / P_aa), so only the box of
  // half-widths sqrt(U P_aa) (widened by a relative 1e-6 against round-off) is searched.
  // Without an index (axis0 < 0, or MergeSearch::kEveryPair) every head tests every remaining
  // component: the brute-force reference. All paths give the same heads, members and moments,
  // whatever `threads` is.
  void merge(std::vector<Component>& in, double U, int axis0, int axis1, std::vector<Component>& out,
             std::size_t threads = 1, MergeSearch search = MergeSearch::kIndexed) {
    merge_placing(in, U, axis0, axis1, out, threads, search, 0);
  }

 private:
  // merge(), except that with at most place_up_to heads they are emitted in reduce()'s spatial
  // order (placed_), since reduce() will keep them all.
  void merge_placing(std::vector<Component>& in, double U, int axis0, int axis1, std::vector<Component>& out,
                     std::size_t threads, MergeSearch search, std::size_t place_up_to) {
    // The grid over the axes also gives the heads' slots, which reduce() orders its output by.
    with_slots_ = axis0 >= 0 && !in.empty();
    place_up_to_ = place_up_to;
    placed_ = false;
    if (search == MergeSearch::kEveryPair || !with_slots_ || !(U < std::numeric_limits<double>::infinity())) {
      if (with_slots_)
        rank_by_weight(in, in.size(), threads, nullptr, [&] { build_grid(in, axis0, axis1); });
      else
        rank_by_weight(in, in.size(), threads);
      out.clear();
      merge_every_pair(in, U, out);
      merged_count_ = out.size();
      if (with_slots_) slots_of_heads(in.size());
      return;
    }
    // The grid needs the positions only, so it is built beside the weight sort.
    rank_by_weight(in, in.size(), threads, nullptr, [&] { build_grid(in, axis0, axis1); });
    index(in, axis0, axis1, threads);
    // By the threads the machine can run (parallel_chunks uses no more): on one core the passes
    // would run one after the other, where the head loop is faster below serial_passes_from_.
    const std::size_t usable = usable_threads(threads);
    const bool shared = chunk_plan(in.size(), usable, kMinPerChunk).threads > 1;
    if (in.size() >= (shared ? parallel_merge_from_ : serial_passes_from_) &&
        list_admitted(in.size(), U, axis0, axis1, usable))
      merge_in_passes(in, out, usable);  // sets merged_count_
    else {
      merge_by_heads(in, U, axis0, axis1, out);
      merged_count_ = out.size();
    }
  }

 public:
  // Keeps the J_max heaviest (ties by position) in descending weight order and rescales them so
  // the total mass is unchanged (as Vo's code does).
  void cap(std::vector<Component>& components, std::size_t J_max, std::size_t threads = 1) {
    if (components.size() <= J_max) return;
    const double scale = rank_heaviest(components, components.size(), J_max, threads);
    resize_for_overwrite(kept_, J_max);
    parallel_chunks(J_max, chunk_plan(J_max, threads, kMinPerChunk),
                    [&](std::size_t, std::size_t first, std::size_t last) {
                      for (std::size_t a = first; a < last; ++a) {
                        kept_[a] = std::move(components[order_[a].index]);
                        kept_[a].w *= scale;
                      }
                    });
    components.swap(kept_);
  }

  // Prune, merge (on the given axes; by brute force with axis0 < 0 or kEveryPair), cap. With
  // `already_pruned` the caller vouches that every weight is at least T (not NaN), and the pass
  // over the mixture that would find nothing to drop is skipped.
  //
  // With axis0 >= 0 the result is in spatial order, whichever the search: the components are
  // ordered as their heads lie in the cells of the merge's grid over the pruned mixture (row by
  // row, and by index within a cell). The next scan's update then emits nearby components
  // together, so the next reduction's reads of them land near each other in memory; in weight
  // order each was a read from anywhere in a mixture far larger than the cache. With axis0 < 0 the
  // result is in weight order (heads first to last, then as cap() keeps them).
  void reduce(std::vector<Component>& components, const ReductionParameters& params, int axis0, int axis1,
              std::size_t threads = 1, bool already_pruned = false,
              MergeSearch search = MergeSearch::kIndexed) {
    if (!already_pruned) prune(components, params.prune_threshold);
    merge_placing(components, params.merge_threshold, axis0, axis1, merged_, threads, search,
                  params.max_components);
    if (!with_slots_ || placed_) {
      merged_.resize(merged_count_);
      components.swap(merged_);
      spare_is_merged_ = true;
      if (!with_slots_) cap(components, params.max_components, threads);
      return;
    }
    keep_in_spatial_order(components, params.max_components, threads);
    spare_is_merged_ = false;
  }

  // After reduce(): the vector that held its input (reduce() leaves its output in the caller's
  // vector and keeps the input's storage), its contents unspecified. A caller that refills a
  // buffer of the input's size every scan swaps it for this one, so that each buffer keeps about
  // the same size from scan to scan and no elements are constructed or destroyed on the way.
  std::vector<Component>& spare() { return spare_is_merged_ ? merged_ : kept_; }

 private:
  // order_[0, J_max): the J_max heaviest of components[0, n), heaviest first; returns the factor
  // that rescales them to the total mass of all n (1 if theirs is not positive).
  double rank_heaviest(const std::vector<Component>& components, std::size_t n, std::size_t J_max,
                       std::size_t threads) {
    double before = 0.0;
    rank_weights(
        n, [&](std::size_t i) { return components[i].w; }, J_max, threads, &before);
    // The ranks hold the weights (a NaN as -inf, which leaves `after > 0` as false as NaN would).
    double after = 0.0;
    for (std::size_t a = 0; a < J_max; ++a) after += order_[a].w;
    return after > 0.0 ? before / after : 1.0;
  }

  // The cap of reduce() after a merge that recorded its heads' slots: the merged components
  // (merged_, in head order), or the J_max heaviest of them rescaled as cap() does, moved into
  // `components` in the order of their heads' slots. That order is found by one pass over the
  // slots, so it costs no sort; the move is the one cap() makes anyway.
  void keep_in_spatial_order(std::vector<Component>& components, std::size_t J_max, std::size_t threads) {
    const std::size_t H = merged_count_;
    const bool capped = H > J_max;
    const double scale = capped ? rank_heaviest(merged_, H, J_max, threads) : 1.0;
    const std::size_t kept = capped ? J_max : H;
    heads_in_slot_order(
        kept, [&](std::size_t a) { return capped ? order_[a].index : static_cast<std::uint32_t>(a); });
    // Into kept_, which then trades places with the input: resizing the input (many more
    // components than are kept) would destroy the surplus one by one.
    resize_for_overwrite(kept_, kept);
    parallel_chunks(kept, chunk_plan(kept, threads, kMinPerChunk),
                    [&](std::size_t, std::size_t first, std::size_t last) {
                      const bool fetch_ahead = kept >= kFetchAheadFrom;
                      for (std::size_t a = first; a < last; ++a) {
                        if (fetch_ahead && a + kPrefetchAhead < last)
                          prefetch(merged_[spatial_order_[a + kPrefetchAhead]]);
                        kept_[a] = std::move(merged_[spatial_order_[a]]);
                        if (capped) kept_[a].w *= scale;
                      }
                    });
    components.swap(kept_);
  }

  // spatial_order_[0, count): the heads head(0) .. head(count - 1) in the order of their slots.
  template <class Head>
  void heads_in_slot_order(std::size_t count, Head&& head) {
    constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    const std::size_t S = grid_.size();
    head_at_slot_.assign(S, kNone);
    for (std::size_t a = 0; a < count; ++a) {
      const std::uint32_t h = head(a);
      head_at_slot_[head_slot_[h]] = h;
    }
    resize_for_overwrite(spatial_order_, S + 1);
    std::size_t n = 0;
    for (std::uint32_t h : head_at_slot_) {  // without a branch: which slots hold heads is a coin toss
      spatial_order_[n] = h;
      n += static_cast<std::size_t>(h != kNone);
    }
  }

  // head_slot_[h]: the slot, in the grid over the merge's input, of head h, whose index in the
  // input merge_every_pair left there.
  void slots_of_heads(std::size_t J) {
    const auto& items = grid_.items();
    resize_for_overwrite(slot_of_index_, J);
    for (std::size_t k = 0; k < J; ++k) slot_of_index_[items[k]] = static_cast<std::uint32_t>(k);
    for (auto& h : head_slot_) h = slot_of_index_[h];
  }

  // The greedy merge as Table II states it: each head tests every component not yet merged.
  void merge_every_pair(std::vector<Component>& in, double U, std::vector<Component>& out) {
    const std::size_t J = in.size();
    used_.assign(J, 0);  // by rank
    head_slot_.clear();
    for (std::size_t a = 0; a < J; ++a) {
      if (used_[a]) continue;
      used_[a] = 1;
      const std::uint32_t j = order_[a].index;
      head_slot_.push_back(j);  // the index for now; slots_of_heads makes it the slot
      const MergeGate<NX> gate(in[j], U);
      members_.assign(1, j);
      for (std::size_t b = a + 1; b < J; ++b)
        if (!used_[b] && gate.admits(in[order_[b].index])) {
          used_[b] = 1;
          members_.push_back(order_[b].index);
        }
      if (members_.size() == 1)
        out.push_back(std::move(in[j]));  // a lone head is its own merge, without round-off
      else
        out.push_back(merge_members(in, members_));
    }
  }

  // The greedy merge on one thread: each head searches its box for the components not yet
  // merged. The candidates are tested in any order but collected as ranks and sorted, so the
  // members reach merge_members in the heaviest-first order, as in merge_every_pair. The
  // moments are matched afterwards, in emit_heads, where the members can be fetched ahead.
  void merge_by_heads(std::vector<Component>& in, double U, int axis0, int axis1,
                      std::vector<Component>& out) {
    if constexpr (NX == Eigen::Dynamic)
      merge_by_heads_loop(in, U, axis0, axis1, out);
    else
      merge_by_heads_flat(in, U, axis0, axis1, out);
  }
  // The fixed sizes' loop with every call inlined (for the dynamic size GCC then warns of an
  // Eigen buffer it takes for uninitialised, a false positive, and the gain is in the fixed sizes).
  IMFPHD_FLATTEN void merge_by_heads_flat(std::vector<Component>& in, double U, int axis0, int axis1,
                                          std::vector<Component>& out) {
    merge_by_heads_loop(in, U, axis0, axis1, out);
  }
  void merge_by_heads_loop(std::vector<Component>& in, double U, int axis0, int axis1,
                           std::vector<Component>& out) {
    const std::size_t J = in.size();
    const auto& items = grid_.items();
    used_.assign(J + kStep, 0);                // by slot, so a box's flags lie together; padded for visit_box
    resize_for_overwrite(admitted_slots_, J);  // a head admits at most every other component
    members_.clear();
    head_begin_.clear();
    head_slot_.clear();
    head_w_.clear();
    for (auto& staged : staged_) staged.valid = false;
    std::optional<MergeGate<NX>> gate;
    // A small mixture's slots stay in the cache, where fetching ahead only costs its box lookups.
    const bool fetch_ahead = J >= kFetchAheadFrom;
    for (std::size_t a = 0; a < J; ++a) {
      if (fetch_ahead) prefetch_ahead(in, a, U, axis0, axis1);
      const std::size_t k = slot_of_rank_[a];
      if (used_[k]) continue;
      used_[k] = 1;
      const std::uint32_t j = order_[a].index;
      gate.reset();  // formed only when the box holds an unmerged component besides the head
      std::size_t admitted = 0;
      const auto unmerged = [this](std::size_t step) { return unmerged_bits(step); };
      visit_box(k, U, axis0, axis1, unmerged, [&](const std::uint32_t* slots, std::size_t n) {
        if (!gate) gate.emplace(slot_mean(k), slot_cov(k), U);
        for (std::size_t i = 0; i < n; ++i) {
          const std::uint32_t k2 = slots[i];
          // Whether the gate admits is a coin toss, so it is recorded without a branch.
          const bool admit = gate->admits_mean(slot_mean(k2));
          used_[k2] |= static_cast<unsigned char>(admit);
          admitted_slots_[admitted] = std::uint64_t{slot_rank_[k2]} << 32 | k2;
          admitted += admit;
        }
      });
      // Sorted by rank, the high half; the slot, the low half, gives the index from the grid's
      // items, which lie near the box (order_ by rank would be a far read per member).
      // Most heads admit none or one (a call of std::sort costs more than that).
      const auto first_admitted = admitted_slots_.begin();
      if (admitted > 1) std::sort(first_admitted, first_admitted + static_cast<std::ptrdiff_t>(admitted));
      head_begin_.push_back(members_.size());
      head_slot_.push_back(static_cast<std::uint32_t>(k));
      members_.push_back(j);
      double w = order_[a].w;
      for (std::size_t i = 0; i < admitted; ++i) {
        members_.push_back(items[admitted_slots_[i] & 0xffffffffu]);
        w += order_[admitted_slots_[i] >> 32].w;
      }
      head_w_.push_back(w);
    }
    head_begin_.push_back(members_.size());
    emit_heads(in, out, 1);
  }

  // The merged component of every head, in head order: head h's members are the indices
  // members_[head_begin_[h] .. head_begin_[h + 1]), the head first, then in weight order. They
  // lie scattered in memory, so a later head's are fetched ahead.
  //
  // When reduce() will keep every head, or (place_up_to_ > 0) its J_max heaviest, each kept head
  // goes straight to its place in the spatial order, rescaled as cap() would, and the others are
  // not merged at all. The heads' weights come from head_w_, summed in the members' order, as
  // merge_members sums them: the same values, so the same heads are kept.
  void emit_heads(std::vector<Component>& in, std::vector<Component>& out, std::size_t threads) {
    const std::size_t H = head_begin_.size() - 1;
    placed_ = place_up_to_ > 0;
    scale_ = 1.0;
    std::size_t kept = H;
    if (placed_ && H <= place_up_to_) {
      heads_in_slot_order(H, [](std::size_t h) { return static_cast<std::uint32_t>(h); });
    } else if (placed_) {
      kept = place_up_to_;
      double before = 0.0;
      rank_weights(
          H, [&](std::size_t h) { return head_w_[h]; }, kept, threads, &before);
      double after = 0.0;
      for (std::size_t a = 0; a < kept; ++a) after += order_[a].w;
      scale_ = after > 0.0 ? before / after : 1.0;
      heads_in_slot_order(kept, [&](std::size_t a) { return order_[a].index; });
    }
    resize_for_overwrite(out, kept);
    parallel_chunks(
        kept, chunk_plan(kept, threads, kMinPerChunk),
        [&](std::size_t, std::size_t first, std::size_t last) { emit_head_range(in, out, first, last); });
  }

  // out[first..last): the merged components of heads first..last-1 (of head_begin_ and members_),
  // or, when placed_, of the heads spatial_order_[first..last), rescaled by scale_. Written in
  // order either way: in the spatial order the members of neighbouring heads lie near each other.
  void emit_head_range(std::vector<Component>& in, std::vector<Component>& out, std::size_t first,
                       std::size_t last) const {
    const bool fetch_ahead = in.size() >= kFetchAheadFrom;  // a small mixture is in the cache
    const auto head = [&](std::size_t q) { return placed_ ? spatial_order_[q] : q; };
    for (std::size_t q = first; q < last; ++q) {
#if defined(__GNUC__) || defined(__clang__)
      // In the spatial order the heads' entries in head_begin_ and members_ lie anywhere too, so
      // they are fetched in stages ahead of the components.
      if (fetch_ahead && placed_) {
        if (q + 3 * kPrefetchAhead < last)
          __builtin_prefetch(head_begin_.data() + spatial_order_[q + 3 * kPrefetchAhead]);
        if (q + 2 * kPrefetchAhead < last)
          __builtin_prefetch(members_.data() + head_begin_[spatial_order_[q + 2 * kPrefetchAhead]]);
      }
#endif
      if (fetch_ahead && q + kPrefetchAhead < last) {
        const std::size_t ahead = head(q + kPrefetchAhead);
        for (std::size_t p = head_begin_[ahead]; p < head_begin_[ahead + 1]; ++p) prefetch(in[members_[p]]);
      }
      const std::size_t h = head(q);
      const std::size_t b = head_begin_[h], e = head_begin_[h + 1];
      Component& o = out[q];
      if (e - b == 1)
        o = std::move(in[members_[b]]);  // a lone head is its own merge, without round-off
      else
        o = merge_members(in, std::span<const std::uint32_t>(members_.data() + b, e - b));
      o.w *= scale_;
    }
  }

  // The same merge in three passes, so that the costly parts run in memory order and in
  // parallel, and only a cheap walk over flags follows the weight order:
  //   1. (parallel, in grid-cell order) for every component i, the lighter components its gate
  //      would admit were i a head: admitted_[i], in weight order;
  //   2. (serial, in weight order) the greedy itself: an unmerged component becomes a head and
  //      takes every still-unmerged component of its list;
  //   3. (parallel over heads) the moment-matched merge of each head's members.
  // Pass 2 makes the decisions of Table II's loop, in its order, and each head's members arrive
  // in weight order, which is the order merge_members sums in: the result is the brute force's.
  // It does more gate tests than merge_by_heads (every component searches its box, not only the
  // heads), so it is used when there are threads to share them or the mixture is very large.
  // merge() runs pass 1 (list_admitted) itself, since it may give up; this runs passes 2 and 3.
  //
  // On several threads passes 2 and 3 overlap: worker 0 runs pass 2 and publishes the heads it
  // has completed every kPublishEvery heads; the other workers, and worker 0 once done, take
  // published heads in batches and merge them. Each component is a member of exactly one head,
  // so members_ (J entries) and head_begin_ (at most J + 1) are sized before the job and never
  // move while it runs.
  void merge_in_passes(std::vector<Component>& in, std::vector<Component>& out, std::size_t threads) {
    const std::size_t J = in.size();
    used_.assign(J, 0);  // by rank
    resize_for_overwrite(members_, J);
    resize_for_overwrite(head_begin_, J + 1);
    resize_for_overwrite(head_slot_, J);
    resize_for_overwrite(head_w_, J);
    if (threads <= 1) {
      const std::size_t H = choose_heads([](std::size_t) {});
      head_begin_.resize(H + 1);
      head_slot_.resize(H);
      head_w_.resize(H);
      emit_heads(in, out, 1);
      merged_count_ = out.size();
      return;
    }
    // At most J heads. merged_ keeps its J elements, only H of them the heads (merged_count_):
    // growing it to J for every merge and cutting it back to H constructed and destroyed the
    // difference one by one, on one thread.
    const bool keep_size = &out == &merged_;
    if (!keep_size || out.size() < J) resize_for_overwrite(out, J);
    std::atomic<std::size_t> published{0}, next_head{0};
    std::atomic<bool> chosen{false};
    std::size_t H = 0;
    const auto merge_published = [&] {
      std::size_t first = next_head.load(std::memory_order_relaxed);
      for (;;) {
        const bool all_chosen = chosen.load(std::memory_order_acquire);
        const std::size_t ready = published.load(std::memory_order_acquire);
        if (first >= ready) {
          if (all_chosen) return;
          std::this_thread::yield();
          first = next_head.load(std::memory_order_relaxed);
          continue;
        }
        const std::size_t last = std::min(ready, first + kHeadsPerBatch);
        if (!next_head.compare_exchange_weak(first, last, std::memory_order_relaxed)) continue;
        emit_head_range(in, out, first, last);
        first = next_head.load(std::memory_order_relaxed);
      }
    };
    const std::size_t workers = std::min<std::size_t>(threads, 2);  // one merger keeps pace with pass 2
    parallel_chunks(workers, {workers, workers}, [&](std::size_t c, std::size_t, std::size_t) {
      if (c == 0) {
        // parallel_chunks hands chunk 0 out first, so pass 2 always runs, whoever waits for it.
        struct Finish {  // publishes the end even if a merge below throws
          std::atomic<bool>& chosen;
          ~Finish() { chosen.store(true, std::memory_order_release); }
        } finish{chosen};
        H = choose_heads([&](std::size_t heads_done) {
          if (heads_done % kPublishEvery == 0) published.store(heads_done, std::memory_order_release);
        });
        published.store(H, std::memory_order_release);
      }
      merge_published();
    });
    if (!keep_size) out.resize(H);
    merged_count_ = H;
    head_begin_.resize(H + 1);
    head_slot_.resize(H);
    head_w_.resize(H);
  }

  // Pass 2: the greedy choice of heads and members, written to head_begin_ and members_ (sized
  // by the caller); returns the number of heads. Calls completed(h) each time heads 0..h-1 are
  // complete, with head_begin_[0..h] written.
  template <class Completed>
  std::size_t choose_heads(Completed&& completed) {
    const std::size_t J = order_.size();
    const bool fetch_ahead = J >= kFetchAheadFrom;
    std::size_t h = 0, n = 0;
    for (std::size_t a = 0; a < J; ++a) {
#if defined(__GNUC__) || defined(__clang__)
      // The walk is in rank order, but each rank's list, and its members' flags and indices, lie
      // anywhere in memory. So, as the head loop does, it fetches in stages ahead of itself: a
      // later rank's list bounds, then its list, then its members' flags and indices. (Written
      // here and not as a function: GCC took such a function, which only prefetches, for one
      // without effects and dropped the call.)
      if (fetch_ahead) {
        if (a + kFetchComponentAhead < J)
          __builtin_prefetch(admitted_begin_.data() + slot_of_rank_[a + kFetchComponentAhead]);
        if (a + kFetchRowsAhead < J)
          __builtin_prefetch(admitted_.data() + admitted_begin_[slot_of_rank_[a + kFetchRowsAhead]]);
        if (a + kFetchSlotsAhead < J) {
          const std::size_t k = slot_of_rank_[a + kFetchSlotsAhead];
          for (std::size_t p = admitted_begin_[k]; p < admitted_begin_[k + 1]; ++p) {
            __builtin_prefetch(used_.data() + admitted_[p]);
            __builtin_prefetch(order_.data() + admitted_[p]);
          }
        }
      }
#endif
      if (used_[a]) continue;
      head_begin_[h] = n;
      const std::size_t k = slot_of_rank_[a];
      head_slot_[h] = static_cast<std::uint32_t>(k);
      completed(h);
      members_[n++] = order_[a].index;
      double w = order_[a].w;
      for (std::size_t p = admitted_begin_[k]; p < admitted_begin_[k + 1]; ++p) {
        const std::uint32_t r = admitted_[p];
        if (used_[r]) continue;
        used_[r] = 1;
        members_[n++] = order_[r].index;
        w += order_[r].w;
      }
      head_w_[h++] = w;
    }
    head_begin_[h] = n;
    return h;
  }
  static constexpr std::size_t kPublishEvery = 256;
  static constexpr std::size_t kHeadsPerBatch = 256;

  // Pass 1 of merge_in_passes: admitted_[admitted_begin_[k] .. admitted_begin_[k + 1]) are the ranks,
  // ascending, of the lighter components the gate of the component in slot k admits.
  //
  // Every component searches its box here, where the head loop searches only the heads'. When
  // the boxes are crowded (say a hundred thousand clutter points updating wide components, where
  // a few heads take nearly everything), that is close to J^2 slots against the head loop's few
  // boxes. So the pass gives up, returning false, once the slots visited exceed
  // kPassSlotsPerComponent per component; the caller then runs the head loop. On the tiled
  // paper world the pass visits about 28 slots per component.
  bool list_admitted(std::size_t J, double U, int axis0, int axis1, std::size_t threads) {
    const ChunkPlan plan = chunk_plan(J, threads, kMinPerChunk);
    admitted_parts_.resize(plan.chunks);
    admitted_count_.resize(J);
    const std::uint64_t budget = std::uint64_t{kPassSlotsPerComponent} * J;
    std::atomic<std::uint64_t> visited_total{0};
    std::atomic<bool> over_budget{false};
    parallel_chunks(J, plan, [&](std::size_t c, std::size_t first, std::size_t last) {
      auto& part = admitted_parts_[c].value;
      part.clear();
      std::optional<MergeGate<NX>> gate;
      std::uint64_t visited = 0;
      for (std::size_t k = first; k < last; ++k) {
        if ((k - first) % 256 == 255) {  // publish the count now and then
          if (visited_total.fetch_add(visited, std::memory_order_relaxed) + visited > budget)
            over_budget.store(true, std::memory_order_relaxed);
          visited = 0;
          if (over_budget.load(std::memory_order_relaxed)) return;
        }
        const std::uint32_t r = slot_rank_[k];
        const std::size_t before = part.size();
        gate.reset();  // formed only for a component with a lighter candidate in its box
        const auto lighter = [this, r](std::size_t step) { return lighter_bits(step, r); };
        visited += visit_box(k, U, axis0, axis1, lighter, [&](const std::uint32_t* slots, std::size_t n) {
          if (!gate) gate.emplace(slot_mean(k), slot_cov(k), U);
          // Room for all, then each rank written and kept without a branch (admission is a coin toss).
          std::size_t end = part.size();
          part.resize(end + n);
          for (std::size_t i = 0; i < n; ++i) {
            part[end] = slot_rank_[slots[i]];
            end += static_cast<std::size_t>(gate->admits_mean(slot_mean(slots[i])));
          }
          part.resize(end);
        });
        std::sort(part.begin() + static_cast<std::ptrdiff_t>(before), part.end());
        admitted_count_[k] = static_cast<std::uint32_t>(part.size() - before);
      }
    });
    if (over_budget.load()) return false;
    admitted_begin_.resize(J + 1);
    admitted_begin_[0] = 0;
    for (std::size_t k = 0; k < J; ++k) admitted_begin_[k + 1] = admitted_begin_[k] + admitted_count_[k];
    if (plan.chunks == 1) {  // one list already: take it (its old buffer is the next scan's part)
      admitted_.swap(admitted_parts_[0].value);
      return true;
    }
    admitted_.resize(admitted_begin_[J]);
    parallel_chunks(J, plan, [&](std::size_t c, std::size_t first, std::size_t) {
      std::copy(admitted_parts_[c].value.begin(), admitted_parts_[c].value.end(),
                admitted_.begin() + static_cast<std::ptrdiff_t>(admitted_begin_[first]));
    });
    return true;
  }
  static constexpr std::uint64_t kPassSlotsPerComponent = 256;

  // A slot's covariance is kept as its lower triangle, column by column (10 doubles for 4 x 4,
  // not 16): the gate's factorisation and the box read nothing else, and pass 1 of the merge
  // streams every slot's.
  class PackedCovariance {
   public:
    PackedCovariance(const double* data, Eigen::Index n) : data_(data), n_(n) {}
    Eigen::Index rows() const { return size(); }
    // Entry (i, j) for i >= j.
    double operator()(Eigen::Index i, Eigen::Index j) const {
      return data_[j * size() - j * (j - 1) / 2 + (i - j)];
    }

   private:
    Eigen::Index size() const { return NX == Eigen::Dynamic ? n_ : NX; }
    const double* data_;
    Eigen::Index n_;
  };
  // The box of half-widths sqrt(U P_aa) (widened by a relative 1e-6 against round-off) around
  // the head in slot k, on the indexed axes, and the grid cells it meets.
  struct Box {
    double c0, c1, h0, h1;
    GridIndex::CellRange cells;
  };
  Box box_of(std::size_t k, double U, int axis0, int axis1) const {
    const auto half_width = [&](int axis) {
      const double h = std::sqrt(U * slot_cov(k)(axis, axis)) * (1.0 + 1e-6);
      return h >= 0.0 ? h : std::numeric_limits<double>::infinity();
    };
    Box b;
    b.c0 = slot_x_[k];
    b.h0 = half_width(axis0);
    b.c1 = axis1 >= 0 ? slot_y_[k] : 0.0;
    b.h1 = axis1 >= 0 ? half_width(axis1) : 0.0;
    b.cells = grid_.cells_meeting(b.c0 - b.h0, b.c0 + b.h0, b.c1 - b.h1, b.c1 + b.h1);
    return b;
  }

  // Calls f(slots, n) with blocks of the components whose means lie in the box of the head in
  // slot k on every state axis and which keep keeps (bit i of keep(first) for slot first + i),
  // in slot order, and returns the number of slots looked at.
  // The box test is implied by the gate's and cheaper. Its outcome is unpredictable, so it is
  // made without branches, in two stages. First the rows of grid cells are filtered on the
  // indexed axes into one short list: a row is read kStep slots at a time, those past its end
  // masked off (the slot arrays are padded by kStep), so that a short row, the common case, is
  // one pass of a loop whose exit is predicted; an empty row too. The coordinates are read from
  // their own arrays, two doubles per slot, where the slots' means would bring in four. With SSE2
  // (every x86-64) a step tests its four slots two at a time and appends the slots that pass with
  // one store. Then the list is cut to the slots inside the box on the other axes too (the
  // velocities, in the paper's model): at 2,500 tiles that rules out more than half of the gate
  // tests the indexed axes leave.
  static constexpr std::size_t kStep = 4;
  template <class Keep, class F>
  std::size_t visit_box(std::size_t k, double U, int axis0, int axis1, Keep&& keep, F&& f) const {
    const Box b = box_of(k, U, axis0, axis1);
    // With one axis every slot's second coordinate is 0, and an infinite half-width admits it.
    const BoxTest test(b.c0, b.h0, b.c1, axis1 >= 0 ? b.h1 : std::numeric_limits<double>::infinity());
    const AxisBox all_axes(slot_mean(k), slot_cov(k), U);
    const double* xs = slot_x_.data();
    const double* ys = slot_y_.data();
    constexpr std::size_t kBlock = 64;
    std::uint32_t kept[kBlock + kStep];
    std::size_t n = 0, looked_at = 0;
    const auto flush = [&] {
      std::size_t inside = 0;
      for (std::size_t i = 0; i < n; ++i) {
        kept[inside] = kept[i];
        inside += static_cast<std::size_t>(all_axes.contains(slot_mean(kept[i])));
      }
      if (inside > 0) f(static_cast<const std::uint32_t*>(kept), inside);
      n = 0;
    };
    grid_.for_each_row(b.cells, [&](std::size_t begin, std::size_t end) {
      looked_at += end - begin;
      // At least one step, even for an empty row: rows of 0 to kStep slots then take the same path.
      std::size_t first = begin;
      do {
        const std::size_t left = std::min(end - first, kStep);  // 0 for an empty row
        const unsigned bits = test.inside(xs + first, ys + first) & keep(first) & ((1u << left) - 1u);
        n += append_slots(kept + n, first, bits);
        if (n > kBlock) flush();  // rare: a crowded box
        first += kStep;
      } while (first < end);
    });
    flush();
    return looked_at;
  }

  // The box of half-widths sqrt(U P_aa) on every state axis a around a head's mean m: a mean x
  // outside it, (x - m)_a^2 > U P_aa on some axis, cannot pass the head's gate, since
  // d' P^-1 d >= d_a^2 / P_aa. Compared squared, so no root is taken, with the bound widened by
  // the same relative 1e-6 as the indexed axes' half-widths. A bound that is NaN admits all (the
  // head's gate then admits nothing: its covariance is not positive definite). It refers to the
  // head's slot and copies nothing, so a dynamic-size box does not allocate; the fixed sizes keep
  // their bounds.
  class AxisBox {
   public:
    AxisBox(Eigen::Map<const StateVector<NX>> m, PackedCovariance P, double U)
        : m_(m), P_(P), scale_(U * (1.0 + 1e-6) * (1.0 + 1e-6)) {
      if constexpr (NX != Eigen::Dynamic)
        for (int a = 0; a < NX; ++a) bound_[static_cast<std::size_t>(a)] = scale_ * P(a, a);
    }
    template <class Mean>
    bool contains(const Mean& x) const {
      bool inside = true;
      for (Eigen::Index a = 0; a < m_.size(); ++a) {
        const double d = x[a] - m_[a];
        inside &= !(d * d > bound(a));  // a NaN bound admits
      }
      return inside;
    }

   private:
    double bound(Eigen::Index a) const {
      if constexpr (NX != Eigen::Dynamic)
        return bound_[static_cast<std::size_t>(a)];
      else
        return scale_ * P_(a, a);
    }
    Eigen::Map<const StateVector<NX>> m_;
    PackedCovariance P_;
    double scale_;
    std::array<double, NX == Eigen::Dynamic ? 1 : NX> bound_{};
  };

  // visit_box's keep masks for the kStep slots from `first`: bit i is set when slot first + i
  // is not yet merged (unmerged_bits) or is lighter than rank r (lighter_bits). With SSE2 the
  // four flags or ranks are compared at once.
  unsigned unmerged_bits(std::size_t first) const {
#if defined(__SSE2__)
    std::int32_t flags;
    static_assert(kStep == 4 && sizeof(flags) == kStep);
    std::memcpy(&flags, used_.data() + first, sizeof(flags));
    const __m128i zero = _mm_cmpeq_epi8(_mm_cvtsi32_si128(flags), _mm_setzero_si128());
    return static_cast<unsigned>(_mm_movemask_epi8(zero)) & 0xfu;
#else
    unsigned bits = 0;
    for (std::size_t i = 0; i < kStep; ++i) bits |= static_cast<unsigned>(used_[first + i] == 0) << i;
    return bits;
#endif
  }
  unsigned lighter_bits(std::size_t first, std::uint32_t r) const {
#if defined(__SSE2__)
    // An unsigned comparison as a signed one, both sides offset by 2^31.
    const __m128i bias = _mm_set1_epi32(std::numeric_limits<std::int32_t>::min());
    const __m128i ranks =
        _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(slot_rank_.data() + first)), bias);
    const __m128i heavier_bound = _mm_xor_si128(_mm_set1_epi32(static_cast<std::int32_t>(r)), bias);
    return static_cast<unsigned>(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpgt_epi32(ranks, heavier_bound))));
#else
    unsigned bits = 0;
    for (std::size_t i = 0; i < kStep; ++i) bits |= static_cast<unsigned>(slot_rank_[first + i] > r) << i;
    return bits;
#endif
  }

  // The box test of one step: bit i of inside(x, y) is set when (x[i], y[i]) lies in the box
  // |x - c0| <= h0, |y - c1| <= h1. A NaN coordinate fails it.
  class BoxTest {
   public:
    BoxTest(double c0, double h0, double c1, double h1)
#if defined(__SSE2__)
        : c0_(_mm_set1_pd(c0)), h0_(_mm_set1_pd(h0)), c1_(_mm_set1_pd(c1)), h1_(_mm_set1_pd(h1)) {
    }
    unsigned inside(const double* x, const double* y) const {
      const auto pair = [&](std::size_t i) {
        const __m128d abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(0x7fffffffffffffffLL));
        const __m128d dx = _mm_and_pd(_mm_sub_pd(_mm_loadu_pd(x + i), c0_), abs_mask);
        const __m128d dy = _mm_and_pd(_mm_sub_pd(_mm_loadu_pd(y + i), c1_), abs_mask);
        return static_cast<unsigned>(
            _mm_movemask_pd(_mm_and_pd(_mm_cmple_pd(dx, h0_), _mm_cmple_pd(dy, h1_))));
      };
      return pair(0) | pair(2) << 2;
    }

   private:
    __m128d c0_, h0_, c1_, h1_;
#else
        : c0_(c0), h0_(h0), c1_(c1), h1_(h1) {
    }
    unsigned inside(const double* x, const double* y) const {
      unsigned bits = 0;
      for (std::size_t i = 0; i < kStep; ++i)
        bits |= static_cast<unsigned>(std::abs(x[i] - c0_) <= h0_ && std::abs(y[i] - c1_) <= h1_) << i;
      return bits;
    }

   private:
    double c0_, h0_, c1_, h1_;
#endif
  };

  // Writes first + i for every set bit i of `bits` (kStep bits) to out, in order, and returns
  // their number; it may write up to kStep values.
  static std::size_t append_slots(std::uint32_t* out, std::size_t first, unsigned bits) {
#if defined(__SSE2__)
    // The set bits' positions for every 4-bit pattern, and their number. A constant table: a
    // static initialised by intrinsics is guarded, a test on every call.
    alignas(16) static constexpr std::uint32_t kPositions[16][4] = {
        {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0},
        {1, 2, 0, 0}, {0, 1, 2, 0}, {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
        {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
    static constexpr unsigned char kCount[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
    static_assert(kStep == 4);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out),
                     _mm_add_epi32(_mm_set1_epi32(static_cast<int>(first)),
                                   _mm_load_si128(reinterpret_cast<const __m128i*>(kPositions[bits]))));
    return kCount[bits];
#else
    std::size_t n = 0;
    for (std::size_t i = 0; i < kStep; ++i) {
      out[n] = static_cast<std::uint32_t>(first + i);
      n += (bits >> i) & 1u;
    }
    return n;
#endif
  }

  std::size_t stride() const {
    return NX == Eigen::Dynamic ? nx_ : static_cast<std::size_t>(NX);
  }
  Eigen::Map<const StateVector<NX>> slot_mean(std::size_t k) const {
    return {slot_mean_.data() + k * stride(), static_cast<Eigen::Index>(nx_)};
  }
  Eigen::Map<StateVector<NX>> slot_mean(std::size_t k) {
    return {slot_mean_.data() + k * stride(), static_cast<Eigen::Index>(nx_)};
  }
  std::size_t packed_stride() const {
    return stride() * (stride() + 1) / 2;
  }
  PackedCovariance slot_cov(std::size_t k) const {
    return {slot_cov_.data() + k * packed_stride(), static_cast<Eigen::Index>(nx_)};
  }
  void set_slot_cov(std::size_t k, const StateCovariance<NX>& P) {
    double* out = slot_cov_.data() + k * packed_stride();
    const auto n = static_cast<Eigen::Index>(stride());
    for (Eigen::Index j = 0; j < n; ++j)
      for (Eigen::Index i = j; i < n; ++i) *out++ = P(i, j);
  }

  // The head loop visits ranks in weight order, scattered in memory, and would wait on every
  // load. So it fetches in three stages ahead of itself: a later head's component and slot; the
  // grid row starts of its box; the slots of those rows. Heads found merged by then are skipped.
  static constexpr std::size_t kFetchAheadFrom = 8192;
  static constexpr std::size_t kFetchComponentAhead = 24;
  static constexpr std::size_t kFetchRowsAhead = 12;
  static constexpr std::size_t kFetchSlotsAhead = 4;
  void prefetch_ahead(const std::vector<Component>& in, std::size_t a, double U, int axis0, int axis1) {
#if defined(__GNUC__) || defined(__clang__)
    const std::size_t J = in.size();
    if (a + kFetchComponentAhead < J) {
      const std::size_t b = a + kFetchComponentAhead;
      const std::size_t k = slot_of_rank_[b];
      prefetch_slot(k);
      __builtin_prefetch(used_.data() + k);
    }
    if (a + kFetchRowsAhead < J) {
      const std::size_t b = a + kFetchRowsAhead;
      const std::size_t k = slot_of_rank_[b];
      auto& staged = staged_[b % kStages];
      staged.valid = !used_[k];
      if (staged.valid) {
        staged.cells = box_of(k, U, axis0, axis1).cells;
        grid_.prefetch_rows(staged.cells);
      }
    }
    if (a + kFetchSlotsAhead < J) {
      const auto& staged = staged_[(a + kFetchSlotsAhead) % kStages];
      if (staged.valid)
        grid_.for_each_row(staged.cells, [&](std::size_t begin, std::size_t end) {
          if (end == begin) return;
          for (const double* xs : {slot_x_.data(), slot_y_.data()}) {
            for (const double* p = xs + begin; p < xs + end; p += 8) __builtin_prefetch(p);
            __builtin_prefetch(xs + end - 1);
          }
          __builtin_prefetch(used_.data() + begin);
        });
    }
#else
    (void)in, (void)a, (void)U, (void)axis0, (void)axis1;
#endif
  }
  struct StagedBox {
    bool valid = false;
    GridIndex::CellRange cells;
  };
  static constexpr std::size_t kStages = 16;  // > kFetchRowsAhead - kFetchSlotsAhead
  StagedBox staged_[kStages];

  static constexpr std::size_t kPrefetchAhead = 8;
  static constexpr std::size_t kMinPerChunk = 1024;

  void prefetch_slot(std::size_t k) const {
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(slot_mean_.data() + k * stride());
    const double* P = slot_cov_.data() + k * packed_stride();
    for (std::size_t e = 0; e < packed_stride(); e += 8) __builtin_prefetch(P + e);
    __builtin_prefetch(P + packed_stride() - 1);
#else
    (void)k;
#endif
  }

  static void prefetch(const Component& c) {
#if defined(__GNUC__) || defined(__clang__)
    const char* p = reinterpret_cast<const char*>(&c);
    for (std::size_t b = 0; b < sizeof(Component); b += 64) __builtin_prefetch(p + b);
#else
    (void)c;
#endif
  }

  // The grid over the components' positions on the two axes, and each component's rank, mean and
  // covariance copied in the grid's cell order, so that a box search, and the pass over every
  // component in merge_in_passes, read memory in order. Only emit_heads reads `in` again.
  // build_grid first (it needs no ranks), then index.
  void build_grid(const std::vector<Component>& in, int axis0, int axis1) {
    const std::size_t J = in.size();
    x_.resize(J);
    y_.resize(axis1 >= 0 ? J : 0);
    for (std::size_t i = 0; i < J; ++i) {
      x_[i] = in[i].m[axis0];
      if (axis1 >= 0) y_[i] = in[i].m[axis1];
    }
    grid_.build(x_.data(), axis1 >= 0 ? y_.data() : nullptr, J);
  }
  void index(const std::vector<Component>& in, int axis0, int axis1, std::size_t threads) {
    const std::size_t J = in.size();
    nx_ = static_cast<std::size_t>(in.front().m.size());
    rank_.resize(J);
    const ChunkPlan plan = chunk_plan(J, threads, kMinPerChunk);
    parallel_chunks(J, plan, [&](std::size_t, std::size_t first, std::size_t last) {
      for (std::size_t a = first; a < last; ++a) rank_[order_[a].index] = static_cast<std::uint32_t>(a);
    });
    const auto& items = grid_.items();
    slot_rank_.resize(J + kStep);  // padded for visit_box
    slot_mean_.resize(J * nx_);
    slot_x_.resize(J + kStep);
    slot_y_.resize(J + kStep);
    slot_of_rank_.resize(J);
    slot_cov_.resize(J * packed_stride());
    parallel_chunks(J, plan, [&](std::size_t, std::size_t first, std::size_t last) {
      for (std::size_t k = first; k < last; ++k) {
        if (k + kPrefetchAhead < last) prefetch(in[items[k + kPrefetchAhead]]);
        const std::uint32_t i = items[k];
        slot_rank_[k] = rank_[i];
        slot_of_rank_[rank_[i]] = static_cast<std::uint32_t>(k);
        // As Eigen assignments the copies inline for the fixed-size types (std::copy_n, even of
        // a constant length, called memmove). What remains of this loop's cost is the reads.
        slot_mean(k) = in[i].m;
        slot_x_[k] = in[i].m[axis0];
        slot_y_[k] = axis1 >= 0 ? in[i].m[axis1] : 0.0;
        set_slot_cov(k, in[i].P);
      }
    });
  }

  // order_[0, count): the `count` heaviest components, heaviest first, ties by position (NaN
  // weights count as -inf).
  // With `total`, also the sum of all the weights in index order (NaN if any is NaN). `beside` is
  // called once, on a second thread while the (serial) sort runs if there are threads to share.
  template <class Beside = void (*)()>
  void rank_by_weight(
      const std::vector<Component>& components, std::size_t count, std::size_t threads,
      double* total = nullptr, Beside&& beside = [] {}) {
    rank_weights(
        components.size(), [&](std::size_t i) { return components[i].w; }, count, threads, total,
        std::forward<Beside>(beside));
  }
  // rank_by_weight over n weights weight(0) .. weight(n - 1).
  template <class Weight, class Beside = void (*)()>
  void rank_weights(
      std::size_t n, Weight&& weight, std::size_t count, std::size_t threads, double* total = nullptr,
      Beside&& beside = [] {}) {
    order_.resize(n);
    const ChunkPlan plan = chunk_plan(n, threads, kMinPerChunk);
    std::atomic<bool> any_nan{false};
    parallel_chunks(n, plan, [&](std::size_t, std::size_t first, std::size_t last) {
      bool nan = false;
      for (std::size_t i = first; i < last; ++i) {
        const double w = weight(i);
        nan = nan || w != w;
        order_[i] = {w == w ? w : -std::numeric_limits<double>::infinity(), static_cast<std::uint32_t>(i)};
      }
      if (nan) any_nan = true;
    });
    if (total) {
      *total = 0.0;
      for (const WeightRank& r : order_) *total += r.w;
      if (any_nan) *total = std::numeric_limits<double>::quiet_NaN();
    }
    if (plan.threads > 1) {
      parallel_chunks(2, {2, 2}, [&](std::size_t c, std::size_t, std::size_t) {
        if (c == 0)
          sort_by_weight(order_, order_scratch_, order_ends_);
        else
          beside();
      });
    } else {
      sort_by_weight(order_, order_scratch_, order_ends_);
      beside();
    }
    if (count < n) order_.resize(count);
  }

  std::size_t parallel_merge_from_, serial_passes_from_;
  std::vector<WeightRank> order_, order_scratch_;
  std::vector<std::uint32_t> order_ends_;  // sort_by_weight's working space
  std::vector<std::uint32_t> rank_, members_, slot_rank_, slot_of_rank_, admitted_, admitted_count_;
  std::vector<std::size_t> head_begin_, admitted_begin_;
  std::vector<std::uint64_t> admitted_slots_;
  std::vector<PerChunk<std::vector<std::uint32_t>>> admitted_parts_;
  std::vector<double> x_, y_, slot_mean_, slot_cov_;
  std::vector<double> slot_x_, slot_y_;  // the indexed coordinates, in slot order
  std::size_t nx_ = 0;
  std::vector<unsigned char> used_;
  GridIndex grid_;
  // Per head (head order): its slot in grid_. Valid after a merge with with_slots_.
  std::vector<std::uint32_t> head_slot_, head_at_slot_, spatial_order_, slot_of_index_;
  std::vector<double> head_w_;  // per head (head order): the sum of its members' weights
  double scale_ = 1.0;          // the cap's rescaling of the heads emit_heads keeps
  bool with_slots_ = false;
  // A merge of at most this many heads emits them in spatial order (placed_), not in head order:
  // reduce()'s J_max, as no cap follows; 0 for merge() called by itself.
  std::size_t place_up_to_ = 0;
  bool placed_ = false;
  std::vector<Component> merged_, kept_;
  std::size_t merged_count_ = 0;  // the heads in merged_ after merge_placing (it may hold more)
  bool spare_is_merged_ = false;  // which of the two spare() is (a flag, so copies stay right)
};

// Greedy merge by brute force: O(J^2). The reference the faster bucketed merge is tested against.
template <int NX>
std::vector<GmComponent<NX>> merge_brute_force(std::vector<GmComponent<NX>> components, double U) {
  MixtureReducer<NX> reducer;
  std::vector<GmComponent<NX>> out;
  reducer.merge(components, U, -1, -1, out);
  return out;
}

// The greedy merge of merge_brute_force with each head's candidates looked up in a grid over
// the state axes axis0 and axis1 (axis1 < 0: one axis): the same result in about J log J.
template <int NX>
std::vector<GmComponent<NX>> merge_bucketed(
    std::vector<GmComponent<NX>> components, double U, int axis0, int axis1, std::size_t threads = 1,
    std::size_t parallel_merge_from = MixtureReducer<NX>::kDefaultParallelMergeFrom,
    std::size_t serial_passes_from = MixtureReducer<NX>::kDefaultSerialPassesFrom) {
  MixtureReducer<NX> reducer(parallel_merge_from, serial_passes_from);
  std::vector<GmComponent<NX>> out;
  reducer.merge(components, U, axis0, axis1, out, threads);
  return out;
}

// Keeps the J_max heaviest and rescales them so the total mass is unchanged.
template <int NX>
void cap(std::vector<GmComponent<NX>>& components, std::size_t J_max) {
  MixtureReducer<NX>().cap(components, J_max);
}

// The merge tests every pair; axes given (axis0 >= 0) only put the result in reduce()'s spatial order.
template <int NX>
void reduce_brute_force(std::vector<GmComponent<NX>>& components, const ReductionParameters& params,
                        int axis0 = -1, int axis1 = -1) {
  MixtureReducer<NX>().reduce(components, params, axis0, axis1, 1, false, MergeSearch::kEveryPair);
}

// reduce_brute_force with the bucketed merge: the same result.
template <int NX>
void reduce_bucketed(std::vector<GmComponent<NX>>& components, const ReductionParameters& params, int axis0,
                     int axis1) {
  MixtureReducer<NX>().reduce(components, params, axis0, axis1);
}

}  // namespace imfphd
