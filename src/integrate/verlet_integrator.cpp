#include "jamode/integrate/verlet_integrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "discrete_contacts.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

void VerletOptions::validate() const {
  std::ostringstream msg;
  if (!(dt > 0 && std::isfinite(dt)))
    msg << "verlet.dt must be > 0 and finite (got " << dt << ")";
  else if (!(skin > 0 && std::isfinite(skin)))
    msg << "verlet.skin must be > 0 and finite (got " << skin << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

VerletIntegrator::VerletIntegrator(const VerletOptions& options) : options_(options) {
  options_.validate();
}

void VerletIntegrator::initialize(DiskSystem& system, double t0) {
  if (!system.inertial())
    throw ConfigError(
        "verlet: the system must use the inertial model (DiskSystemOptions::dynamics = "
        "Dynamics::inertial)");
  if (!system.options().drives.empty())
    throw ConfigError("verlet: kinematic drives (DiskSystemOptions::drives) are not supported");
  if (!std::isfinite(t0)) throw ConfigError("verlet: t0 must be finite");
  published_ = false;

  // One integration per initialize(): counters start from zero.
  system_ = &system;
  t_ = t0;
  steps_ = 0;
  force_evals_ = 0;
  events_ = EventCounts{};
  wall_ = 0.0;

  const Packing& p = system.packing();
  const ModelParams& model = system.model();
  const std::size_t n = p.size();
  law_ = system.law();
  frictional_ = system.frictional();
  mass_ = model.mass;
  drag_ = model.drag;
  inertia_.resize(n);
  rot_drag_.resize(n);
  half_diameter_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    inertia_[i] = model.moment_of_inertia(p.diameters[i]);
    rot_drag_[i] = model.rotational_drag(p.diameters[i]);
    half_diameter_[i] = 0.5 * p.diameters[i];
  }
  const auto [small, large] = std::minmax_element(p.diameters.begin(), p.diameters.end());
  max_step_length_ = 0.5 * *small;  // half a small diameter per step
  cutoff_ = *large + options_.skin;

  now_.position = p.positions;
  now_.angle = frictional_ ? p.angles : std::vector<double>(n, 0.0);
  now_.velocity = system.velocities();
  now_.spin = frictional_ ? system.spins() : std::vector<double>(n, 0.0);
  now_.force.assign(n, Vec2{});
  now_.torque.assign(n, 0.0);
  now_.contacts = p.contacts;
  now_.carry.assign(options_.compensated ? n : 0, Vec2{});
  trial_ = now_;
  midpoint_.assign(n, Vec2{});
  // Room for a dense contact network, so that growth rarely reallocates.
  now_.contacts.reserve(3 * n);
  trial_.contacts.reserve(3 * n);
  advanced_xi_.reserve(3 * n);
  system.mutable_packing().contacts.reserve(3 * n);  // publish() copies into it

  // Contacts follow the geometry at t0, exactly as after every step: the
  // existing ones keep their stretch, and the Coulomb reset applies.
  rebuild_neighbours(now_.position);
  advanced_xi_.resize(now_.contacts.size());
  for (std::size_t c = 0; c < now_.contacts.size(); ++c) advanced_xi_[c] = now_.contacts[c].xi;
  EventCounts ignored;  // the starting mode is not an event
  find_contacts(ignored);
  reset_and_compute_forces(trial_, ignored);
  std::swap(now_, trial_);
  publish();
}

void VerletIntegrator::rebuild_neighbours(const std::vector<Vec2>& positions) {
  cells_.pairs_within(system_->packing().box, positions, cutoff_, neighbours_);
  build_positions_ = positions;
}

bool VerletIntegrator::needs_rebuild(const std::vector<Vec2>& positions) const {
  return discrete::moved_beyond_half_skin(system_->packing().box, positions, build_positions_,
                                          options_.skin);
}

void VerletIntegrator::advance_stretches(double h) {
  // dxi = h w at the midpoint of the step: half-step velocities and the
  // geometry at x + (h/2) v', so the update is second order.
  discrete::advance_stretches(discrete::scene_of(*system_), now_.contacts, midpoint_,
                              trial_.velocity, trial_.spin, h, advanced_xi_);
}

void VerletIntegrator::find_contacts(EventCounts& events) {
  // trial_.contacts := pairs overlapping at trial_.position; surviving
  // contacts carry their stretch (advanced_xi_) and sliding flag over.
  discrete::follow_geometry(discrete::scene_of(*system_), neighbours_, now_.contacts, advanced_xi_,
                            trial_.position, trial_.contacts, events);
}

void VerletIntegrator::reset_and_compute_forces(State& s, EventCounts& events) {
  discrete::reset_and_compute_forces(discrete::scene_of(*system_), s.position, s.contacts, s.force,
                                     s.torque, events, &s.totals);
  ++force_evals_;
}

