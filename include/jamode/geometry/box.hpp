// The square periodic box with Lees-Edwards boundaries (SPEC section 2).
//
// Side L, shear strain gamma. The periodic image of a disk across the top or
// bottom boundary is shifted in x by gamma * L:  an image one box above is at
// (x + gamma L, y + L). Minimum image of a separation d = r_i - r_j:
//     k = round(d_y / L);  d_y -= k L;  d_x -= k gamma L;  d_x -= L round(d_x / L)
// which is correct at any strain, including |gamma| >= 0.5 and after many
// boundary wraps, because the x-wrap is applied after the shift.
// Positions are kept wrapped into [0, L) x [0, L).
//
// minimum_image returns the nearest image whenever that image is closer than
// L/2, so for a cutoff rc < L/2 (callers guarantee it; the neighbour search
// checks it) every pair within rc is seen at its true distance.
// Box is a value type: copying it is how a snapshot keeps the strain.
#pragma once

#include <cmath>

#include "jamode/core/vec2.hpp"

namespace jamode {

struct Box {
  double L = 1.0;      ///< side length, in units of the small diameter
  double gamma = 0.0;  ///< Lees-Edwards shear strain (dimensionless, any value)

  /// Image shift in x of the box one period above: gamma * L, reduced mod L.
  double image_shift() const { return gamma * L - L * std::floor(gamma); }

  double area() const { return L * L; }

  /// Nearest periodic image of the separation d (SPEC section 2). The
  /// rounding is skipped when a component already lies within half a box,
  /// which is the common case in the contact loop; the result is the same
  /// but for ties at exactly L/2, where both images are equally near.
  Vec2 minimum_image(Vec2 d) const {
    const double half = 0.5 * L;
    if (std::fabs(d.y) > half) {
      const double k = std::round(d.y / L);
      d.y -= k * L;
      d.x -= k * gamma * L;
    }
    if (std::fabs(d.x) > half) d.x -= L * std::round(d.x / L);
    return d;
  }

  /// Separation r_i - r_j under the minimum image convention.
  Vec2 separation(Vec2 ri, Vec2 rj) const { return minimum_image(ri - rj); }

  /// Maps a position into [0, L)^2; crossing the top (bottom) boundary shifts x
  /// by -gamma L (+gamma L), so the disk stays the same physical disk.
  Vec2 wrap(Vec2 r) const {
    const double k = std::floor(r.y / L);
    r.y -= k * L;
    r.x -= k * gamma * L;
    r.x -= L * std::floor(r.x / L);
    // floor() can leave exactly L for inputs a rounding error below 0.
    if (r.y >= L) r.y -= L;
    if (r.x >= L) r.x -= L;
    return r;
  }
};

}  // namespace jamode
