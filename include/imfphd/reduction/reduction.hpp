#pragma once
// Mixture reduction of Vo & Ma (2006) Table II: prune, greedy merge, cap (ALGORITHMS.md section 2).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "imfphd/filters/gm_component.hpp"
#include "imfphd/models/filter_parameters.hpp"
#include "imfphd/spatial/grid_index.hpp"

namespace imfphd {

// Drops every component with w < T; the dropped mass is not redistributed.
template <int NX>
void prune(std::vector<GmComponent<NX>>& components, double T) {
  std::erase_if(components, [T](const GmComponent<NX>& c) { return !(c.w >= T); });
}

// Indices ordered by descending weight, ties by position: the order the greedy merge visits.
template <int NX>
std::vector<std::size_t> order_by_weight(const std::vector<GmComponent<NX>>& components) {
  std::vector<std::size_t> order(components.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return components[a].w > components[b].w; });
  return order;
}

// Moment-matched merge of the components at `members` (the first is the heaviest, whose label
// is kept). Per-model moments are merged too when the components carry them (section 3, step 6).
template <int NX>
GmComponent<NX> merge_members(const std::vector<GmComponent<NX>>& components,
                              const std::vector<std::size_t>& members) {
  const GmComponent<NX>& head = components[members.front()];
  GmComponent<NX> out;
  out.label = head.label;
  out.w = 0.0;
  out.m = StateVector<NX>::Zero(head.m.size());
  for (std::size_t i : members) {
    out.w += components[i].w;
    out.m += components[i].w * components[i].m;
  }
  out.m /= out.w;
  out.P = StateCovariance<NX>::Zero(head.P.rows(), head.P.cols());
  for (std::size_t i : members) {
    const StateVector<NX> d = components[i].m - out.m;
    out.P += components[i].w * (components[i].P + d * d.transpose());
  }
  out.P /= out.w;
  symmetrize(out.P);

  const std::size_t L = head.models.size();
  if (L == 0) return out;
  out.models.resize(L);
  for (std::size_t u = 0; u < L; ++u) {
    auto& mu = out.models[u];
    double mass = 0.0;
    mu.m = StateVector<NX>::Zero(head.m.size());
    for (std::size_t i : members) {
      const double a = components[i].w * components[i].models[u].theta;
      mass += a;
      mu.m += a * components[i].models[u].m;
    }
    mu.theta = mass / out.w;
    if (mass > 0.0) {
      mu.m /= mass;
      mu.P = StateCovariance<NX>::Zero(head.P.rows(), head.P.cols());
      for (std::size_t i : members) {
        const double a = components[i].w * components[i].models[u].theta;
        const StateVector<NX> d = components[i].models[u].m - mu.m;
        mu.P += a * (components[i].models[u].P + d * d.transpose());
      }
      mu.P /= mass;
      symmetrize(mu.P);
    } else {
      mu.m = out.m;
      mu.P = out.P;
    }
  }
  return out;
}

// Squared Mahalanobis distance test (m_i - m_j)' P_j^-1 (m_i - m_j) <= U, with P_j factored once.
template <int NX>
class MergeGate {
 public:
  MergeGate(const GmComponent<NX>& head, double U) : m_(head.m), llt_(head.P), U_(U) {}
  bool admits(const GmComponent<NX>& c) const {
    const StateVector<NX> d = c.m - m_;
    return d.dot(llt_.solve(d)) <= U_;
  }

 private:
  StateVector<NX> m_;
  Eigen::LLT<StateCovariance<NX>> llt_;
  double U_;
};

// Greedy merge by brute force: O(J^2). The reference the faster bucketed merge is tested against.
template <int NX>
std::vector<GmComponent<NX>> merge_brute_force(const std::vector<GmComponent<NX>>& components, double U) {
  const std::vector<std::size_t> order = order_by_weight(components);
  std::vector<bool> used(components.size(), false);
  std::vector<GmComponent<NX>> merged;
  std::vector<std::size_t> members;
  for (std::size_t a = 0; a < order.size(); ++a) {
    const std::size_t j = order[a];
    if (used[j]) continue;
    const MergeGate<NX> gate(components[j], U);
    members.assign(1, j);
    used[j] = true;
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      const std::size_t i = order[b];
      if (!used[i] && gate.admits(components[i])) {
        used[i] = true;
        members.push_back(i);
      }
    }
    merged.push_back(merge_members(components, members));
  }
  return merged;
}

