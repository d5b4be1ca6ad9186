#pragma once
// A uniform grid over points in one or two dimensions (a counting sort into cells), used to find
// the points inside an axis-aligned box without looking at every point: gating looks up the
// measurements in a gate's bounding box, merging the components near a merge head.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace imfphd {

class GridIndex {
 public:
  // Point i has coordinates x[i] and, when y is not null, y[i]. About one point per cell.
  void build(const double* x, const double* y, std::size_t n) {
    n_ = n;
    two_d_ = y != nullptr;
    lo_[0] = lo_[1] = 0.0;
    double hi[2] = {0.0, 0.0};
    if (n > 0) {
      lo_[0] = hi[0] = x[0];
      if (two_d_) lo_[1] = hi[1] = y[0];
    }
    for (std::size_t i = 0; i < n; ++i) {
      lo_[0] = std::min(lo_[0], x[i]);
      hi[0] = std::max(hi[0], x[i]);
      if (two_d_) {
        lo_[1] = std::min(lo_[1], y[i]);
        hi[1] = std::max(hi[1], y[i]);
      }
    }
    const double ex = hi[0] - lo_[0], ey = two_d_ ? hi[1] - lo_[1] : 0.0;
    const double count = static_cast<double>(std::max<std::size_t>(n, 1));
    double cell = two_d_ ? std::sqrt(ex * ey / count) : ex / count;
    cell = std::max({cell, std::max(ex, ey) / count, 1e-300});
    cells_[0] = cells_[1] = 1;
    // Points spread wider than a double can measure (say -DBL_MAX and DBL_MAX) get one cell:
    // still exact, since the caller tests every candidate.
    const bool finite = std::isfinite(ex) && std::isfinite(ey) && std::isfinite(cell);
    for (; finite;) {
      cells_[0] = static_cast<std::size_t>(ex / cell) + 1;
      cells_[1] = two_d_ ? static_cast<std::size_t>(ey / cell) + 1 : 1;
      if (cells_[0] * cells_[1] <= 4 * n + 16) break;
      cell *= 2.0;
    }
    inv_cell_ = finite ? 1.0 / cell : 0.0;
    start_.assign(cells_[0] * cells_[1] + 1, 0);
    cell_of_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of_[i] = static_cast<std::uint32_t>(cell_index(x[i], two_d_ ? y[i] : 0.0));
      ++start_[cell_of_[i] + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(n);
    fill_ = start_;
    // Increasing point index within every cell.
    for (std::size_t i = 0; i < n; ++i) items_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
  }

  std::size_t size() const { return n_; }

  // The points in cell order: visit_slots hands out positions in this list, so a caller can keep
  // its per-point data in the same order and read it sequentially while visiting.
  const std::vector<std::uint32_t>& items() const { return items_; }

  // Calls f(i) for every point i in a cell that meets [x0, x1] x [y0, y1] (a superset of the
  // points in the box; the caller applies its exact test). Cells are visited row by row.
  template <class F>
  void visit(double x0, double x1, double y0, double y1, F&& f) const {
    visit_slots(x0, x1, y0, y1, [&](std::size_t slot) { f(items_[slot]); });
  }

  // As visit, but calls f(slot) with the point's position in items().
  template <class F>
  void visit_slots(double x0, double x1, double y0, double y1, F&& f) const {
    for_each_row(cells_meeting(x0, x1, y0, y1), [&](std::size_t begin, std::size_t end) {
      for (std::size_t p = begin; p < end; ++p) f(p);
    });
  }

  // The cells that meet a box: columns cx0..cx1 of rows cy0..cy1 (none if `empty`).
  struct CellRange {
    std::size_t cx0 = 0, cx1 = 0, cy0 = 0, cy1 = 0;
    bool empty = true;
  };
  CellRange cells_meeting(double x0, double x1, double y0, double y1) const {
    CellRange r;
    if (n_ == 0 || !(x0 <= x1)) return r;
    r.cx0 = clamp_axis(x0, 0);
    r.cx1 = clamp_axis(x1, 0);
    if (two_d_) {
      if (!(y0 <= y1)) return r;
      r.cy0 = clamp_axis(y0, 1);
      r.cy1 = clamp_axis(y1, 1);
    }
    r.empty = false;
    return r;
  }

  // Calls f(begin, end) with the slots of every row of the range: the cells of a row are
  // consecutive in items(), so each row is one run of slots.
  template <class F>
  void for_each_row(const CellRange& r, F&& f) const {
    if (r.empty) return;
    for (std::size_t cy = r.cy0; cy <= r.cy1; ++cy) {
      const std::size_t row = cy * cells_[0];
      f(std::size_t{start_[row + r.cx0]}, std::size_t{start_[row + r.cx1 + 1]});
    }
  }

  // Asks the cache for the row starts of a range, so that a later for_each_row does not wait.
  void prefetch_rows(const CellRange& r) const {
#if defined(__GNUC__) || defined(__clang__)
    if (r.empty) return;
    for (std::size_t cy = r.cy0; cy <= r.cy1; ++cy) {
      const std::size_t row = cy * cells_[0];
      __builtin_prefetch(start_.data() + row + r.cx0);
      __builtin_prefetch(start_.data() + row + r.cx1 + 1);
    }
#else
    (void)r;
#endif
  }

 private:
  // floor((v - lo) / cell), clamped to the axis's cells (NaN to cell 0). Below 1 the cell is 0,
  // and from 1 on truncation is floor: so no call to floor, which the baseline x86-64 build
  // cannot inline.
  std::size_t clamp_axis(double v, int axis) const {
    const double c = (v - lo_[axis]) * inv_cell_;
    if (!(c >= 1.0)) return 0;
    const auto last = static_cast<double>(cells_[axis] - 1);
    return static_cast<std::size_t>(std::min(c, last));
  }
  std::size_t cell_index(double x, double y) const {
    return clamp_axis(x, 0) + (two_d_ ? clamp_axis(y, 1) * cells_[0] : 0);
  }

  std::size_t n_ = 0;
  bool two_d_ = false;
  double lo_[2] = {0.0, 0.0};
  double inv_cell_ = 1.0;
  std::size_t cells_[2] = {1, 1};
  std::vector<std::uint32_t> start_, fill_;  // 32 bits, like items_: half the cache lines of size_t
  std::vector<std::uint32_t> cell_of_, items_;
};

}  // namespace imfphd
