#pragma once
// Gating (ALGORITHMS.md section 2): a pair (component j, measurement z) is scored only when the
// innovation's squared Mahalanobis distance is below chi2inv(P_G, nz) under at least one noise
// model (for IMF and the mixture filter the gate is the union of the per-model gates). The
// scored pairs are kept per component (CSR layout), each with log q^u for every model u.
#include <cstdint>
#include <vector>

#include "imfphd/gaussian/kalman.hpp"

namespace imfphd {

template <int NZ>
using MeasurementColumns = Eigen::Matrix<double, NZ, Eigen::Dynamic>;

struct GatedPairs {
  std::size_t models = 1;                // L
  std::vector<std::size_t> offsets;      // component j owns pairs offsets[j] .. offsets[j+1]-1
  std::vector<std::uint32_t> z;          // measurement index of each pair
  std::vector<double> log_q;             // L entries per pair: log N(z; eta^u, S^u)

  std::size_t pair_count() const { return z.size(); }
  const double* log_q_of(std::size_t pair) const { return log_q.data() + pair * models; }
};

// terms[j * L + u] are component j's update terms under model u.
template <int NX, int NZ>
void score_pair(const std::vector<UpdateTerms<NX, NZ>>& terms, std::size_t j, std::size_t L,
                const MeasurementVector<NZ>& z, double threshold, std::uint32_t index, GatedPairs& out) {
  double d2_min = std::numeric_limits<double>::infinity();
  const std::size_t first = out.log_q.size();
  out.log_q.resize(first + L);
  for (std::size_t u = 0; u < L; ++u) {
    const auto& t = terms[j * L + u];
    if (!t.valid) {
      out.log_q[first + u] = -std::numeric_limits<double>::infinity();
      continue;
    }
    const double d2 = t.distance_squared(z);
    d2_min = std::min(d2_min, d2);
    out.log_q[first + u] = t.log_likelihood_at(d2);
  }
  if (d2_min <= threshold) {
    out.z.push_back(index);
  } else {
    out.log_q.resize(first);
  }
}

// Every component against every measurement: the exact reference for the indexed gate.
template <int NX, int NZ>
GatedPairs gate_brute_force(const std::vector<UpdateTerms<NX, NZ>>& terms, std::size_t L,
                            const MeasurementColumns<NZ>& Z, double threshold) {
  GatedPairs out;
  out.models = L;
  const std::size_t J = L == 0 ? 0 : terms.size() / L;
  out.offsets.assign(J + 1, 0);
  for (std::size_t j = 0; j < J; ++j) {
    for (Eigen::Index i = 0; i < Z.cols(); ++i) {
      const MeasurementVector<NZ> z = Z.col(i);
      score_pair(terms, j, L, z, threshold, static_cast<std::uint32_t>(i), out);
    }
    out.offsets[j + 1] = out.z.size();
  }
  return out;
}

}  // namespace imfphd
