#include "jamode/geometry/cell_list.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "jamode/core/error.hpp"

namespace jamode {

std::vector<CandidatePair> CellList::pairs_within(const Box& box,
                                                  const std::vector<Vec2>& positions,
                                                  double cutoff) {
  std::vector<CandidatePair> out;
  pairs_within(box, positions, cutoff, out);
  return out;
}

void CellList::pairs_within(const Box& box, const std::vector<Vec2>& positions, double cutoff,
                            std::vector<CandidatePair>& out) {
  out.clear();
  if (!(box.L > 2.0 * cutoff)) {
    std::ostringstream msg;
    msg << "box side L = " << box.L << " is not larger than twice the neighbour cutoff "
        << cutoff << "; the minimum image is not unique";
    throw ConfigError(msg.str());
  }
  const auto n_disks = static_cast<std::int32_t>(positions.size());
  const double cutoff2 = cutoff * cutoff;
  // Cells wider than the cutoff are still correct (each holds more disks),
  // so their number is capped at about four per disk: a dilute box (16 disks
  // with L = 1e5) asked for 5e9 cells, a 20 GB allocation, and L / cutoff
  // beyond INT_MAX made the conversion to int undefined.
  const double per_side = std::floor(box.L / cutoff);
  const double cap = std::max(3.0, std::ceil(2.0 * std::sqrt(static_cast<double>(n_disks))));
  const int n = static_cast<int>(std::min(per_side, cap));

  if (n < 3) {
    for (std::int32_t i = 0; i < n_disks; ++i)
      for (std::int32_t j = i + 1; j < n_disks; ++j)
        if (norm2(box.separation(positions[i], positions[j])) < cutoff2) out.push_back({i, j});
    return;
  }

  const double w = box.L / n;
  auto column_of = [&](double x) {
    x -= box.L * std::floor(x / box.L);
    int c = static_cast<int>(x / w);
    return c >= n ? n - 1 : c;
  };
  auto row_of = [&](double y) {
    int r = static_cast<int>(y / w);
    return r >= n ? n - 1 : (r < 0 ? 0 : r);
  };

  head_.assign(static_cast<std::size_t>(n) * n, -1);
  next_.assign(static_cast<std::size_t>(n_disks), -1);
  for (std::int32_t i = n_disks - 1; i >= 0; --i) {
    const std::size_t cell =
        static_cast<std::size_t>(row_of(positions[i].y)) * n + column_of(positions[i].x);
    next_[i] = head_[cell];
    head_[cell] = i;
  }

  const double shift = box.gamma * box.L;
  for (std::int32_t i = 0; i < n_disks; ++i) {
    const std::size_t first = out.size();
    const Vec2 ri = positions[i];
    const int ry = row_of(ri.y);
    for (int dy = -1; dy <= 1; ++dy) {
      int row = ry + dy;
      double x = ri.x;
      if (row < 0) {  // images below the bottom sit at x_j - gamma L
        row += n;
        x += shift;
      } else if (row >= n) {  // images above the top sit at x_j + gamma L
        row -= n;
        x -= shift;
      }
      const int cx = column_of(x);
      for (int dx = -1; dx <= 1; ++dx) {
        const int col = (cx + dx + n) % n;
        for (std::int32_t j = head_[static_cast<std::size_t>(row) * n + col]; j >= 0;
             j = next_[j]) {
          if (j <= i) continue;
          if (norm2(box.separation(ri, positions[j])) < cutoff2) out.push_back({i, j});
        }
      }
    }
    // Pairs come out grouped by i; ordering each short group by j makes the
    // list independent of the cell layout while keeping the build O(N).
    std::sort(out.begin() + static_cast<std::ptrdiff_t>(first), out.end(),
              [](CandidatePair a, CandidatePair b) { return a.j < b.j; });
  }
}

}  // namespace jamode
