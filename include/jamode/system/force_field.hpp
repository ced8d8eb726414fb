// The loop over contacts, written once.
//
// `for_each_contact` walks a contact list, forms each pair's minimum-image
// geometry and evaluates the pair law; the caller's visitor accumulates what
// it needs (forces and torques for the right-hand side, stress for
// measurements, rates for the tangential equations). Positions and stretches
// are read through accessors so the same loop serves a Packing and the flat
// ODE state vector.
//
// `evaluate_forces` is the evaluation of a whole packing: net force and torque
// on every disk, U_n and U_t, and per contact the normal and tangential force
// and the tangential rate w under the overdamped relations
// v_i = F_i / b_n, omega_i = tau_i / b_t,i (SPEC section 4).
#pragma once

#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/box.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

template <class Position, class Stretch, class Visitor>
inline void for_each_contact(const Box& box, const std::vector<double>& diameters,
                             const std::vector<Contact>& contacts, const ContactLaw& law,
                             Position&& position, Stretch&& stretch, Visitor&& visit) {
  const std::size_t n_contacts = contacts.size();
  for (std::size_t c = 0; c < n_contacts; ++c) {
    const std::int32_t i = contacts[c].i;
    const std::int32_t j = contacts[c].j;
    const Vec2 d = box.separation(position(i), position(j));
    const PairGeometry g = pair_geometry(d, 0.5 * (diameters[i] + diameters[j]));
    const PairForce f = pair_force(law, g, stretch(c));
    visit(c, i, j, g, f);
  }
}

struct ContactForce {
  PairGeometry geometry;
  PairForce force;
  double slip_rate = 0.0;  ///< w under the overdamped relations
};

struct ForceEvaluation {
  std::vector<Vec2> forces;            ///< net contact force on each disk
  std::vector<double> torques;         ///< net torque on each disk
  std::vector<ContactForce> contacts;  ///< same order as Packing::contacts
  double energy_normal = 0.0;
  double energy_tangential = 0.0;
  double energy() const { return energy_normal + energy_tangential; }
};

/// Evaluates forces, torques, energies and slip rates of a packing (with its own mu).
ForceEvaluation evaluate_forces(const Packing& p, const ModelParams& model);

}  // namespace jamode
