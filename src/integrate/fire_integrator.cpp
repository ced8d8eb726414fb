#include "jamode/integrate/fire_integrator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "discrete_contacts.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

void FireOptions::validate() const {
  std::ostringstream msg;
  if (!(dt > 0 && std::isfinite(dt)))
    msg << "fire.dt must be > 0 and finite (got " << dt << ")";
  else if (!(dt_max >= dt && std::isfinite(dt_max)))
    msg << "fire.dt_max must be finite and >= fire.dt = " << dt << " (got " << dt_max << ")";
  else if (!(dt_min > 0 && dt_min <= dt))
    msg << "fire.dt_min must lie in (0, fire.dt = " << dt << "] (got " << dt_min << ")";
  else if (n_delay < 0)
    msg << "fire.n_delay must be >= 0 (got " << n_delay << ")";
  else if (!(alpha0 >= 0 && alpha0 < 1))
    msg << "fire.alpha0 must lie in [0, 1) (got " << alpha0 << ")";
  else if (!(f_alpha > 0 && f_alpha <= 1))
    msg << "fire.f_alpha must lie in (0, 1] (got " << f_alpha << ")";
  else if (!(f_inc >= 1 && std::isfinite(f_inc)))
    msg << "fire.f_inc must be >= 1 and finite (got " << f_inc << ")";
  else if (!(f_dec > 0 && f_dec < 1))
    msg << "fire.f_dec must lie in (0, 1) (got " << f_dec << ")";
  else if (n_p_negative_max < 1)
    msg << "fire.n_p_negative_max must be >= 1 (got " << n_p_negative_max << ")";
  else if (!(skin > 0 && std::isfinite(skin)))
    msg << "fire.skin must be > 0 and finite (got " << skin << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

FireIntegrator::FireIntegrator(const FireOptions& options) : options_(options) {
  options_.validate();
}

void FireIntegrator::initialize(DiskSystem& system, double t0) {
  if (!system.inertial())
    throw ConfigError(
        "fire: the system must use the inertial model (DiskSystemOptions::dynamics = "
        "Dynamics::inertial), which carries the masses and velocities FIRE uses");
  if (!system.options().drives.empty())
    throw ConfigError("fire: kinematic drives (DiskSystemOptions::drives) are not supported");
  if (!std::isfinite(t0)) throw ConfigError("fire: t0 must be finite");

  // One minimization per initialize(): counters and controller start afresh.
  system_ = &system;
  t_ = t0;
  steps_ = 0;
  force_evals_ = 0;
  resets_ = 0;
  events_ = EventCounts{};
  wall_ = 0.0;
  dt_ = options_.dt;
  alpha_ = options_.alpha0;
  last_step_ = 0.0;
  n_positive_ = 0;
  n_negative_ = 0;

  const Packing& p = system.packing();
  const ModelParams& model = system.model();
  const std::size_t n = p.size();
  frictional_ = system.frictional();
  mass_ = model.mass;
  inertia_.resize(n);
  half_diameter_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    inertia_[i] = model.moment_of_inertia(p.diameters[i]);
    half_diameter_[i] = 0.5 * p.diameters[i];
  }
  const auto [small, large] = std::minmax_element(p.diameters.begin(), p.diameters.end());
  max_step_length_ = 0.5 * *small;
  cutoff_ = *large + options_.skin;

  published_ = false;
  // FIRE starts from rest.
  now_.position = p.positions;
  now_.angle = frictional_ ? p.angles : std::vector<double>(n, 0.0);
  now_.velocity.assign(n, Vec2{});
  now_.spin.assign(n, 0.0);
  now_.force.assign(n, Vec2{});
  now_.torque.assign(n, 0.0);
  now_.contacts = p.contacts;
  trial_ = now_;
  midpoint_.assign(n, Vec2{});
  now_.contacts.reserve(3 * n);
  trial_.contacts.reserve(3 * n);
  advanced_xi_.reserve(3 * n);
  system.mutable_packing().contacts.reserve(3 * n);

  // Contacts follow the geometry at t0: a move of length zero.
  rebuild_neighbours(now_.position);
  EventCounts ignored;  // the starting mode is not an event
  move(0.0, ignored);
  std::swap(now_, trial_);
  publish();
}

