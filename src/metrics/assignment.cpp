#include "imfphd/metrics/assignment.hpp"

#include <limits>
#include <string>

#include "imfphd/core/error.hpp"

namespace imfphd {
namespace {

// Shortest augmenting path with potentials u (rows) and v (columns) for n <= m; rows are
// added one at a time, each by a Dijkstra-like search over reduced costs a - u - v >= 0.
// Indices are 1-based inside; column 0 is the virtual source of each search.
std::vector<int> assign_rows(const Matrix& a) {
  const int n = static_cast<int>(a.rows());
  const int m = static_cast<int>(a.cols());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);  // p[j]: row matched to column j (0 = none)
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double reduced = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (reduced < minv[j]) {
          minv[j] = reduced;
          way[j] = j0;
        }
        if (j1 == 0 || minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // augment along the path back to the source
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> row_to_col(n, kUnassigned);
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) row_to_col[p[j] - 1] = j - 1;
  }
  return row_to_col;
}

}  // namespace

Assignment solve_assignment(const Matrix& cost) {
  if (!cost.allFinite()) throw InvalidArgument("solve_assignment: every cost must be finite");
  const Eigen::Index n = cost.rows();
  const Eigen::Index m = cost.cols();
  Assignment result;
  result.row_to_col.assign(static_cast<std::size_t>(n), kUnassigned);
  result.col_to_row.assign(static_cast<std::size_t>(m), kUnassigned);
  if (n == 0 || m == 0) return result;

  // Shifting by the minimum keeps every cost and potential within [0, max - min], so large
  // offsets neither overflow nor swamp the differences that decide the assignment.
  const double shift = cost.minCoeff();
  const bool transpose = n > m;
  const Matrix shifted = transpose ? Matrix((cost.array() - shift).matrix().transpose())
                                   : Matrix((cost.array() - shift).matrix());
  if (!shifted.allFinite()) throw InvalidArgument("solve_assignment: cost range overflows a double");
  const std::vector<int> matched = assign_rows(shifted);
  for (std::size_t r = 0; r < matched.size(); ++r) {
    const int i = static_cast<int>(r);
    const int j = matched[r];
    if (j == kUnassigned) continue;
    const int row = transpose ? j : i;
    const int col = transpose ? i : j;
    result.row_to_col[static_cast<std::size_t>(row)] = col;
    result.col_to_row[static_cast<std::size_t>(col)] = row;
    result.cost += cost(row, col);
  }
  return result;
}

}  // namespace imfphd
