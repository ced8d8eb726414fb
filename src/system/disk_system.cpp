#include "jamode/system/disk_system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {

void ChatterOptions::validate() const {
  std::ostringstream msg;
  if (max_events < 1) msg << "chatter.max_events must be >= 1 (got " << max_events << ")";
  else if (!(window > 0)) msg << "chatter.window must be > 0 (got " << window << ")";
  else if (!(first_hold > 0)) msg << "chatter.first_hold must be > 0 (got " << first_hold << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

void DiskSystemOptions::validate() const {
  if (!(skin > 0 && std::isfinite(skin)))
    throw ConfigError("skin must be > 0 (got " + std::to_string(skin) + ")");
  if (!(cone_margin >= 0 && cone_margin < 1e-3))
    throw ConfigError("cone_margin must lie in [0, 1e-3) (got " + std::to_string(cone_margin) +
                      ")");
  if (!(stretch_margin >= 0 && stretch_margin < 1e-3))
    throw ConfigError("stretch_margin must lie in [0, 1e-3) (got " +
                      std::to_string(stretch_margin) + ")");
  chatter.validate();
}

EventCounts& EventCounts::operator+=(const EventCounts& o) {
  creation += o.creation;
  breakage += o.breakage;
  stick_to_slip += o.stick_to_slip;
  slip_to_stick += o.slip_to_stick;
  neighbour_rebuilds += o.neighbour_rebuilds;
  chatter_holds += o.chatter_holds;
  return *this;
}

DiskSystem::DiskSystem(Packing packing, const ModelParams& model,
                       const DiskSystemOptions& options)
    : packing_(std::move(packing)), model_(model), options_(options) {
  options_.validate();
  validate_packing(packing_);
  law_ = model_.contact_law(packing_.mu);
  n_disks_ = packing_.size();
  frictional_ = packing_.mu > 0.0;
  dof_ = (frictional_ ? 3 : 2) * (inertial() ? 2 : 1);
  max_diameter_ = *std::max_element(packing_.diameters.begin(), packing_.diameters.end());
  inv_rot_drag_.resize(n_disks_);
  inv_inertia_.resize(n_disks_);
  for (std::size_t i = 0; i < n_disks_; ++i) {
    inv_rot_drag_[i] = 1.0 / model_.rotational_drag(packing_.diameters[i]);
    inv_inertia_[i] = 1.0 / model_.moment_of_inertia(packing_.diameters[i]);
  }
  drive_of_.assign(n_disks_, -1);
  for (std::size_t k = 0; k < options_.drives.size(); ++k) {
    const auto d = options_.drives[k].disk;
    if (d < 0 || static_cast<std::size_t>(d) >= n_disks_ || !options_.drives[k].velocity)
      throw ConfigError("drive " + std::to_string(k) + " names no valid disk or velocity");
    drive_of_[d] = static_cast<int>(k);
  }
  if (!frictional_)
    for (auto& c : packing_.contacts) {
      c.xi = 0.0;
      c.sliding = false;
    }
  velocity_.assign(n_disks_, Vec2{});
  spin_.assign(n_disks_, 0.0);
  force_.resize(n_disks_);
  torque_.resize(n_disks_);
  vel_.resize(n_disks_);
  omega_.resize(n_disks_);
  rebuild_neighbours();
  normalize_modes();
}

void DiskSystem::set_velocities(const std::vector<Vec2>& v, const std::vector<double>& omega) {
  if (v.size() != n_disks_ || omega.size() != n_disks_)
    throw ConfigError("set_velocities: expected one velocity and one spin per disk");
  std::copy(v.begin(), v.end(), velocity_.begin());
  std::copy(omega.begin(), omega.end(), spin_.begin());
}

// ------------------------------------------------------------------ layout

void DiskSystem::pack_state(double* y) const {
  const std::size_t vel = frictional_ ? 3 : 2;
  for (std::size_t i = 0; i < n_disks_; ++i) {
    double* s = y + i * dof_;
    s[0] = packing_.positions[i].x;
    s[1] = packing_.positions[i].y;
    if (frictional_) s[2] = packing_.angles[i];
    if (inertial()) {
      s[vel] = velocity_[i].x;
      s[vel + 1] = velocity_[i].y;
      if (frictional_) s[5] = spin_[i];
    }
  }
  if (frictional_)
    for (std::size_t c = 0; c < contacts().size(); ++c) y[xi_index(c)] = contacts()[c].xi;
}

void DiskSystem::unpack_state(const double* y) {
  const std::size_t vel = frictional_ ? 3 : 2;
  for (std::size_t i = 0; i < n_disks_; ++i) {
    const double* s = y + i * dof_;
    packing_.positions[i] = packing_.box.wrap({s[0], s[1]});
    if (frictional_) packing_.angles[i] = s[2];
    if (inertial()) {
      velocity_[i] = {s[vel], s[vel + 1]};
      if (frictional_) spin_[i] = s[5];
    }
  }
  if (frictional_)
    for (std::size_t c = 0; c < contacts().size(); ++c) packing_.contacts[c].xi = y[xi_index(c)];
}

// ----------------------------------------------------------------- the ODE

void DiskSystem::compute_forces(const double* y) const {
  const auto& cs = contacts();
  geometry_.resize(cs.size());
  fn_.resize(cs.size());
  std::fill(force_.begin(), force_.end(), Vec2{});
  std::fill(torque_.begin(), torque_.end(), 0.0);
  for_each_contact(
      packing_.box, packing_.diameters, cs, law_,
      [&](std::int32_t i) { return position(y, static_cast<std::size_t>(i)); },
      [&](std::size_t c) { return stretch(y, c); },
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g,
          const PairForce& f) {
        geometry_[c] = g;
        fn_[c] = f.fn;
        force_[i] += f.force_i;
        force_[j] -= f.force_i;
        torque_[i] += f.torque;
        torque_[j] += f.torque;
      });
}

