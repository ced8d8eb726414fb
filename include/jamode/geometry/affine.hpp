// Affine deformations of a Lees-Edwards box and the positions in it.
//
// Simple shear (SPEC section 2):  x_i += dgamma (y_i - L/2),  gamma += dgamma.
// Isotropic compression at fixed gamma: diameters stay fixed; box and
// positions scale by s = L'/L = sqrt(phi / phi'). Up to one global change of
// length unit this is the paper's diameter growth, and it keeps K, Kt and
// sigma_s constant. Neither step touches angles or tangential stretches.
#pragma once

#include <vector>

#include "jamode/core/vec2.hpp"
#include "jamode/geometry/box.hpp"

namespace jamode {

/// Applies an affine simple-shear step dgamma and re-wraps the positions.
void affine_shear(Box& box, std::vector<Vec2>& positions, double dgamma);

/// Scales box and positions by `factor` (L' = factor L), then re-wraps.
void affine_scale(Box& box, std::vector<Vec2>& positions, double factor);

}  // namespace jamode
