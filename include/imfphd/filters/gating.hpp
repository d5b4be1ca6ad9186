#pragma once
// Gating (ALGORITHMS.md section 2): a pair (component j, measurement z) is scored only when the
// innovation's squared Mahalanobis distance is below chi2inv(P_G, nz) under at least one noise
// model (for IMF and the mixture filter the gate is the union of the per-model gates). The
// scored pairs are kept per component (CSR layout), each with log q^u for every model u.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "imfphd/core/parallel_for.hpp"
#include "imfphd/gaussian/kalman.hpp"
#include "imfphd/spatial/grid_index.hpp"

namespace imfphd {

template <int NZ>
using MeasurementColumns = Eigen::Matrix<double, NZ, Eigen::Dynamic>;

struct GatedPairs {
  std::size_t models = 1;            // L
  std::vector<std::size_t> offsets;  // component j owns pairs offsets[j] .. offsets[j+1]-1
  // Each pair's measurement: its index, or with in_slots its slot in the gating grid's cell order
  // (GatingWorkspace::slot_z). A component's pairs are in increasing measurement index either way.
  std::vector<std::uint32_t> z;
  std::vector<double> log_q;  // L entries per pair: log N(z; eta^u, S^u)
  bool in_slots = false;

  std::size_t pair_count() const { return z.size(); }
  const double* log_q_of(std::size_t pair) const { return log_q.data() + pair * models; }
};

// The squared Mahalanobis distance of z from each valid model's eta (d2[u], for u below
// kModelsWithDistances) and the least of them: the union of the per-model gates holds z when
// that least one is within the threshold.
inline constexpr std::size_t kModelsWithDistances = 16;
// LS > 0 fixes the model count L at compile time, so that the loops over the models unroll.
template <std::size_t LS = 0, class Terms, int NZ>
double least_distance_squared(const Terms* t, std::size_t run_time_L, const MeasurementVector<NZ>& z,
                              double* d2) {
  const std::size_t L = LS > 0 ? LS : run_time_L;
  double d2_min = std::numeric_limits<double>::infinity();
  for (std::size_t u = 0; u < L; ++u) {
    if (!t[u].valid) continue;
    const double d = t[u].distance_squared(z);
    if (u < kModelsWithDistances) d2[u] = d;
    d2_min = std::min(d2_min, d);
  }
  return d2_min;
}

// Records the pair (j, z) with log q^u for every model, from the distances d2 of
// least_distance_squared.
template <std::size_t LS = 0, class Terms, int NZ>
void record_pair(const Terms* t, std::size_t run_time_L, const MeasurementVector<NZ>& z, const double* d2,
                 std::uint32_t index, GatedPairs& out) {
  const std::size_t L = LS > 0 ? LS : run_time_L;
  out.z.push_back(index);
  for (std::size_t u = 0; u < L; ++u)
    out.log_q.push_back(
        t[u].valid ? t[u].log_likelihood_at(u < kModelsWithDistances ? d2[u] : t[u].distance_squared(z))
                   : -std::numeric_limits<double>::infinity());
}

// terms[j * L + u] are component j's innovation terms under model u (InnovationTerms, or
// UpdateTerms, which hold them).
template <int NX, int NZ, class Terms>
void score_pair(const std::vector<Terms>& terms, std::size_t j, std::size_t L, const MeasurementVector<NZ>& z,
                double threshold, std::uint32_t index, GatedPairs& out) {
  const Terms* t = terms.data() + j * L;
  double d2[kModelsWithDistances];
  if (least_distance_squared(t, L, z, d2) <= threshold) record_pair(t, L, z, d2, index, out);
}

// Every component against every measurement: the exact reference for the indexed gate.
template <int NX, int NZ, class Terms>
void gate_brute_force(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                      double threshold, GatedPairs& out) {
  out.models = L;
  out.in_slots = false;
  out.z.clear();
  out.log_q.clear();
  const std::size_t J = L == 0 ? 0 : terms.size() / L;
  out.offsets.assign(J + 1, 0);
  double d2[kModelsWithDistances] = {};  // written for every valid model before it is read
  for (std::size_t j = 0; j < J; ++j) {
    const Terms* t = terms.data() + j * L;
    for (Eigen::Index i = 0; i < Z.cols(); ++i) {
      const MeasurementVector<NZ> z = Z.col(i);
      if (least_distance_squared(t, L, z, d2) <= threshold)
        record_pair(t, L, z, d2, static_cast<std::uint32_t>(i), out);
    }
    out.offsets[j + 1] = out.z.size();
  }
}

template <int NX, int NZ, class Terms>
GatedPairs gate_brute_force(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                            double threshold) {
  GatedPairs out;
  gate_brute_force<NX, NZ>(terms, L, Z, threshold, out);
  return out;
}

// What indexed gating keeps between scans so that it does not allocate once grown.
struct GatingWorkspace {
  GridIndex grid;
  std::vector<double> x, y;
  // The coordinates again in the grid's cell order (grid.items()), so that a gate box's rows
  // are read in order.
  std::vector<double> slot_x, slot_y;
  // The measurement columns in the same order (Z.rows() doubles per slot). Pairs that name their
  // slot (PairIndex::kSlot) read them from here: the components come in spatial order, so their
  // measurements then lie near each other in memory, where by index they lay anywhere in a scan
  // far larger than the cache.
  std::vector<double> slot_z;
  std::vector<PerChunk<GatedPairs>> parts;  // per chunk
  std::vector<std::size_t> pair_base;       // per chunk: its first pair in the joined list
};

// The scan's measurements in a grid over their first one or two coordinates.
template <int NZ>
void index_measurements(const MeasurementColumns<NZ>& Z, GatingWorkspace& ws) {
  const auto M = static_cast<std::size_t>(Z.cols());
  ws.x.resize(M);
  ws.y.resize(M);
  for (std::size_t i = 0; i < M; ++i) {
    ws.x[i] = Z(0, static_cast<Eigen::Index>(i));
    if (Z.rows() > 1) ws.y[i] = Z(1, static_cast<Eigen::Index>(i));
  }
  ws.grid.build(ws.x.data(), Z.rows() > 1 ? ws.y.data() : nullptr, M);
  const auto& items = ws.grid.items();
  ws.slot_x.resize(M);
  ws.slot_y.resize(M);
  const auto rows = static_cast<std::size_t>(Z.rows());
  ws.slot_z.resize(M * rows);
  for (std::size_t s = 0; s < M; ++s) {
    ws.slot_x[s] = ws.x[items[s]];
    ws.slot_y[s] = Z.rows() > 1 ? ws.y[items[s]] : 0.0;
    std::copy_n(Z.data() + items[s] * rows, rows, ws.slot_z.data() + s * rows);
  }
}

// What a gated pair records of its measurement (GatedPairs::z): its index in the scan, or its
// slot in the gating grid's cell order when the grid is built (else still its index).
enum class PairIndex { kMeasurement, kSlot };

// The bounding box, on the first one or two measurement axes, of component j's gate: the ellipse
// (z - eta)' S^-1 (z - eta) <= gamma lies within |z_k - eta_k| <= sqrt(gamma S_kk); the box is
// the union over the models, widened by a relative 1e-6 so round-off in S^-1 cannot lose a pair.
// With one axis the second interval is unbounded. No valid model: an empty box.
struct GateBox {
  double lo[2], hi[2];
  bool holds(double x, double y) const {  // without branches
    return static_cast<bool>(static_cast<unsigned>(x >= lo[0]) & static_cast<unsigned>(x <= hi[0]) &
                             static_cast<unsigned>(y >= lo[1]) & static_cast<unsigned>(y <= hi[1]));
  }
};
template <std::size_t LS = 0, class Terms>
GateBox gate_box(const Terms* t, std::size_t run_time_L, double threshold, bool two_d) {
  const std::size_t L = LS > 0 ? LS : run_time_L;
  const double inf = std::numeric_limits<double>::infinity();
  GateBox box{{inf, two_d ? inf : -inf}, {-inf, two_d ? -inf : inf}};
  bool any = false;
  for (std::size_t u = 0; u < L; ++u) {
    if (!t[u].valid) continue;
    any = true;
    for (int k = 0; k < (two_d ? 2 : 1); ++k) {
      double half = std::sqrt(threshold * t[u].S_diag[k]) * (1.0 + 1e-6);
      if (!(half >= 0.0)) half = inf;
      box.lo[k] = std::min(box.lo[k], t[u].eta[k] - half);
      box.hi[k] = std::max(box.hi[k], t[u].eta[k] + half);
    }
  }
  if (!any) box.lo[1] = inf, box.hi[1] = -inf;
  return box;
}

// Components first..last-1 against the measurements in their gates' bounding boxes (gate_box).
// The measurements of the cells the box meets are box-tested first, row by row in cell order and
// without branches (whether one lies in the box is a coin toss); only those inside are scored,
// in increasing measurement index with score_pair, so the pairs (and every number computed from
// them) are exactly those of gate_brute_force, each naming its measurement as `index` says.
template <int NX, int NZ, class Terms>
void gate_range_indexed(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                        double threshold, const GatingWorkspace& ws, std::size_t first, std::size_t last,
                        GatedPairs& out, PairIndex index = PairIndex::kMeasurement) {
  out.models = L;
  out.in_slots = index == PairIndex::kSlot;
  out.z.clear();
  out.log_q.clear();
  out.offsets.assign(last - first + 1, 0);
  // Each candidate as (measurement index) << 32 | slot: sorted, they are in index order, and each
  // column is read from its slot.
  thread_local std::vector<std::uint64_t> candidates;
  const bool two_d = Z.rows() > 1;
  const std::uint32_t* items = ws.grid.items().data();
  const double* xs = ws.slot_x.data();
  const double* ys = ws.slot_y.data();
  const Eigen::Map<const MeasurementColumns<NZ>> slot_z(ws.slot_z.data(), Z.rows(), Z.cols());
  for (std::size_t j = first; j < last; ++j) {
    const GateBox box = gate_box(terms.data() + j * L, L, threshold, two_d);
    const GridIndex::CellRange cells =
        ws.grid.cells_meeting(box.lo[0], box.hi[0], two_d ? box.lo[1] : 0.0, two_d ? box.hi[1] : 0.0);
    std::size_t n = 0;
    ws.grid.for_each_row(cells, [&](std::size_t begin, std::size_t end) {
      if (candidates.size() < n + (end - begin)) candidates.resize(2 * (n + (end - begin)));
      std::uint64_t* out_slot = candidates.data() + n;
      std::size_t kept = 0;
      for (std::size_t s = begin; s < end; ++s) {
        out_slot[kept] = std::uint64_t{items[s]} << 32 | s;
        kept += static_cast<std::size_t>(box.holds(xs[s], ys[s]));
      }
      n += kept;
    });
    std::sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(n));
    for (std::size_t c = 0; c < n; ++c) {
      const auto slot = static_cast<std::uint32_t>(candidates[c]);
      const MeasurementVector<NZ> z = slot_z.col(static_cast<Eigen::Index>(slot));
      score_pair<NX, NZ>(terms, j, L, z, threshold,
                         index == PairIndex::kSlot ? slot : static_cast<std::uint32_t>(candidates[c] >> 32),
                         out);
    }
    out.offsets[j - first + 1] = out.z.size();
  }
}