void DiskSystem::disk_velocities(double t, const double* y) const {
  const std::size_t vel = frictional_ ? 3 : 2;
  for (std::size_t i = 0; i < n_disks_; ++i) {
    if (drive_of_[i] >= 0) {
      const Drive& d = options_.drives[drive_of_[i]];
      vel_[i] = d.velocity(t);
      omega_[i] = d.spin ? d.spin(t) : 0.0;
    } else if (inertial()) {
      const double* s = y + i * dof_;
      vel_[i] = {s[vel], s[vel + 1]};
      omega_[i] = frictional_ ? s[5] : 0.0;
    } else {
      vel_[i] = (1.0 / model_.drag) * force_[i];
      omega_[i] = torque_[i] * inv_rot_drag_[i];
    }
  }
}

void DiskSystem::forces_at(const double* y, std::vector<Vec2>& force,
                           std::vector<double>& torque) const {
  compute_forces(y);
  force = force_;
  torque = torque_;
}

void DiskSystem::rhs(double t, const double* y, double* ydot) const {
  ++rhs_evals_;
  compute_forces(y);
  disk_velocities(t, y);
  const std::size_t vel = frictional_ ? 3 : 2;
  for (std::size_t i = 0; i < n_disks_; ++i) {
    double* d = ydot + i * dof_;
    d[0] = vel_[i].x;
    d[1] = vel_[i].y;
    if (frictional_) d[2] = omega_[i];
    if (inertial()) {
      if (drive_of_[i] >= 0) {  // prescribed motion: the velocity state is unused
        d[vel] = d[vel + 1] = 0.0;
        if (frictional_) d[5] = 0.0;
      } else {
        const double inv_mass = 1.0 / model_.mass;
        d[vel] = inv_mass * (force_[i].x - model_.drag * vel_[i].x);
        d[vel + 1] = inv_mass * (force_[i].y - model_.drag * vel_[i].y);
        if (frictional_)
          d[5] = inv_inertia_[i] *
                 (torque_[i] - model_.rotational_drag(packing_.diameters[i]) * omega_[i]);
      }
    }
  }
  if (!frictional_) return;
  const auto& cs = contacts();
  for (std::size_t c = 0; c < cs.size(); ++c) {
    const PairGeometry& g = geometry_[c];
    const std::int32_t i = cs[c].i, j = cs[c].j;
    double rate;
    if (cs[c].sliding) {
      const double s = slip_sign_[c];
      rate = s * (law_.mu / law_.k_tangential) * normal_force_rate(law_, g, vel_[i], vel_[j]);
    } else {
      rate = tangential_slip_rate(g, vel_[i], vel_[j], omega_[i], omega_[j]);
    }
    ydot[xi_index(c)] = rate;
  }
}