void FireIntegrator::rebuild_neighbours(const std::vector<Vec2>& positions) {
  cells_.pairs_within(system_->packing().box, positions, cutoff_, neighbours_);
  build_positions_ = positions;
}

void FireIntegrator::move(double h, EventCounts& events) {
  const Box& box = system_->packing().box;
  const discrete::Scene scene = discrete::scene_of(*system_);
  const std::size_t n = now_.position.size();
  for (std::size_t i = 0; i < n; ++i) {
    midpoint_[i] = now_.position[i] + (0.5 * h) * trial_.velocity[i];
    trial_.position[i] = box.wrap(now_.position[i] + h * trial_.velocity[i]);
    trial_.angle[i] = now_.angle[i] + h * trial_.spin[i];
  }
  if (frictional_)
    discrete::advance_stretches(scene, now_.contacts, midpoint_, trial_.velocity, trial_.spin, h,
                                advanced_xi_);
  if (discrete::moved_beyond_half_skin(box, trial_.position, build_positions_, options_.skin)) {
    rebuild_neighbours(trial_.position);
    ++events.neighbour_rebuilds;
  }
  discrete::follow_geometry(scene, neighbours_, now_.contacts, advanced_xi_, trial_.position,
                            trial_.contacts, events);
  discrete::reset_and_compute_forces(scene, trial_.position, trial_.contacts, trial_.force,
                                     trial_.torque, events, &trial_.totals);
  ++force_evals_;
}

double FireIntegrator::power() const {
  double p = 0.0;
  for (std::size_t i = 0; i < now_.position.size(); ++i)
    p += dot(now_.force[i], now_.velocity[i]) + now_.torque[i] * now_.spin[i];
  return p;
}

void FireIntegrator::step_back(EventCounts& events) {
  // Back to the midpoint of the last drift (x_{n+1} - (h/2) v_{n+1}), with
  // the stretches moved back by the same velocities, then at rest.
  trial_.velocity = now_.velocity;
  trial_.spin = now_.spin;
  move(-0.5 * last_step_, events);
  std::fill(trial_.velocity.begin(), trial_.velocity.end(), Vec2{});
  std::fill(trial_.spin.begin(), trial_.spin.end(), 0.0);
  std::swap(now_, trial_);
}

std::int64_t FireIntegrator::runaway_disk(const State& s, double h) const {
  // Written so that NaN fails the test.
  for (std::size_t i = 0; i < s.velocity.size(); ++i) {
    const double travel = norm(s.velocity[i]) * h;
    const double rim_travel = std::fabs(s.spin[i]) * half_diameter_[i] * h;
    if (!(travel <= max_step_length_) || !(rim_travel <= max_step_length_))
      return static_cast<std::int64_t>(i);
  }
  return -1;
}

void FireIntegrator::diverged(std::int64_t disk, double h) const {
  const std::size_t i = static_cast<std::size_t>(disk);
  std::ostringstream msg;
  msg.precision(6);
  msg << name() << ": diverged in step " << steps_ + 1 << " at t = " << t_ << " (dt = " << h
      << ", dt_max = " << options_.dt_max << "): disk " << disk
      << " has |v| = " << norm(trial_.velocity[i])
      << ", |omega| sigma/2 = " << std::fabs(trial_.spin[i]) * half_diameter_[i]
      << "; a step must move it by less than " << max_step_length_
      << " sigma_s, so dt has grown far beyond the stability limit 2/sqrt(lambda_max) (~0.9 "
         "for m = 1): lower fire.dt_max. The packing holds the state published before this step";
  throw IntegrationError(msg.str());
}

void FireIntegrator::stalled() const {
  std::ostringstream msg;
  msg << name() << ": P <= 0 in more than n_p_negative_max = " << options_.n_p_negative_max
      << " consecutive steps at t = " << t_ << " (step " << steps_ << ", dt = " << dt_
      << "): no step from rest goes downhill (the forces vanish, or dt is too large to "
         "follow them)";
  throw IntegrationError(msg.str());
}

