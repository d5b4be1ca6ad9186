#pragma once
// Axis-aligned boxes in measurement space: the surveillance region clutter is uniform on.
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

struct Box {
  Vector lower;
  Vector upper;

  double volume() const { return (upper - lower).prod(); }
  // log volume, finite for any finite box that volume() overflows (width above the largest
  // double, product above it) or underflows to 0.
  double log_volume() const;
  bool contains(const Vector& z) const {
    return (z.array() >= lower.array()).all() && (z.array() <= upper.array()).all();
  }
};

// A region made of disjoint boxes (one box for the paper; one per tile for a tiled world).
struct Region {
  std::vector<Box> boxes;

  double volume() const;
  // log of the total volume, and each box's volume relative to the largest (in (0, 1]): both
  // finite where volume() overflows or underflows, so clutter density and the choice of a box
  // for a clutter point stay right for boxes of any size.
  double log_volume() const;
  std::vector<double> relative_volumes() const;
  Eigen::Index dim() const { return boxes.empty() ? 0 : boxes.front().lower.size(); }
  // Smallest box holding every box of the region.
  Box bounds() const;
  // Throws InvalidArgument unless non-empty with finite, positive-volume boxes of one dimension.
  void validate() const;
};

}  // namespace imfphd