// ------------------------------------------------------------------ events

void DiskSystem::rebuild_neighbours() {
  const double cutoff = max_diameter_ + options_.skin;
  cells_.pairs_within(packing_.box, packing_.positions, cutoff, neighbours_);
  build_positions_ = packing_.positions;
  rebuild_candidates();
}

void DiskSystem::rebuild_candidates() {
  // Both lists are sorted by (i, j): a merge leaves the pairs not in contact.
  candidates_.clear();
  const auto& cs = contacts();
  std::size_t k = 0;
  for (const auto& p : neighbours_) {
    while (k < cs.size() && (cs[k].i < p.i || (cs[k].i == p.i && cs[k].j < p.j))) ++k;
    if (k < cs.size() && cs[k].i == p.i && cs[k].j == p.j) continue;
    candidates_.push_back(p);
  }
  rebuild_roots();
}

void DiskSystem::rebuild_roots() {
  const std::size_t nc = contacts().size();
  // The slip direction is part of the mode: taken from xi when the mode is
  // set, not from the state during a step, where a stage value of a stretch
  // near zero (a sliding contact about to open) could flip it.
  slip_sign_.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) slip_sign_[c] = contacts()[c].xi >= 0.0 ? 1.0 : -1.0;
  root_direction_.clear();
  root_direction_.insert(root_direction_.end(), candidates_.size(), +1);
  root_breakage_ = root_direction_.size();
  root_direction_.insert(root_direction_.end(), nc, -1);
  root_coulomb_ = root_direction_.size();
  if (frictional_) root_direction_.insert(root_direction_.end(), nc, -1);
  root_neighbour_ = root_direction_.size();
  root_direction_.insert(root_direction_.end(), n_disks_, -1);
  root_timer_ = root_direction_.size();
  root_direction_.push_back(-1);
}

bool DiskSystem::is_held(std::int32_t i, std::int32_t j) const {
  if (next_release_ > 1e299) return false;  // no hold active anywhere
  const auto it = history_.find(static_cast<std::int64_t>(i) * n_disks_ + j);
  return it != history_.end() && it->second.release > -1e299;
}

void DiskSystem::roots(double t, const double* y, double* g) const {
  ++root_evals_;
  // Held pairs get a constant +1: their roots can never cross zero.
  std::size_t k = 0;
  for (const auto& p : candidates_) g[k++] = creation_root(p, y);
  compute_forces(y);
  const auto& cs = contacts();
  for (std::size_t c = 0; c < cs.size(); ++c)
    g[root_breakage_ + c] =
        is_held(cs[c].i, cs[c].j) ? 1.0 : geometry_[c].sigma_ij - geometry_[c].r;
  if (frictional_) {
    bool velocities_ready = false;
    for (std::size_t c = 0; c < cs.size(); ++c) {
      double value;
      if (is_held(cs[c].i, cs[c].j)) {
        value = 1.0;
      } else if (!cs[c].sliding) {
        value = coulomb_margin(law_, fn_[c], y[xi_index(c)]);
      } else {
        if (!velocities_ready) {
          disk_velocities(t, y);
          velocities_ready = true;
        }
        const std::int32_t i = cs[c].i, j = cs[c].j;
        value = outward_slip_rate(law_, geometry_[c], slip_sign_[c], vel_[i], vel_[j], omega_[i],
                                  omega_[j]);
      }
      g[root_coulomb_ + c] = value;
    }
  }
  for (std::size_t i = 0; i < n_disks_; ++i) g[root_neighbour_ + i] = neighbour_root(i, y);
  g[root_timer_] = timer_root(t);
  // Ties go to the current mode. Every armed root is positive while its mode
  // is valid (direction -1), except creation (sigma_ij - r, direction +1,
  // negative while apart), so an exact 0 becomes a tiny value of sign
  // -direction. A state exactly on a switching surface happens after events:
  // SUNDIALS reports a root at the end of its bracket where g may be exactly
  // 0, so a new contact can start with sigma_ij - r = 0 and f_n = 0, making
  // its breakage and Coulomb roots both 0. SUNDIALS deactivates a root that
  // is 0 at a restart (re-arming it only after it has left 0, possibly on the
  // wrong side: xi then grew outside the cone unseen), and fails with "Root
  // found at and very near t" (ARK_ILL_INPUT) if it is still 0 a tiny step
  // later (tests/integrate/test_engine_relax.cpp). 1e-100 is far below any
  // physical g yet its products with them stay clear of underflow
  // (SUNDIALS.md 4).
  for (std::size_t r = 0; r < root_direction_.size(); ++r) g[r] = off_zero(r, g[r]);
}

