#include "jamode/geometry/affine.hpp"

namespace jamode {

void affine_shear(Box& box, std::vector<Vec2>& positions, double dgamma) {
  const double half = 0.5 * box.L;
  for (auto& r : positions) r.x += dgamma * (r.y - half);
  box.gamma += dgamma;
  for (auto& r : positions) r = box.wrap(r);
}

void affine_scale(Box& box, std::vector<Vec2>& positions, double factor) {
  box.L *= factor;
  for (auto& r : positions) r = box.wrap(factor * r);
}

}  // namespace jamode