// Below this many measurements gate_indexed builds no grid: every component box-tests every
// measurement (gate_scanned).
inline constexpr std::size_t kIndexMeasurementsFrom = 32;

// Every component against every measurement, as gate_brute_force, but a pair is scored only if
// the measurement lies in the component's gate box: two comparisons per axis rule out most pairs,
// where the per-model distances cost far more. The same pairs as gate_brute_force.
template <std::size_t LS, int NX, int NZ, class Terms>
void gate_scanned_models(const std::vector<Terms>& terms, std::size_t run_time_L,
                         const MeasurementColumns<NZ>& Z, double threshold, GatedPairs& out) {
  const std::size_t L = LS > 0 ? LS : run_time_L;
  out.models = L;
  out.in_slots = false;
  out.z.clear();
  out.log_q.clear();
  const std::size_t J = L == 0 ? 0 : terms.size() / L;
  out.offsets.assign(J + 1, 0);
  const bool two_d = Z.rows() > 1;
  double d2[kModelsWithDistances] = {};  // written for every valid model before it is read
  for (std::size_t j = 0; j < J; ++j) {
    const Terms* t = terms.data() + j * L;
    const GateBox box = gate_box<LS>(t, L, threshold, two_d);
    // The box test's outcome is hard to predict, so the measurements inside are listed without
    // branches first.
    constexpr Eigen::Index kBlock = 32;
    std::uint32_t inside[kBlock];
    for (Eigen::Index first = 0; first < Z.cols(); first += kBlock) {
      std::size_t n = 0;
      const Eigen::Index end = std::min(Z.cols(), first + kBlock);
#if defined(__SSE2__)
      if constexpr (NZ == 2) {
        // A column's two coordinates compared with both intervals at once (the same ordered
        // comparisons as GateBox::holds, so a NaN coordinate fails too).
        const __m128d lo = _mm_loadu_pd(box.lo), hi = _mm_loadu_pd(box.hi);
        const double* column = Z.data();
        for (Eigen::Index i = first; i < end; ++i) {
          const __m128d v = _mm_loadu_pd(column + 2 * i);
          inside[n] = static_cast<std::uint32_t>(i);
          n += static_cast<std::size_t>(
              _mm_movemask_pd(_mm_and_pd(_mm_cmpge_pd(v, lo), _mm_cmple_pd(v, hi))) == 3);
        }
      } else
#endif
      {
        for (Eigen::Index i = first; i < end; ++i) {
          inside[n] = static_cast<std::uint32_t>(i);
          n += static_cast<std::size_t>(box.holds(Z(0, i), two_d ? Z(1, i) : 0.0));
        }
      }
      for (std::size_t k = 0; k < n; ++k) {
        const MeasurementVector<NZ> z = Z.col(inside[k]);
        if (least_distance_squared<LS>(t, L, z, d2) <= threshold)
          record_pair<LS>(t, L, z, d2, inside[k], out);
      }
    }
    out.offsets[j + 1] = out.z.size();
  }
}