double DiskSystem::creation_root(const CandidatePair& p, const double* y) const {
  // Held pairs get a constant +1: their roots can never cross zero.
  if (is_held(p.i, p.j)) return 1.0;
  return packing_.mean_diameter(p.i, p.j) -
         norm(packing_.box.separation(position(y, p.i), position(y, p.j)));
}

double DiskSystem::neighbour_root(std::size_t i, const double* y) const {
  return 0.25 * options_.skin * options_.skin -
         norm2(packing_.box.separation(position(y, i), build_positions_[i]));
}

double DiskSystem::timer_root(double t) const {
  return next_release_ < 1e299 ? next_release_ - t : 1.0;
}

double DiskSystem::root_value(std::size_t r, double t, const double* y) const {
  double g;
  if (r < root_breakage_) {
    g = creation_root(candidates_[r], y);
  } else if (r < root_neighbour_) {
    const bool breakage = r < root_coulomb_;
    const std::size_t c = r - (breakage ? root_breakage_ : root_coulomb_);
    const Contact& k = contacts()[c];
    if (is_held(k.i, k.j)) return 1.0;
    const PairGeometry geo =
        pair_geometry(packing_.box.separation(position(y, k.i), position(y, k.j)),
                      0.5 * (packing_.diameters[k.i] + packing_.diameters[k.j]));
    if (breakage) {
      g = geo.sigma_ij - geo.r;
    } else if (!k.sliding) {
      g = coulomb_margin(law_, pair_force(law_, geo, y[xi_index(c)]).fn, y[xi_index(c)]);
    } else {
      compute_forces(y);
      disk_velocities(t, y);
      g = outward_slip_rate(law_, geometry_[c], slip_sign_[c], vel_[k.i], vel_[k.j], omega_[k.i],
                            omega_[k.j]);
    }
  } else if (r < root_timer_) {
    g = neighbour_root(r - root_neighbour_, y);
  } else {
    g = timer_root(t);
  }
  return off_zero(r, g);
}

bool DiskSystem::root_inputs(std::size_t r, std::vector<std::size_t>& inputs) const {
  auto disk = [&](std::size_t i) {
    inputs.push_back(position_index(i));
    inputs.push_back(position_index(i) + 1);
  };
  if (r < root_breakage_) {
    disk(candidates_[r].i);
    disk(candidates_[r].j);
  } else if (r < root_neighbour_) {
    const bool breakage = r < root_coulomb_;
    const std::size_t c = r - (breakage ? root_breakage_ : root_coulomb_);
    const Contact& k = contacts()[c];
    if (!breakage && k.sliding) return false;
    disk(k.i);
    disk(k.j);
    if (!breakage) inputs.push_back(xi_index(c));
  } else if (r < root_timer_) {
    disk(r - root_neighbour_);
  }
  return true;
}

bool DiskSystem::note_event(double t, std::int32_t i, std::int32_t j) {
  PairHistory& h = history_[static_cast<std::int64_t>(i) * n_disks_ + j];
  if (t - h.window_start > options_.chatter.window) {
    h.window_start = t;
    h.events = 0;
  }
  if (++h.events <= options_.chatter.max_events) return false;
  // Chattering: freeze this pair's mode for a hold that doubles each time.
  h.release = t + options_.chatter.first_hold * std::ldexp(1.0, std::min(h.holds, 60));
  ++h.holds;
  h.events = 0;
  h.window_start = t;
  next_release_ = std::min(next_release_, h.release);
  ++counts_.chatter_holds;
  return true;
}

void DiskSystem::release_holds(double t) {
  next_release_ = 1e300;
  for (auto& [key, h] : history_) {
    if (h.release <= t) h.release = -1e300;
    if (h.release > t) next_release_ = std::min(next_release_, h.release);
  }
}

