#include "discrete_contacts.hpp"

#include <algorithm>
#include <cmath>

#include "jamode/system/force_field.hpp"

namespace jamode::discrete {

bool moved_beyond_half_skin(const Box& box, const std::vector<Vec2>& positions,
                            const std::vector<Vec2>& build_positions, double skin) {
  const double limit2 = 0.25 * skin * skin;
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (norm2(box.separation(positions[i], build_positions[i])) > limit2) return true;
  return false;
}

void advance_stretches(const Scene& scene, const std::vector<Contact>& contacts,
                       const std::vector<Vec2>& geometry, const std::vector<Vec2>& velocity,
                       const std::vector<double>& spin, double h,
                       std::vector<double>& advanced_xi) {
  const Packing& p = *scene.frame;
  advanced_xi.resize(contacts.size());
  for_each_contact(
      p.box, p.diameters, contacts, scene.law,
      [&](std::int32_t i) { return geometry[static_cast<std::size_t>(i)]; },
      [](std::size_t) { return 0.0; },  // only the geometry is used
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g, const PairForce&) {
        const double w = tangential_slip_rate(g, velocity[i], velocity[j], spin[i], spin[j]);
        advanced_xi[c] = contacts[c].xi + h * w;
      });
}

void follow_geometry(const Scene& scene, const std::vector<CandidatePair>& neighbours,
                     const std::vector<Contact>& old, const std::vector<double>& advanced_xi,
                     const std::vector<Vec2>& positions, std::vector<Contact>& out,
                     EventCounts& events) {
  // Both lists are sorted by (i, j), so one merge pairs them up.
  const Packing& p = *scene.frame;
  out.clear();
  std::size_t k = 0;
  for (const CandidatePair& pair : neighbours) {
    while (k < old.size() && (old[k].i < pair.i || (old[k].i == pair.i && old[k].j < pair.j))) {
      ++events.breakage;  // not even a neighbour any more
      ++k;
    }
    const bool existed = k < old.size() && old[k].i == pair.i && old[k].j == pair.j;
    const double r = norm(p.box.separation(positions[pair.i], positions[pair.j]));
    if (r < p.mean_diameter(pair.i, pair.j)) {
      if (existed) {
        out.push_back(
            Contact{pair.i, pair.j, scene.frictional ? advanced_xi[k] : 0.0, old[k].sliding});
      } else {
        ++events.creation;
        out.push_back(Contact{pair.i, pair.j, 0.0, false});
      }
    } else if (existed) {
      ++events.breakage;
    }
    if (existed) ++k;
  }
  events.breakage += static_cast<std::int64_t>(old.size() - k);
}

void reset_and_compute_forces(const Scene& scene, const std::vector<Vec2>& positions,
                              std::vector<Contact>& contacts, std::vector<Vec2>& force,
                              std::vector<double>& torque, EventCounts& events,
                              ContactTotals* totals) {
  // Part of the step, done once per step by the integrator itself, so no
  // force evaluation elsewhere changes xi.
  const Packing& p = *scene.frame;
  const ContactLaw& law = scene.law;
  std::fill(force.begin(), force.end(), Vec2{});
  std::fill(torque.begin(), torque.end(), 0.0);
  double energy = 0.0, excess = 0.0;
  if (totals) totals->fn.resize(contacts.size());
  for_each_contact(
      p.box, p.diameters, contacts, law,
      [&](std::int32_t i) { return positions[static_cast<std::size_t>(i)]; },
      [&](std::size_t c) { return contacts[c].xi; },
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g,
          const PairForce& unprojected) {
        PairForce f = unprojected;
        if (scene.frictional) {
          Contact& contact = contacts[c];
          const bool slide = law.k_tangential * std::fabs(contact.xi) > law.mu * f.fn;
          if (slide) {
            contact.xi = std::copysign(law.mu * f.fn / law.k_tangential, contact.xi);
            f = pair_force(law, g, contact.xi);
          }
          if (slide && !contact.sliding) ++events.stick_to_slip;
          if (!slide && contact.sliding) ++events.slip_to_stick;
          contact.sliding = slide;
        }
        force[i] += f.force_i;
        force[j] -= f.force_i;
        torque[i] += f.torque;
        torque[j] += f.torque;
        if (totals) {  // as ResidualMonitor forms them from the packing
          totals->fn[c] = f.fn;
          energy += f.energy_normal + f.energy_tangential;
          excess = std::max(excess, -coulomb_margin(law, f.fn, contacts[c].xi));
        }
      });
  if (totals) {
    totals->energy = energy;
    totals->max_coulomb_excess = excess;
  }
}

}  // namespace jamode::discrete
