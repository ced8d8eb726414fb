// The physical state of one packing, independent of any integrator.
//
// Everything a protocol snapshots and restores and everything io writes:
// diameters, positions (wrapped into the box), angles, the Lees-Edwards box,
// the friction coefficient, and the contacts with their tangential stretch xi
// and stick/slip state. Lengths are in units of the small diameter.
//
// The contact list is part of the state (it is the integrator's mode), not a
// function of the geometry: a contact may exist at r slightly above sigma_ij
// between an event and its handling. `sync_contacts` makes it match geometry.
#pragma once

#include <cstdint>
#include <vector>

#include "jamode/core/vec2.hpp"
#include "jamode/geometry/box.hpp"

namespace jamode {

struct Contact {
  std::int32_t i = 0;    ///< first disk, i < j
  std::int32_t j = 0;    ///< second disk
  double xi = 0.0;       ///< tangential spring stretch along t (SPEC section 3)
  bool sliding = false;  ///< true when on the Coulomb cone and sliding
};

struct Packing {
  std::vector<double> diameters;
  std::vector<Vec2> positions;
  std::vector<double> angles;
  Box box;
  double mu = 0.1;                ///< Coulomb friction coefficient
  std::vector<Contact> contacts;  ///< sorted by (i, j), i < j

  std::size_t size() const { return diameters.size(); }
  double mean_diameter(std::int32_t i, std::int32_t j) const {
    return 0.5 * (diameters[i] + diameters[j]);
  }
};

/// Packing fraction sum_i pi sigma_i^2 / 4 / L^2.
double packing_fraction(const Packing& p);

/// Total disk area sum_i pi sigma_i^2 / 4.
double disk_area(const Packing& p);
/// Total area of disks with these diameters.
double disk_area(const std::vector<double>& diameters);

/// Makes the contact list equal to the set of overlapping pairs (r < sigma_ij):
/// keeps existing contacts that still overlap (with their xi and state), adds
/// new ones with xi = 0 sticking, drops those that no longer overlap.
void sync_contacts(Packing& p);

/// The mirror image x -> -x of `p`: positions (-x, y) re-wrapped, gamma,
/// angles and tangential stretches negated, so that forces map to
/// (-F_x, F_y), torques and Sigma_xy change sign and U is unchanged
/// (tests/system/test_mirror.cpp).
Packing mirror_image(const Packing& p);

/// Checks internal consistency (sizes, finite values, wrapped positions,
/// sorted unique contacts within range, a box L and image shift |gamma| L of
/// at most 2^32 smallest diameters, beyond which double precision cannot
/// resolve contacts); throws InputError naming the problem.
void validate_packing(const Packing& p);

}  // namespace jamode
