#pragma once
// One Gaussian term w N(x; m, P) of a PHD intensity, with its track label and, for IMF-GM-PHD
// under a non-default model transition matrix, its per-model probabilities and moments.
#include "imfphd/core/compact_vector.hpp"
#include "imfphd/core/types.hpp"
#include "imfphd/gaussian/kalman.hpp"

namespace imfphd {

template <int NX>
struct ModelMoments {
  double theta = 0.0;  // model probability theta_u
  StateVector<NX> m;
  StateCovariance<NX> P;
};

// The fixed-size component is exactly three cache lines (192 bytes, 64-aligned): a scan reads and
// writes every component several times, and at 208 bytes, 16-aligned, each access touched four.
// The covariance comes first and the mean after it so that no padding opens whatever alignment
// Eigen gives them (16 bytes with SSE, 32 with AVX, 64 for the 4 x 4 with AVX-512): with the
// weight first, an AVX build padded the component to 256 bytes. The weight and the mean share the
// last line, which the passes that read only them (sorting by weight, the merge's grid) touch.
template <int NX>
struct alignas(NX == Eigen::Dynamic ? alignof(StateVector<NX>) : 64) GmComponent {
  StateCovariance<NX> P;
  StateVector<NX> m;
  double w = 0.0;
  Label label = kNoLabel;
  // Empty except in IMF-GM-PHD with a non-default transition matrix (ALGORITHMS.md 3, step 5).
  CompactVector<ModelMoments<NX>> models;
};
static_assert(sizeof(GmComponent<4>) == 192);

// The dynamic-size component, as the library's public API hands it out.
using IntensityComponent = GmComponent<Eigen::Dynamic>;

}  // namespace imfphd
