// The frictional contact law for one pair of disks (SPEC section 3).
//
// An evaluator in HOOMD's pattern: a small Params struct and pure inline
// functions of one pair, with no knowledge of neighbour lists or state
// layout. The loop over contacts is written once, in system/force_field.
//
// Conventions (d = r_i - r_j, minimum image; r = |d|; sigma_ij the mean
// diameter; all lengths in units of the small diameter, K = 1):
//   n = d / r (from j to i),   t = (-n_y, n_x)
//   normal:     f_n = K (1 - r/sigma_ij), force on i  +f_n n
//               U_n = (K sigma_ij / 2)(1 - r/sigma_ij)^2
//   tangential: one scalar stretch xi along t (Cundall-Strack);
//               force on i  -Kt xi t,  on j  +Kt xi t,  U_t = Kt xi^2 / 2
//   torque:     both disks receive +(r/2) Kt xi  (lever arm r/2 on each)
//   slip rate:  w = (v_i - v_j).t - (r/2)(omega_i + omega_j)
// With these signs the tangential power of a pair is -Kt xi w, so a sticking
// contact (dxi/dt = w) is dissipative: d(U_t)/dt + power = 0.
// Coulomb: Kt |xi| <= mu f_n. These functions never clamp: the mode
// (stick or slip) is decided by the caller, outside any right-hand side.
#pragma once

#include <cmath>

#include "jamode/core/vec2.hpp"

namespace jamode {

struct ContactLaw {
  double k_normal = 1.0;            ///< K, normal stiffness (sets the energy unit)
  double k_tangential = 1.0 / 3.0;  ///< Kt, tangential stiffness per unit length
  double mu = 0.1;                  ///< Coulomb friction coefficient, >= 0
};

/// Geometry of one pair, computed once and shared by the force and rate terms.
struct PairGeometry {
  Vec2 n;           ///< unit normal from j to i
  Vec2 t;           ///< unit tangent, perp(n)
  double r;         ///< centre distance
  double sigma_ij;  ///< mean diameter
};

/// Forces of one pair. `force_i` acts on i; j receives -force_i.
struct PairForce {
  double fn;      ///< normal force magnitude K(1 - r/sigma_ij) (negative if apart)
  double ft;      ///< tangential force on i along t: -Kt xi
  Vec2 force_i;   ///< fn n + ft t
  double torque;             ///< torque on each of the two disks: (r/2) Kt xi
  double energy_normal;      ///< U_n of the pair
  double energy_tangential;  ///< U_t of the pair
};

inline PairGeometry pair_geometry(Vec2 d, double sigma_ij) {
  const double r = norm(d);
  const Vec2 n = (1.0 / r) * d;
  return {n, perp(n), r, sigma_ij};
}

inline PairForce pair_force(const ContactLaw& law, const PairGeometry& g, double xi) {
  const double strain = 1.0 - g.r / g.sigma_ij;
  const double fn = law.k_normal * strain;
  const double ft = -law.k_tangential * xi;
  PairForce f;
  f.fn = fn;
  f.ft = ft;
  f.force_i = fn * g.n + ft * g.t;
  f.torque = 0.5 * g.r * law.k_tangential * xi;
  f.energy_normal = 0.5 * law.k_normal * g.sigma_ij * strain * strain;
  f.energy_tangential = 0.5 * law.k_tangential * xi * xi;
  return f;
}

/// Relative tangential velocity of the contact point, w (sticking: dxi/dt = w).
inline double tangential_slip_rate(const PairGeometry& g, Vec2 v_i, Vec2 v_j, double omega_i,
                                   double omega_j) {
  return dot(v_i - v_j, g.t) - 0.5 * g.r * (omega_i + omega_j);
}

/// Rate of change of the normal force, d f_n / dt = -(K / sigma_ij) n.(v_i - v_j).
inline double normal_force_rate(const ContactLaw& law, const PairGeometry& g, Vec2 v_i,
                                Vec2 v_j) {
  return -(law.k_normal / g.sigma_ij) * dot(v_i - v_j, g.n);
}

/// Outward slip rate of a contact sliding in direction s (xi = s mu f_n / Kt):
/// s w - (mu / Kt) d f_n / dt. It keeps sliding while this is positive and
/// sticks again when it reaches zero (SPEC 3).
inline double outward_slip_rate(const ContactLaw& law, const PairGeometry& g, double s, Vec2 v_i,
                                Vec2 v_j, double omega_i, double omega_j) {
  return s * tangential_slip_rate(g, v_i, v_j, omega_i, omega_j) -
         (law.mu / law.k_tangential) * normal_force_rate(law, g, v_i, v_j);
}

/// Coulomb margin mu f_n - Kt |xi|: positive inside the cone, zero on it.
inline double coulomb_margin(const ContactLaw& law, double fn, double xi) {
  return law.mu * fn - law.k_tangential * std::fabs(xi);
}

}  // namespace jamode