void FireIntegrator::step(double h, EventCounts& events) {
  const std::size_t n = now_.position.size();
  // Kick (semi-implicit Euler: the drift uses the new velocities).
  for (std::size_t i = 0; i < n; ++i) {
    trial_.velocity[i] = now_.velocity[i] + (h / mass_) * now_.force[i];
    trial_.spin[i] = frictional_ ? now_.spin[i] + (h / inertia_[i]) * now_.torque[i] : 0.0;
  }
  // Mix in the mass-weighted space (header): |u|^2 = sum m v^2 + I omega^2,
  // |g|^2 = sum F^2 / m + tau^2 / I.
  double u2 = 0.0, g2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    u2 += mass_ * norm2(trial_.velocity[i]) + inertia_[i] * trial_.spin[i] * trial_.spin[i];
    g2 += norm2(now_.force[i]) / mass_ + now_.torque[i] * now_.torque[i] / inertia_[i];
  }
  if (g2 > 0.0 && alpha_ > 0.0) {
    const double keep = 1.0 - alpha_;
    const double scale = alpha_ * std::sqrt(u2 / g2);
    for (std::size_t i = 0; i < n; ++i) {
      trial_.velocity[i] = keep * trial_.velocity[i] + (scale / mass_) * now_.force[i];
      if (frictional_)
        trial_.spin[i] = keep * trial_.spin[i] + (scale / inertia_[i]) * now_.torque[i];
    }
  }
  // Checked before anything uses the new positions (the cell list would not
  // survive a NaN).
  if (const std::int64_t bad = runaway_disk(trial_, h); bad >= 0) diverged(bad, h);
  move(h, events);
  std::swap(now_, trial_);
}

void FireIntegrator::publish() {
  Packing& p = system_->mutable_packing();
  std::copy(now_.position.begin(), now_.position.end(), p.positions.begin());
  if (frictional_) std::copy(now_.angle.begin(), now_.angle.end(), p.angles.begin());
  p.contacts = now_.contacts;
  system_->set_velocities(now_.velocity, now_.spin);
  sums_ = ContactSums{&now_.force, &now_.torque, &now_.totals.fn, now_.totals.energy,
                      now_.totals.max_coulomb_excess};
  published_ = true;
}

AdvanceResult FireIntegrator::advance(double t_limit) {
  const ScopedTimer timer(wall_);

  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (!(t_limit > t_)) return {AdvanceStatus::limit, t_};

  // An IntegrationError leaves the DiskSystem at the last published state;
  // the integrator itself must then be initialized again.
  EventCounts events;
  bool reset = false;
  published_ = false;  // until this step is published (an error leaves the last one)
  if (steps_ > 0) {  // from rest P = 0, which is not a reset
    if (power() > 0.0) {
      ++n_positive_;
      n_negative_ = 0;
      if (n_positive_ > options_.n_delay) {
        dt_ = std::min(dt_ * options_.f_inc, options_.dt_max);
        alpha_ *= options_.f_alpha;
      }
    } else {
      n_positive_ = 0;
      ++n_negative_;
      if (n_negative_ > options_.n_p_negative_max) stalled();
      if (!(options_.initial_delay && steps_ < options_.n_delay)) {
        if (dt_ * options_.f_dec >= options_.dt_min) dt_ *= options_.f_dec;
        alpha_ = options_.alpha0;
      }
      step_back(events);
      reset = true;
    }
  }
  const auto [h, last] = fixed_step(t_, t_limit, dt_);
  step(h, events);
  last_step_ = h;
  t_ = last ? t_limit : t_ + h;
  ++steps_;
  if (reset) ++resets_;
  events_ += events;
  publish();
  return {last ? AdvanceStatus::limit : AdvanceStatus::step, t_};
}

SolverStats FireIntegrator::stats() const {
  SolverStats s;
  s.steps = steps_;
  // P <= 0 resets are FIRE's rejected steps (each undoes half of the last
  // move); SolverStats has no field of its own for them.
  s.failed_steps = resets_;
  s.rhs_evals = force_evals_;
  s.events = events_;
  s.wall_seconds = wall_;
  return s;
}

}  // namespace jamode
