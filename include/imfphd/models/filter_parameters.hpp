#pragma once
// Tuning shared by the filters: reduction (Vo & Ma Table II), gating, extraction, and the
// parameters specific to IMF-GM-PHD and SMC-PHD (ALGORITHMS.md sections 2, 3, 5).
#include <cstddef>
#include <cstdint>
#include <optional>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct ReductionParameters {
  double prune_threshold = 1e-5;     // T
  double merge_threshold = 4.0;      // U, squared Mahalanobis distance
  std::size_t max_components = 100;  // J_max
};

struct GatingParameters {
  bool enabled = true;
  double probability = 0.999;  // P_G
};

struct ExtractionParameters {
  double weight_threshold = 0.5;
};

struct ImfParameters {
  // L x L row-stochastic model transition matrix; empty means the paper's default
  // (every row equal to the mixture weights, eq. 9).
  std::optional<Matrix> transition;
};

struct SmcParameters {
  std::size_t particles_per_target = 10000;          // rho
  std::size_t birth_particles_per_component = 5000;  // N_b
  std::size_t max_particles = 500000;                // N_max
  std::uint64_t seed = 1;
};

// How a filter runs, not what it computes: the output is identical for any thread count.
struct ExecutionParameters {
  // Worker threads for the GM filters' scan: 1 is the calling thread only, 0 one per hardware
  // thread; at most as many as the CPUs the process may use run at once, whatever the count.
  std::size_t threads = 1;
};

}  // namespace imfphd
