#include "jamode/analysis/measurements.hpp"

#include <algorithm>
#include <cmath>

namespace jamode {

int min_contacts_for(RattlerRule rule, double mu) {
  switch (rule) {
    case RattlerRule::frictional:
      return 2;
    case RattlerRule::frictionless:
      return 3;
    case RattlerRule::automatic:
      break;
  }
  return mu > 0.0 ? 2 : 3;
}

std::vector<bool> find_rattlers(std::size_t n_disks, const std::vector<std::array<int, 2>>& pairs,
                                int min_contacts) {
  std::vector<int> degree(n_disks, 0);
  std::vector<std::vector<int>> neighbours(n_disks);
  for (const auto& pr : pairs) {
    ++degree[pr[0]];
    ++degree[pr[1]];
    neighbours[pr[0]].push_back(pr[1]);
    neighbours[pr[1]].push_back(pr[0]);
  }
  std::vector<bool> rattler(n_disks, false);
  std::vector<int> queue;
  for (std::size_t i = 0; i < n_disks; ++i)
    if (degree[i] < min_contacts) {
      rattler[i] = true;
      queue.push_back(static_cast<int>(i));
    }
  // Removing a rattler lowers its neighbours' degrees; repeat until stable.
  while (!queue.empty()) {
    const int i = queue.back();
    queue.pop_back();
    for (int j : neighbours[i]) {
      if (rattler[j]) continue;
      if (--degree[j] < min_contacts) {
        rattler[j] = true;
        queue.push_back(j);
      }
    }
  }
  return rattler;
}

StressTensor stress_tensor(const Packing& p, const ForceEvaluation& e) {
  StressTensor s;
  for (const auto& c : e.contacts) {
    const Vec2 d = c.geometry.r * c.geometry.n;
    const Vec2 f = c.force.force_i;
    s.xx += f.x * d.x;
    s.xy += f.x * d.y;
    s.yx += f.y * d.x;
    s.yy += f.y * d.y;
  }
  const double inv_area = 1.0 / p.box.area();
  s.xx *= inv_area;
  s.xy *= inv_area;
  s.yx *= inv_area;
  s.yy *= inv_area;
  return s;
}

Measurements measure(const Packing& p, const ModelParams& model, RattlerRule rule) {
  const ForceEvaluation e = evaluate_forces(p, model);
  const std::size_t n = p.size();
  Measurements m;
  m.phi = packing_fraction(p);
  m.energy_normal = e.energy_normal;
  m.energy_tangential = e.energy_tangential;
  m.energy = e.energy();
  m.energy_per_disk = m.energy / static_cast<double>(n);
  m.n_contacts_total = static_cast<int>(p.contacts.size());

  std::vector<std::array<int, 2>> bearing;
  for (std::size_t c = 0; c < p.contacts.size(); ++c)
    if (e.contacts[c].force.fn > 0.0) bearing.push_back({p.contacts[c].i, p.contacts[c].j});
  m.rattler = find_rattlers(n, bearing, min_contacts_for(rule, p.mu));
  m.n_nonrattlers = static_cast<int>(std::count(m.rattler.begin(), m.rattler.end(), false));

  double fn_sum = 0.0;
  for (const auto& pr : bearing)
    if (!m.rattler[pr[0]] && !m.rattler[pr[1]]) ++m.n_contacts;
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const Contact& k = p.contacts[c];
    const double fn = e.contacts[c].force.fn;
    if (fn > 0.0 && !m.rattler[k.i] && !m.rattler[k.j]) fn_sum += fn;
  }
  m.z = m.n_nonrattlers > 0 ? 2.0 * m.n_contacts / m.n_nonrattlers : 0.0;
  m.mean_normal_force = m.n_contacts > 0 ? fn_sum / m.n_contacts : 0.0;

  m.stress = stress_tensor(p, e);
  m.pressure = m.stress.pressure();
  m.sigma_hat_xy = m.stress.anisotropy();

  const ContactLaw law = model.contact_law(p.mu);
  m.mobility.assign(p.contacts.size(), 0.0);
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const Contact& k = p.contacts[c];
    const double fn = e.contacts[c].force.fn;
    if (k.sliding) ++m.n_sliding;
    if (p.mu > 0.0 && fn > 0.0) m.mobility[c] = law.k_tangential * std::fabs(k.xi) / (p.mu * fn);
    m.max_coulomb_excess = std::max(m.max_coulomb_excess, -coulomb_margin(law, fn, k.xi));
  }

  const bool any_nonrattler = m.n_nonrattlers > 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double ki = 0.5 * model.mass * norm2((1.0 / model.drag) * e.forces[i]) +
                      0.5 * model.moment_of_inertia(p.diameters[i]) *
                          std::pow(e.torques[i] / model.rotational_drag(p.diameters[i]), 2);
    m.max_kinetic = std::max(m.max_kinetic, ki);
    if (any_nonrattler && m.rattler[i]) continue;
    m.max_force_residual = std::max(m.max_force_residual, norm(e.forces[i]));
    m.max_torque_residual = std::max(m.max_torque_residual, std::fabs(e.torques[i]));
  }
  if (m.mean_normal_force > 0.0) {
    m.rel_force_residual = m.max_force_residual / m.mean_normal_force;
    m.rel_torque_residual = m.max_torque_residual / m.mean_normal_force;
  }
  return m;
}

}  // namespace jamode