// gate_scanned_models, with the model count fixed at compile time for two models.
template <int NX, int NZ, class Terms>
void gate_scanned(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                  double threshold, GatedPairs& out) {
  if (L == 2)
    gate_scanned_models<2, NX, NZ>(terms, L, Z, threshold, out);
  else
    gate_scanned_models<0, NX, NZ>(terms, L, Z, threshold, out);
}

// Indexed gating over all components, in `threads` chunks whose pair lists are joined in order:
// the result equals gate_brute_force's for any thread count (with PairIndex::kSlot and
// out.in_slots, once each slot is mapped to ws.grid.items()[slot]). Without a finite gate every
// pair counts.
template <int NX, int NZ, class Terms>
void gate_indexed(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                  double threshold, std::size_t threads, GatedPairs& out, GatingWorkspace& ws,
                  PairIndex index = PairIndex::kMeasurement) {
  if (!std::isfinite(threshold) || Z.rows() == 0)
    return gate_brute_force<NX, NZ>(terms, L, Z, threshold, out);
  // A few measurements are tested faster one by one than looked up (the paper's scan has 13).
  if (static_cast<std::size_t>(Z.cols()) < kIndexMeasurementsFrom)
    return gate_scanned<NX, NZ>(terms, L, Z, threshold, out);
  const std::size_t J = L == 0 ? 0 : terms.size() / L;
  index_measurements<NZ>(Z, ws);
  const ChunkPlan plan = chunk_plan(J, threads);
  if (plan.chunks == 1) return gate_range_indexed<NX, NZ>(terms, L, Z, threshold, ws, 0, J, out, index);
  ws.parts.resize(plan.chunks);
  parallel_chunks(J, plan, [&](std::size_t c, std::size_t first, std::size_t last) {
    gate_range_indexed<NX, NZ>(terms, L, Z, threshold, ws, first, last, ws.parts[c].value, index);
  });
  // Join the chunks' pair lists in order, each chunk copying its own share.
  ws.pair_base.resize(plan.chunks + 1);
  ws.pair_base[0] = 0;
  for (std::size_t c = 0; c < plan.chunks; ++c)
    ws.pair_base[c + 1] = ws.pair_base[c] + ws.parts[c].value.z.size();
  out.models = L;
  out.in_slots = index == PairIndex::kSlot;
  out.z.resize(ws.pair_base.back());
  out.log_q.resize(ws.pair_base.back() * L);
  out.offsets.resize(J + 1);
  out.offsets[0] = 0;
  parallel_chunks(plan.chunks, {plan.chunks, plan.threads}, [&](std::size_t c, std::size_t, std::size_t) {
    const GatedPairs& p = ws.parts[c].value;
    const std::size_t base = ws.pair_base[c], first = chunk_begin(J, plan.chunks, c);
    for (std::size_t k = 1; k < p.offsets.size(); ++k) out.offsets[first + k] = base + p.offsets[k];
    std::copy(p.z.begin(), p.z.end(), out.z.begin() + static_cast<std::ptrdiff_t>(base));
    std::copy(p.log_q.begin(), p.log_q.end(), out.log_q.begin() + static_cast<std::ptrdiff_t>(base * L));
  });
}

template <int NX, int NZ, class Terms>
GatedPairs gate_indexed(const std::vector<Terms>& terms, std::size_t L, const MeasurementColumns<NZ>& Z,
                        double threshold, std::size_t threads = 1) {
  GatedPairs out;
  GatingWorkspace ws;
  gate_indexed<NX, NZ>(terms, L, Z, threshold, threads, out, ws);
  return out;
}

}  // namespace imfphd
