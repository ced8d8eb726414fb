#include "jamode/integrate/euler_integrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "discrete_contacts.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

void EulerOptions::validate() const {
  std::ostringstream msg;
  if (!(dt > 0 && std::isfinite(dt)))
    msg << "euler.dt must be > 0 and finite (got " << dt << ")";
  else if (!(skin > 0 && std::isfinite(skin)))
    msg << "euler.skin must be > 0 and finite (got " << skin << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

EulerIntegrator::EulerIntegrator(const EulerOptions& options) : options_(options) {
  options_.validate();
}

void EulerIntegrator::initialize(DiskSystem& system, double t0) {
  if (system.inertial())
    throw ConfigError("euler: the system must use the overdamped model");
  if (!system.options().drives.empty())
    throw ConfigError("euler: kinematic drives (DiskSystemOptions::drives) are not supported");
  if (!std::isfinite(t0)) throw ConfigError("euler: t0 must be finite");

  system_ = &system;
  t_ = t0;
  steps_ = 0;
  force_evals_ = 0;
  events_ = EventCounts{};
  wall_ = 0.0;

  const Packing& p = system.packing();
  const ModelParams& model = system.model();
  const std::size_t n = p.size();
  frictional_ = system.frictional();
  drag_ = model.drag;
  inv_rot_drag_.resize(n);
  for (std::size_t i = 0; i < n; ++i) inv_rot_drag_[i] = 1.0 / model.rotational_drag(p.diameters[i]);
  const auto [small, large] = std::minmax_element(p.diameters.begin(), p.diameters.end());
  max_step_length_ = 0.5 * *small;
  cutoff_ = *large + options_.skin;

  now_.position = p.positions;
  now_.angle = frictional_ ? p.angles : std::vector<double>(n, 0.0);
  now_.force.assign(n, Vec2{});
  now_.torque.assign(n, 0.0);
  now_.contacts = p.contacts;
  now_.carry.assign(options_.compensated ? n : 0, Vec2{});
  trial_ = now_;
  velocity_.assign(n, Vec2{});
  spin_.assign(n, 0.0);
  now_.contacts.reserve(3 * n);
  trial_.contacts.reserve(3 * n);
  advanced_xi_.reserve(3 * n);
  system.mutable_packing().contacts.reserve(3 * n);

  // Contacts follow the geometry at t0 (the existing ones keep xi), and the
  // Coulomb reset applies, as after every step; the starting mode is not an event.
  cells_.pairs_within(p.box, now_.position, cutoff_, neighbours_);
  build_positions_ = now_.position;
  advanced_xi_.resize(now_.contacts.size());
  for (std::size_t c = 0; c < now_.contacts.size(); ++c) advanced_xi_[c] = now_.contacts[c].xi;
  EventCounts ignored;
  const discrete::Scene scene = discrete::scene_of(system);
  discrete::follow_geometry(scene, neighbours_, now_.contacts, advanced_xi_, trial_.position,
                            trial_.contacts, ignored);
  discrete::reset_and_compute_forces(scene, trial_.position, trial_.contacts, trial_.force,
                                     trial_.torque, ignored);
  ++force_evals_;
  std::swap(now_, trial_);
  publish();
}

void EulerIntegrator::step(double h) {
  const discrete::Scene scene = discrete::scene_of(*system_);
  const Box& box = system_->packing().box;
  const std::size_t n = now_.position.size();
  const double inv_drag = 1.0 / drag_;
  for (std::size_t i = 0; i < n; ++i) {
    velocity_[i] = inv_drag * now_.force[i];
    spin_[i] = frictional_ ? now_.torque[i] * inv_rot_drag_[i] : 0.0;
  }
  // Written so that NaN fails the test, and checked before the cell list sees a position.
  const double max_move = max_step_length_;
  for (std::size_t i = 0; i < n; ++i) {
    const double move = h * norm(velocity_[i]);
    if (!(move <= max_move)) {
      std::ostringstream msg;
      msg.precision(6);
      msg << name() << ": diverged in step " << steps_ + 1 << " at t = " << t_ << " (dt = "
          << options_.dt << "): disk " << i << " would move " << move
          << " in one step, more than " << max_move
          << " sigma_s, so dt is far beyond the stability limit. The packing holds the state "
             "at t = "
          << t_;
      throw IntegrationError(msg.str());
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    trial_.position[i] =
        discrete::drift(box, now_.position[i], h * velocity_[i], now_.carry, trial_.carry, i);
    trial_.angle[i] = now_.angle[i] + h * spin_[i];
  }
  if (frictional_)
    discrete::advance_stretches(scene, now_.contacts, now_.position, velocity_, spin_, h,
                                advanced_xi_);
  else
    advanced_xi_.assign(now_.contacts.size(), 0.0);

  EventCounts events;
  if (discrete::moved_beyond_half_skin(box, trial_.position, build_positions_, options_.skin)) {
    cells_.pairs_within(box, trial_.position, cutoff_, neighbours_);
    build_positions_ = trial_.position;
    ++events.neighbour_rebuilds;
  }
  discrete::follow_geometry(scene, neighbours_, now_.contacts, advanced_xi_, trial_.position,
                            trial_.contacts, events);
  discrete::reset_and_compute_forces(scene, trial_.position, trial_.contacts, trial_.force,
                                     trial_.torque, events);
  ++force_evals_;
  std::swap(now_, trial_);
  events_ += events;
  ++steps_;
}

void EulerIntegrator::publish() {
  Packing& p = system_->mutable_packing();
  std::copy(now_.position.begin(), now_.position.end(), p.positions.begin());
  if (frictional_) std::copy(now_.angle.begin(), now_.angle.end(), p.angles.begin());
  p.contacts = now_.contacts;
}

AdvanceResult EulerIntegrator::advance(double t_limit) {
  const ScopedTimer timer(wall_);

  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (!(t_limit > t_)) return {AdvanceStatus::limit, t_};
  const auto [h, last] = fixed_step(t_, t_limit, options_.dt);
  step(h);
  t_ = last ? t_limit : t_ + h;
  publish();
  return {last ? AdvanceStatus::limit : AdvanceStatus::step, t_};
}

SolverStats EulerIntegrator::stats() const {
  SolverStats s;
  s.steps = steps_;
  s.rhs_evals = force_evals_;
  s.events = events_;
  s.wall_seconds = wall_;
  return s;
}

}  // namespace jamode