// The greedy merge of merge_brute_force with the candidates of each head looked up in a grid over
// two state axes (axis1 < 0: one axis). A component i can pass the head j's test only if
// (m_i - m_j)_a^2 <= U P_j,aa on every axis a (d' P^-1 d >= d_a^2 / P_aa), so only the box of
// half-widths sqrt(U P_aa) (widened by a relative 1e-6 against round-off) is searched. The
// candidates are tested in the heaviest-first order, so heads, members and merged moments are
// exactly those of merge_brute_force.
template <int NX>
std::vector<GmComponent<NX>> merge_bucketed(const std::vector<GmComponent<NX>>& components, double U,
                                            int axis0, int axis1) {
  const std::size_t J = components.size();
  if (!(U < std::numeric_limits<double>::infinity()) || axis0 < 0) return merge_brute_force(components, U);
  const std::vector<std::size_t> order = order_by_weight(components);
  std::vector<std::uint32_t> rank(J);
  for (std::size_t a = 0; a < J; ++a) rank[order[a]] = static_cast<std::uint32_t>(a);
  std::vector<double> x(J), y(axis1 >= 0 ? J : 0);
  for (std::size_t i = 0; i < J; ++i) {
    x[i] = components[i].m[axis0];
    if (axis1 >= 0) y[i] = components[i].m[axis1];
  }
  GridIndex grid;
  grid.build(x.data(), axis1 >= 0 ? y.data() : nullptr, J);

  const auto half_width = [U](const StateCovariance<NX>& P, int axis) {
    const double h = std::sqrt(U * P(axis, axis)) * (1.0 + 1e-6);
    return h >= 0.0 ? h : std::numeric_limits<double>::infinity();
  };
  std::vector<bool> used(J, false);
  std::vector<GmComponent<NX>> merged;
  std::vector<std::size_t> members;
  std::vector<std::uint32_t> candidates;
  for (std::size_t a = 0; a < J; ++a) {
    const std::size_t j = order[a];
    if (used[j]) continue;
    const GmComponent<NX>& head = components[j];
    const MergeGate<NX> gate(head, U);
    members.assign(1, j);
    used[j] = true;
    const double h0 = half_width(head.P, axis0);
    const double h1 = axis1 >= 0 ? half_width(head.P, axis1) : 0.0;
    const double c1 = axis1 >= 0 ? head.m[axis1] : 0.0;
    candidates.clear();
    grid.visit(head.m[axis0] - h0, head.m[axis0] + h0, c1 - h1, c1 + h1, [&](std::uint32_t i) {
      if (!used[i]) candidates.push_back(rank[i]);
    });
    std::sort(candidates.begin(), candidates.end());
    for (std::uint32_t r : candidates) {
      const std::size_t i = order[r];
      if (gate.admits(components[i])) {
        used[i] = true;
        members.push_back(i);
      }
    }
    merged.push_back(merge_members(components, members));
  }
  return merged;
}

// Keeps the J_max heaviest and rescales them so the total mass is unchanged (as Vo's code does).
template <int NX>
void cap(std::vector<GmComponent<NX>>& components, std::size_t J_max) {
  if (components.size() <= J_max) return;
  double before = 0.0;
  for (const auto& c : components) before += c.w;
  const std::vector<std::size_t> order = order_by_weight(components);
  std::vector<GmComponent<NX>> kept;
  kept.reserve(J_max);
  double after = 0.0;
  for (std::size_t a = 0; a < J_max; ++a) {
    kept.push_back(std::move(components[order[a]]));
    after += kept.back().w;
  }
  if (after > 0.0)
    for (auto& c : kept) c.w *= before / after;
  components = std::move(kept);
}

template <int NX>
void reduce_brute_force(std::vector<GmComponent<NX>>& components, const ReductionParameters& params) {
  prune(components, params.prune_threshold);
  components = merge_brute_force(components, params.merge_threshold);
  cap(components, params.max_components);
}

// reduce_brute_force with the bucketed merge: the same result.
template <int NX>
void reduce_bucketed(std::vector<GmComponent<NX>>& components, const ReductionParameters& params, int axis0,
                     int axis1) {
  prune(components, params.prune_threshold);
  components = merge_bucketed(components, params.merge_threshold, axis0, axis1);
  cap(components, params.max_components);
}

}  // namespace imfphd