EventOutcome DiskSystem::handle_events(double t, const double* y, const int* found) {
  EventOutcome out;
  const std::size_t old_size = size();
  unpack_state(y);
  compute_forces(y);
  disk_velocities(t, y);

  auto& cs = packing_.contacts;
  std::vector<Contact> created;
  std::vector<bool> remove(cs.size(), false);
  bool rebuild = false;
  bool release = false;

  // A new contact starts at the apex of its cone (f_n = 0, xi = 0). It sticks
  // only if the cone opens at least as fast as the spring stretches,
  // mu df_n/dt >= Kt |w|; otherwise it slides from the start, in the
  // direction s = sign(w), with xi = s mu f_n / Kt (kept nonzero so that xi
  // carries s even when f_n rounds to 0). Created sticking regardless, such
  // a contact leaves the cone at once: a zero-length stick phase and one
  // more event and restart (about 15 per 32-disk relaxation, seen in
  // tests/integrate/test_engine_relax.cpp).
  auto new_contact = [&](std::int32_t i, std::int32_t j) {
    Contact c{i, j, 0.0, false};
    if (!frictional_) return c;
    const PairGeometry g = pair_geometry(packing_.box.separation(position(y, i), position(y, j)),
                                         packing_.mean_diameter(i, j));
    const double w = tangential_slip_rate(g, vel_[i], vel_[j], omega_[i], omega_[j]);
    const double s = w >= 0.0 ? 1.0 : -1.0;
    if (outward_slip_rate(law_, g, s, vel_[i], vel_[j], omega_[i], omega_[j]) > 0.0) {
      const double cone = law_.mu * std::max(pair_force(law_, g, 0.0).fn, 0.0) / law_.k_tangential;
      c.sliding = true;
      c.xi = s * std::max(cone, std::numeric_limits<double>::min());
    }
    return c;
  };

  for (std::size_t k = 0; k < candidates_.size(); ++k)
    if (found[k] != 0) {
      const auto& p = candidates_[k];
      ++counts_.creation;
      ++out.applied;
      if (note_event(t, p.i, p.j)) continue;  // held: stays out of contact
      created.push_back(new_contact(p.i, p.j));
    }
  for (std::size_t c = 0; c < cs.size(); ++c) {
    if (found[root_breakage_ + c] != 0) {
      ++counts_.breakage;
      ++out.applied;
      if (!note_event(t, cs[c].i, cs[c].j)) {
        remove[c] = true;
      } else if (frictional_) {  // held in contact: frozen sliding, see below
        cs[c].sliding = true;
      }
      continue;
    }
    if (frictional_ && found[root_coulomb_ + c] != 0) {
      ++out.applied;
      Contact& k = cs[c];
      const double s = k.xi >= 0.0 ? 1.0 : -1.0;
      const double cone = law_.mu * std::max(fn_[c], 0.0) / law_.k_tangential;
      if (!k.sliding) {
        ++counts_.stick_to_slip;
        k.sliding = true;
        k.xi = s * cone;  // onto the cone: the outward rate is then nonzero
      } else {
        ++counts_.slip_to_stick;
        k.sliding = false;
        k.xi = s * inside_cone(cone);  // strictly inside
      }
      // A held contact is frozen *sliding* on its cone: a frozen stick would
      // let xi leave the cone for the whole hold, while the sliding mode keeps
      // Kt|xi| = mu f_n (Coulomb) at the price of friction possibly working
      // the wrong way for at most the hold time.
      if (note_event(t, k.i, k.j)) {
        k.sliding = true;
        k.xi = s * cone;
      }
    }
  }
  for (std::size_t i = 0; i < n_disks_; ++i)
    if (found[root_neighbour_ + i] != 0) rebuild = true;
  if (found[root_timer_] != 0) release = true;

  if (!created.empty() || std::find(remove.begin(), remove.end(), true) != remove.end()) {
    std::vector<Contact> kept;
    kept.reserve(cs.size() + created.size());
    for (std::size_t c = 0; c < cs.size(); ++c)
      if (!remove[c]) kept.push_back(cs[c]);
    kept.insert(kept.end(), created.begin(), created.end());
    std::sort(kept.begin(), kept.end(), [](const Contact& a, const Contact& b) {
      return a.i != b.i ? a.i < b.i : a.j < b.j;
    });
    cs = std::move(kept);
  }
  if (frictional_) settle_sliding_modes(t);
  if (release) {
    release_holds(t);
    normalize_modes();  // also rebuilds neighbours
  } else if (rebuild) {
    ++counts_.neighbour_rebuilds;
    ++out.applied;
    rebuild_neighbours();
  } else {
    rebuild_candidates();
  }
  out.size_changed = size() != old_size;
  return out;
}

