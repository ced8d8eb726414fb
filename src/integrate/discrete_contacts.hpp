// The paper's discrete contact bookkeeping, shared by the fixed-step backends
// (verlet, fire). Private to src/integrate.
//
// After every step of a fixed-step integrator (SPEC section 3, the paper's
// DEM rule rather than the event-driven continuous projection):
//     xi    += h w           w = (v_i - v_j).t - (r/2)(omega_i + omega_j),
//                            t and r taken at a caller-chosen geometry
//     contacts := pairs with r < sigma_ij at the new positions
//                 (surviving contacts keep xi and the sliding flag; new ones xi = 0)
//     if Kt|xi| > mu f_n:  xi = sign(xi) mu f_n / Kt, sliding; else sticking
//     F, tau at the new positions and stretches
// Candidate pairs come from a neighbour list (every pair within the largest
// diameter plus a skin at its build), valid while no disk has moved more
// than skin/2 since.
//
// These are free functions over the caller's buffers, so that each backend
// keeps its own state layout and scratch (and the loops do not allocate);
// every pair loop is `for_each_contact`.
#pragma once

#include <cstdint>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/cell_list.hpp"
#include "jamode/integrate/integrator.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode::discrete {

/// What stays fixed over a run: the box and diameters (read from `frame`,
/// whose positions are ignored), the contact law, and whether xi exists.
struct Scene {
  const Packing* frame = nullptr;
  ContactLaw law;
  bool frictional = false;
};

/// The scene of a system: its packing's box and diameters, its law and mu.
inline Scene scene_of(const DiskSystem& system) {
  return {&system.packing(), system.law(), system.frictional()};
}

/// x + move with Kahan's compensation: `carry` holds the part of the earlier
/// moves that x could not represent and is updated to this step's. A fixed
/// step near jamming moves a disk by ~1e-16 to 1e-15, under half an ulp of a
/// coordinate of order L, which a plain sum rounds away (docs/ENGINE.md,
/// "Verlet's drift below an ulp"). Returns the unwrapped position.
inline Vec2 compensated_add(const Vec2& x, const Vec2& move, const Vec2& carry_in,
                            Vec2& carry_out) {
  const Vec2 y = move - carry_in;
  const Vec2 sum = x + y;
  carry_out = (sum - x) - y;
  return sum;
}

/// Disk i's drift x + move, wrapped into the box: compensated when the
/// backend keeps carries (`carry` sized to the disks), plain otherwise
/// (`carry` empty), which is the sum the paper's method forms.
inline Vec2 drift(const Box& box, const Vec2& x, const Vec2& move,
                  const std::vector<Vec2>& carry, std::vector<Vec2>& carry_next, std::size_t i) {
  if (carry.empty()) return box.wrap(x + move);
  return box.wrap(compensated_add(x, move, carry[i], carry_next[i]));
}

/// True once some disk lies more than skin/2 from where it was at the
/// neighbour-list build: a pair absent from the list was >= max diameter +
/// skin apart then, so until this holds it cannot overlap.
bool moved_beyond_half_skin(const Box& box, const std::vector<Vec2>& positions,
                            const std::vector<Vec2>& build_positions, double skin);

/// advanced_xi[c] = contacts[c].xi + h w_c, with w from `velocity` and `spin`
/// and the pair geometry (n, t, r) at `geometry` (e.g. the midpoint of the drift).
void advance_stretches(const Scene& scene, const std::vector<Contact>& contacts,
                       const std::vector<Vec2>& geometry, const std::vector<Vec2>& velocity,
                       const std::vector<double>& spin, double h, std::vector<double>& advanced_xi);

/// out := the pairs of `neighbours` that overlap at `positions`, sorted by
/// (i, j). Each surviving contact of `old` (sorted by (i, j)) carries its
/// advanced stretch and sliding flag over; new contacts start at xi = 0,
/// sticking. Creations and breakages are added to `events`.
void follow_geometry(const Scene& scene, const std::vector<CandidatePair>& neighbours,
                     const std::vector<Contact>& old, const std::vector<double>& advanced_xi,
                     const std::vector<Vec2>& positions, std::vector<Contact>& out,
                     EventCounts& events);

/// The Coulomb reset of every contact at `positions` (the paper's rule; it
/// needs f_n there, which this pass forms anyway), then the net force and
/// torque on every disk. Stick/slip changes are added to `events`. With
/// `totals`, also f_n, U and the Coulomb excess after the reset.
void reset_and_compute_forces(const Scene& scene, const std::vector<Vec2>& positions,
                              std::vector<Contact>& contacts, std::vector<Vec2>& force,
                              std::vector<double>& torque, EventCounts& events,
                              ContactTotals* totals = nullptr);

}  // namespace jamode::discrete
