#pragma once
// Axis-aligned boxes in measurement space: the surveillance region clutter is uniform on.
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct Box {
  Vector lower;
  Vector upper;

  double volume() const { return (upper - lower).prod(); }
  bool contains(const Vector& z) const {
    return (z.array() >= lower.array()).all() && (z.array() <= upper.array()).all();
  }
};

// A region made of disjoint boxes (one box for the paper; one per tile for a tiled world).
struct Region {
  std::vector<Box> boxes;

  double volume() const;
  Eigen::Index dim() const { return boxes.empty() ? 0 : boxes.front().lower.size(); }
  // Smallest box holding every box of the region.
  Box bounds() const;
  // Throws InvalidArgument unless non-empty with finite, positive-volume boxes of one dimension.
  void validate() const;
};

}  // namespace imfphd