void DiskSystem::settle_sliding_modes(double t) {
  // An event changes forces or velocities discontinuously: a re-stuck xi
  // moves inside its cone by the stretch margin, a contact appears or goes.
  // A sliding contact's slip-to-stick root (its outward slip rate) may then
  // jump below zero at the restart, where no sign change is ever seen, and
  // the contact would slide inward for good. Measured: a protocol B
  // minimization in which a disk whose three contacts all slid on their
  // cones spun at constant U with a torque residual of 4.3e-4 <f_n> sigma_s,
  // to t = 2e10. So every sliding contact whose outward rate is not positive
  // after the event sticks, until the modes are consistent.
  auto& cs = packing_.contacts;
  std::vector<double> y(size());
  for (std::size_t pass = 0; pass < cs.size() + 1; ++pass) {
    pack_state(y.data());
    compute_forces(y.data());
    disk_velocities(t, y.data());
    bool changed = false;
    for (std::size_t c = 0; c < cs.size(); ++c) {
      Contact& k = cs[c];
      if (!k.sliding || is_held(k.i, k.j)) continue;
      const double s = k.xi >= 0.0 ? 1.0 : -1.0;
      if (outward_slip_rate(law_, geometry_[c], s, vel_[k.i], vel_[k.j], omega_[k.i],
                            omega_[k.j]) > 0.0)
        continue;
      ++counts_.slip_to_stick;
      if (note_event(t, k.i, k.j)) continue;  // chattering: held sliding
      const double cone = law_.mu * std::max(fn_[c], 0.0) / law_.k_tangential;
      k.sliding = false;
      k.xi = s * inside_cone(cone);
      changed = true;
    }
    if (!changed) return;
  }
}

void DiskSystem::normalize_modes() {
  // Contacts follow the overlaps (held pairs keep their current state).
  auto& cs = packing_.contacts;
  rebuild_neighbours();
  std::vector<Contact> updated;
  updated.reserve(cs.size());
  std::size_t k = 0;
  for (const auto& p : neighbours_) {
    while (k < cs.size() && (cs[k].i < p.i || (cs[k].i == p.i && cs[k].j < p.j))) ++k;
    const bool in_contact = k < cs.size() && cs[k].i == p.i && cs[k].j == p.j;
    const double r = norm(packing_.box.separation(packing_.positions[p.i], packing_.positions[p.j]));
    const bool overlapping = r < packing_.mean_diameter(p.i, p.j);
    const bool keep = is_held(p.i, p.j) ? in_contact : overlapping;
    if (keep) updated.push_back(in_contact ? cs[k] : Contact{p.i, p.j, 0.0, false});
  }
  cs = std::move(updated);
  if (frictional_) {
    std::vector<double> y(size());
    pack_state(y.data());
    compute_forces(y.data());
    disk_velocities(0.0, y.data());
    for (std::size_t c = 0; c < cs.size(); ++c) {
      Contact& ct = cs[c];
      if (is_held(ct.i, ct.j)) continue;
      const double fn = std::max(fn_[c], 0.0);
      const double cone = law_.mu * fn / law_.k_tangential;
      const double s = ct.xi >= 0.0 ? 1.0 : -1.0;
      if (std::fabs(ct.xi) >= cone) {
        // Outside or on the cone: the paper's reset onto it; slide if moving
        // outward, otherwise stick just inside.
        ct.sliding = outward_slip_rate(law_, geometry_[c], s, vel_[ct.i], vel_[ct.j], omega_[ct.i],
                                       omega_[ct.j]) > 0.0;
        ct.xi = s * (ct.sliding ? cone : inside_cone(cone));
      } else {
        ct.sliding = false;
      }
    }
  } else {
    for (auto& c : cs) {
      c.xi = 0.0;
      c.sliding = false;
    }
  }
  rebuild_candidates();
}

}  // namespace jamode
