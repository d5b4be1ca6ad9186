#pragma once
// Exact minimum-cost linear assignment (ALGORITHMS.md section 7): the shortest augmenting
// path method with dual potentials (Hungarian / Jonker-Volgenant), O(n^2 m) for n <= m.
#include <vector>

#include "imfphd/core/types.hpp"

namespace imfphd {

inline constexpr int kUnassigned = -1;

// A matching of min(n, m) rows and columns of an n x m cost matrix.
struct Assignment {
  std::vector<int> row_to_col;  // size n; kUnassigned for the n - m surplus rows when n > m
  std::vector<int> col_to_row;  // size m; kUnassigned for the m - n surplus columns when m > n
  double cost = 0.0;            // sum of cost(i, row_to_col[i]) over the assigned rows
};

// Minimum-cost assignment of min(n, m) pairs, each row and column used at most once; either
// dimension may be 0 (then cost is 0). Throws InvalidArgument when an entry is not finite, or when
// the entries' range (largest minus smallest) exceeds the largest double, as for 1e308 and -1e308.
Assignment solve_assignment(const Matrix& cost);

}  // namespace imfphd
