// Random overlapping disk systems in a chosen friction mode, shared by the
// Jacobian tests (test_jacobian.cpp, test_condensed_newton.cpp).
#pragma once

#include <cstdint>
#include <utility>

#include "support.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode::test {

enum class Friction { none, sticking, mixed };

/// A random packing in the requested mode. `mixed` puts every stretch exactly
/// on the Coulomb cone; normalize_modes (in the constructor) then lets the
/// contacts moving outward slide and puts the others just inside.
inline DiskSystem make_system(int n_disks, double gamma, Friction friction, std::uint64_t seed,
                       const DiskSystemOptions& options = {}) {
  const double mu = friction == Friction::none ? 0.0 : 0.5;
  Packing p = test::random_packing(n_disks, 0.86, seed, mu, gamma);
  const ModelParams model;
  if (friction == Friction::mixed)
    for (auto& c : p.contacts) {
      const double r = norm(p.box.separation(p.positions[c.i], p.positions[c.j]));
      const double fn = model.k_normal * (1.0 - r / p.mean_diameter(c.i, c.j));
      c.xi = (c.xi >= 0.0 ? 1.0 : -1.0) * mu * fn / model.k_tangential;
    }
  return DiskSystem(std::move(p), model, options);
}

}  // namespace jamode::test