std::int64_t VerletIntegrator::runaway_disk(const State& s) const {
  // Written so that NaN fails the test.
  const double max_speed = max_step_length_ / options_.dt;
  for (std::size_t i = 0; i < s.velocity.size(); ++i) {
    const double speed = norm(s.velocity[i]);
    const double rim_speed = std::fabs(s.spin[i]) * half_diameter_[i];
    if (!(speed <= max_speed) || !(rim_speed <= max_speed)) return static_cast<std::int64_t>(i);
  }
  return -1;
}

void VerletIntegrator::diverged(std::int64_t disk, const char* where, double h) {
  const std::size_t i = static_cast<std::size_t>(disk);
  std::ostringstream msg;
  msg.precision(6);
  msg << name() << ": diverged in step " << steps_ + 1 << " at t = " << t_
      << " (dt = " << options_.dt;
  if (h != options_.dt) msg << ", this step " << h;
  msg << ") after the " << where << ": disk " << disk << " has |v| = " << norm(trial_.velocity[i])
      << ", |omega| sigma/2 = " << std::fabs(trial_.spin[i]) * half_diameter_[i]
      << "; a finite step must keep both below " << max_step_length_
      << " sigma_s / dt, so dt is far beyond the stability limit. The packing holds the state "
         "at t = "
      << t_;
  throw IntegrationError(msg.str());
}

void VerletIntegrator::step(double h) {
  const Box& box = system_->packing().box;
  const std::size_t n = now_.position.size();
  const double kick = 0.5 * h / mass_;

  // Half kick with the drag explicit, then drift.
  for (std::size_t i = 0; i < n; ++i) {
    trial_.velocity[i] = now_.velocity[i] + kick * (now_.force[i] - drag_ * now_.velocity[i]);
    const double spin_kick = 0.5 * h / inertia_[i];
    trial_.spin[i] = frictional_
                         ? now_.spin[i] + spin_kick * (now_.torque[i] - rot_drag_[i] * now_.spin[i])
                         : 0.0;
  }
  // Checked before anything uses the new positions (the cell list would
  // not survive a NaN).
  if (const std::int64_t bad = runaway_disk(trial_); bad >= 0) diverged(bad, "half kick", h);
  for (std::size_t i = 0; i < n; ++i) {
    midpoint_[i] = now_.position[i] + (0.5 * h) * trial_.velocity[i];
    trial_.position[i] = discrete::drift(box, now_.position[i], h * trial_.velocity[i],
                                         now_.carry, trial_.carry, i);
    trial_.angle[i] = now_.angle[i] + h * trial_.spin[i];
  }
  if (frictional_) advance_stretches(h);

  EventCounts events;
  const bool rebuilt = needs_rebuild(trial_.position);
  if (rebuilt) {
    rebuild_neighbours(trial_.position);
    ++events.neighbour_rebuilds;
  }
  find_contacts(events);
  reset_and_compute_forces(trial_, events);

  // Half kick with the drag implicit.
  const double damp = 1.0 / (1.0 + kick * drag_);
  for (std::size_t i = 0; i < n; ++i) {
    trial_.velocity[i] = damp * (trial_.velocity[i] + kick * trial_.force[i]);
    if (frictional_) {
      const double spin_kick = 0.5 * h / inertia_[i];
      trial_.spin[i] =
          (trial_.spin[i] + spin_kick * trial_.torque[i]) / (1.0 + spin_kick * rot_drag_[i]);
    }
  }
  if (const std::int64_t bad = runaway_disk(trial_); bad >= 0) {
    if (rebuilt) rebuild_neighbours(now_.position);  // back to the accepted state
    diverged(bad, "force update", h);
  }

  std::swap(now_, trial_);
  events_ += events;
  ++steps_;
}

void VerletIntegrator::publish() {
  Packing& p = system_->mutable_packing();
  std::copy(now_.position.begin(), now_.position.end(), p.positions.begin());
  if (frictional_) std::copy(now_.angle.begin(), now_.angle.end(), p.angles.begin());
  p.contacts = now_.contacts;  // copy assignment reuses the capacity
  system_->set_velocities(now_.velocity, now_.spin);
  sums_ = ContactSums{&now_.force, &now_.torque, &now_.totals.fn, now_.totals.energy,
                      now_.totals.max_coulomb_excess};
  published_ = true;
}

AdvanceResult VerletIntegrator::advance(double t_limit) {
  const ScopedTimer timer(wall_);

  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (!(t_limit > t_)) return {AdvanceStatus::limit, t_};
  published_ = false;  // until this step is published (an error leaves the last one)
  const auto [h, last] = fixed_step(t_, t_limit, options_.dt);
  step(h);
  t_ = last ? t_limit : t_ + h;
  publish();
  return {last ? AdvanceStatus::limit : AdvanceStatus::step, t_};
}

SolverStats VerletIntegrator::stats() const {
  SolverStats s;
  s.steps = steps_;
  s.rhs_evals = force_evals_;
  s.events = events_;
  s.wall_seconds = wall_;
  return s;
}

}  // namespace jamode
