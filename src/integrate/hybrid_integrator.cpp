#include "jamode/integrate/hybrid_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"
#include "jamode/system/jacobian.hpp"

namespace jamode {

void HybridOptions::validate() const {
  std::ostringstream msg;
  if (window < 1) msg << "erk-bdf switch window must be >= 1 step (got " << window << ")";
  else if (!(decay > 0 && decay < 1))
    msg << "erk-bdf switch decay must lie in (0, 1) (got " << decay << ")";
  else if (max_events < 0)
    msg << "erk-bdf switch max_events must be >= 0 (got " << max_events << ")";
  else if (stiff_window < 0)
    msg << "erk-bdf stiffness window must be >= 0 steps (got " << stiff_window << ")";
  else if (!(stiff_fraction > 0 && stiff_fraction <= 10))
    msg << "erk-bdf stiffness fraction must lie in (0, 10] (got " << stiff_fraction << ")";
  else if (return_events < 0)
    msg << "erk-bdf return_events must be >= 0 (got " << return_events << ")";
  else if (return_window < 0)
    msg << "erk-bdf return window must be >= 0 BDF steps (got " << return_window << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

namespace {

/// U and max_i |F_i| / <f_n> of the system's current state.
HybridIntegrator::Progress progress_of(const DiskSystem& system) {
  const ForceEvaluation e = evaluate_forces(system.packing(), system.model());
  HybridIntegrator::Progress p;
  p.energy = e.energy();
  double max_force = 0.0, sum_fn = 0.0;
  int loaded = 0;
  for (const Vec2& f : e.forces) max_force = std::max(max_force, norm(f));
  for (const ContactForce& c : e.contacts)
    if (c.force.fn > 0.0) {
      sum_fn += c.force.fn;
      ++loaded;
    }
  p.rel_force = loaded > 0 ? max_force * loaded / sum_fn : 0.0;
  p.events = system.event_counts().total();
  return p;
}

}  // namespace

HybridIntegrator::HybridIntegrator(const ArkodeOptions& erk, const CvodeOptions& bdf,
                                   const HybridOptions& options, double stability_interval)
    : erk_options_(erk), bdf_options_(bdf), options_(options),
      stability_interval_(stability_interval) {
  erk_options_.implicit = false;
  erk_options_.validate();
  bdf_options_.validate();
  options_.validate();
  if (!(stability_interval_ > 0)) stability_interval_ = real_stability_boundary(erk_options_.table);
}

HybridIntegrator::~HybridIntegrator() = default;

void HybridIntegrator::initialize(DiskSystem& system, double t0) {
  if (system.inertial()) throw ConfigError("erk-bdf integrates the overdamped model only");
  system_ = &system;
  bdf_.reset();
  switch_time_ = 0.0;
  switch_reason_.clear();
  switches_to_bdf_ = returns_to_erk_ = 0;
  finished_ = SolverStats{};
  start_erk(t0, erk_options_.initial_step);
}

void HybridIntegrator::start_erk(double t0, double initial_step) {
  ArkodeOptions o = erk_options_;
  if (initial_step > 0) o.initial_step = initial_step;
  erk_ = std::make_unique<ArkodeIntegrator>(o);
  erk_->initialize(*system_, t0);
  steps_since_check_ = 0;
  at_check_ = progress_of(*system_);
  calls_since_stiff_check_ = 0;
  stiff_check_time_ = t0;
  stiff_check_events_ = at_check_.events;
}

double HybridIntegrator::time() const {
  if (bdf_) return bdf_->time();
  return erk_ ? erk_->time() : 0.0;
}

namespace {

/// The counters an integrator keeps itself (the system keeps RHS, roots, events).
SolverStats own_counters(const SolverStats& s) {
  SolverStats o;
  o.steps = s.steps;
  o.failed_steps = s.failed_steps;
  o.jac_evals = s.jac_evals;
  o.lin_setups = s.lin_setups;
  o.lin_solves = s.lin_solves;
  o.restarts = s.restarts;
  o.resizes = s.resizes;
  o.wall_seconds = s.wall_seconds;
  return o;
}

}  // namespace

void HybridIntegrator::switch_to_bdf(const char* reason) {
  if (switches_to_bdf_++ == 0) {
    switch_reason_ = reason;
    switch_time_ = erk_->time();
  }
  CvodeOptions o = bdf_options_;
  const double h = erk_->current_step();
  if (h > 0) o.initial_step = h;
  const double t = erk_->time();
  finished_ += own_counters(erk_->stats());
  erk_.reset();
  bdf_ = std::make_unique<CvodeIntegrator>(o);
  bdf_->initialize(*system_, t);
  bdf_calls_ = 0;
  bdf_window_events_ = system_->event_counts().total();
}

void HybridIntegrator::return_to_erk() {
  ++returns_to_erk_;
  const double t = bdf_->time();
  const double h = bdf_->current_step();
  finished_ += own_counters(bdf_->stats());
  bdf_.reset();
  start_erk(t, h);
}

bool HybridIntegrator::stiff_now() {
  const double t = erk_->time();
  const double mean_step = (t - stiff_check_time_) / static_cast<double>(calls_since_stiff_check_);
  const std::int64_t events = system_->event_counts().total();
  const bool quiet = events - stiff_check_events_ <= options_.max_events;
  calls_since_stiff_check_ = 0;
  stiff_check_time_ = t;
  stiff_check_events_ = events;
  if (!quiet) return false;
  return mean_step * estimate_spectral_radius(*system_, t) >=
         options_.stiff_fraction * stability_interval_;
}

AdvanceResult HybridIntegrator::advance(double t_limit) {
  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (bdf_) {
    const AdvanceResult a = bdf_->advance(t_limit);
    if (a.status != AdvanceStatus::limit && options_.return_window > 0 &&
        ++bdf_calls_ >= options_.return_window) {
      const std::int64_t events = system_->event_counts().total();
      const bool eventful = events - bdf_window_events_ > options_.return_events;
      bdf_calls_ = 0;
      bdf_window_events_ = events;
      if (eventful) return_to_erk();
    }
    return a;
  }
  const AdvanceResult a = erk_->advance(t_limit);
  if (a.status == AdvanceStatus::limit) return a;
  if (options_.stiff_window > 0 && ++calls_since_stiff_check_ >= options_.stiff_window &&
      stiff_now()) {
    switch_to_bdf("stiff");
    return a;
  }
  if (a.status == AdvanceStatus::step && ++steps_since_check_ >= options_.window) {
    const Progress now = progress_of(*system_);
    steps_since_check_ = 0;
    const bool energy_falls = now.energy <= options_.decay * at_check_.energy;
    const bool balance_improves = now.rel_force <= options_.decay * at_check_.rel_force;
    const bool eventful = now.events - at_check_.events > options_.max_events;
    if (!energy_falls && !balance_improves && !eventful) switch_to_bdf("stalled");
    at_check_ = now;
  }
  return a;
}

SolverStats HybridIntegrator::stats() const {
  // The system counts RHS and root evaluations and events for every phase;
  // the integrators' own counters (steps, failures, linear algebra, restarts,
  // wall time) add up over the phases.
  SolverStats s = finished_;
  if (erk_) s += own_counters(erk_->stats());
  if (bdf_) s += own_counters(bdf_->stats());
  if (system_) {
    s.rhs_evals = system_->rhs_evaluations();
    s.root_evals = system_->root_evaluations();
    s.events = system_->event_counts();
  }
  return s;
}

}  // namespace jamode
