// Model parameters shared by the force field, the ODE system and measurements
// (SPEC sections 1, 3 and 4). Units: sigma_s = K = m = b_n = 1.
//   tangential stiffness Kt = K / 3 (per unit length)
//   rotational drag      b_t,i = b_n sigma_i^2 / 8   (equal relaxation rates)
//   moment of inertia    I_i   = m   sigma_i^2 / 8
// The friction coefficient is not here: it belongs to each packing.
#pragma once

#include "jamode/contact/contact_law.hpp"

namespace jamode {

struct ModelParams {
  double k_normal = 1.0;
  double k_tangential = 1.0 / 3.0;
  double drag = 1.0;  ///< translational drag b_n
  double mass = 1.0;  ///< disk mass m (inertial model only)

  ContactLaw contact_law(double mu) const { return ContactLaw{k_normal, k_tangential, mu}; }
  double rotational_drag(double diameter) const { return drag * diameter * diameter / 8.0; }
  double moment_of_inertia(double diameter) const { return mass * diameter * diameter / 8.0; }
};

}  // namespace jamode
