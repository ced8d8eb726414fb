#include "jamode/system/force_field.hpp"

namespace jamode {

ForceEvaluation evaluate_forces(const Packing& p, const ModelParams& model) {
  const std::size_t n = p.size();
  ForceEvaluation e;
  e.forces.assign(n, Vec2{});
  e.torques.assign(n, 0.0);
  e.contacts.resize(p.contacts.size());
  const ContactLaw law = model.contact_law(p.mu);
  for_each_contact(
      p.box, p.diameters, p.contacts, law, [&](std::int32_t i) { return p.positions[i]; },
      [&](std::size_t c) { return p.contacts[c].xi; },
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g,
          const PairForce& f) {
        e.forces[i] += f.force_i;
        e.forces[j] -= f.force_i;
        e.torques[i] += f.torque;
        e.torques[j] += f.torque;
        e.energy_normal += f.energy_normal;
        e.energy_tangential += f.energy_tangential;
        e.contacts[c].geometry = g;
        e.contacts[c].force = f;
      });
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const std::int32_t i = p.contacts[c].i;
    const std::int32_t j = p.contacts[c].j;
    const Vec2 vi = (1.0 / model.drag) * e.forces[i];
    const Vec2 vj = (1.0 / model.drag) * e.forces[j];
    const double wi = e.torques[i] / model.rotational_drag(p.diameters[i]);
    const double wj = e.torques[j] / model.rotational_drag(p.diameters[j]);
    e.contacts[c].slip_rate = tangential_slip_rate(e.contacts[c].geometry, vi, vj, wi, wj);
  }
  return e;
}

}  // namespace jamode
