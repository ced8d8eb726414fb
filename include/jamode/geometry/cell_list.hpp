// Neighbour search with cells, correct under Lees-Edwards at any strain.
//
// The box is cut into n x n cells of side w = L/n >= cutoff. For a disk in
// cell row ry, the rows ry-1, ry, ry+1 are searched; a row reached across the
// bottom (top) boundary holds images shifted by -gamma L (+gamma L) in x, so
// the search in that row is centred on x + gamma L (x - gamma L). The three
// columns around the (shifted) x then cover every partner within w, for any
// gamma. Each pair is reported once (j > i), and a build is O(N).
// With fewer than 3 cells per side (small boxes) it falls back to all pairs,
// which is O(N^2) but only arises for N of a few tens.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "jamode/core/vec2.hpp"
#include "jamode/geometry/box.hpp"

namespace jamode {

struct CandidatePair {
  std::int32_t i;
  std::int32_t j;
};

class CellList {
 public:
  /// Every pair (i < j) whose minimum-image distance is below `cutoff`,
  /// sorted by (i, j) so that results do not depend on cell order.
  /// Throws ConfigError if the box is smaller than 2 cutoff (no unique image).
  std::vector<CandidatePair> pairs_within(const Box& box, const std::vector<Vec2>& positions,
                                          double cutoff);

  /// Same, filling `out` (reused to avoid allocation).
  void pairs_within(const Box& box, const std::vector<Vec2>& positions, double cutoff,
                    std::vector<CandidatePair>& out);

 private:
  std::vector<std::int32_t> head_;  // first disk in each cell, -1 if empty
  std::vector<std::int32_t> next_;  // next disk in the same cell
};

}  // namespace jamode
