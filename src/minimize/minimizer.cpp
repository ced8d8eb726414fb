#include "jamode/minimize/minimizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "jamode/analysis/measurements.hpp"
#include "jamode/system/force_field.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

const char* to_string(StopRule rule) { return rule == StopRule::strict ? "strict" : "paper"; }

const char* to_string(MinimizeStatus status) {
  switch (status) {
    case MinimizeStatus::converged:
      return "converged";
    case MinimizeStatus::unjammed:
      return "unjammed";
    case MinimizeStatus::step_cap:
      return "step_cap";
    case MinimizeStatus::time_cap:
      return "time_cap";
    case MinimizeStatus::wall_cap:
      return "wall_cap";
    case MinimizeStatus::solver_error:
      return "solver_error";
  }
  return "unknown";
}

void MinimizerOptions::validate() const {
  std::ostringstream msg;
  if (!(force_tol > 0 && force_tol < 1)) msg << "force_tol must lie in (0, 1) (got " << force_tol << ")";
  else if (!(kinetic_tol > 0)) msg << "kinetic_tol must be > 0 (got " << kinetic_tol << ")";
  else if (!(roundoff_factor >= 0 && std::isfinite(roundoff_factor))) msg << "roundoff_factor must be finite and >= 0 (got " << roundoff_factor << ")";
  else if (!(energy_floor >= 0)) msg << "energy_floor must be >= 0 (got " << energy_floor << ")";
  else if (max_steps < 1) msg << "max_steps must be >= 1 (got " << max_steps << ")";
  else if (!(max_time > 0)) msg << "max_time must be > 0 (got " << max_time << ")";
  else if (!(max_wall_seconds >= 0)) msg << "max_wall_seconds must be >= 0 (got " << max_wall_seconds << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

namespace {

/// K_i of disk i in the inertial model, from the state's own velocities.
double inertial_kinetic(const DiskSystem& system, std::size_t i) {
  const ModelParams& model = system.model();
  const double spin = system.spins()[i];
  return 0.5 * model.mass * norm2(system.velocities()[i]) +
         0.5 * model.moment_of_inertia(system.packing().diameters[i]) * spin * spin;
}

/// A contact force computed from positions of size up to L carries a
/// rounding error of about eps L K / sigma (the separation is a difference
/// of two wrapped coordinates).
double roundoff_force(const Packing& p, const ContactLaw& law) {
  return std::numeric_limits<double>::epsilon() * p.box.L * law.k_normal;
}

/// The strict rule's force tolerance for a mean contact force `mean_fn`.
/// The tolerance never goes below what double precision can resolve: a
/// jammed packing near U_tol = 1e-16 has <f_n> ~ 1e-8, and its residual
/// cannot fall below roundoff_factor * eps L K however well it is relaxed
/// (measured: BDF at N = 16 stalls at 1.2e-15 = 1.2 eps L K; docs/ENGINE.md).
double strict_tolerance(const MinimizerOptions& o, double mean_fn, double roundoff) {
  return std::max(o.force_tol * mean_fn, o.roundoff_factor * roundoff);
}

}  // namespace

Residuals ResidualMonitor::operator()(const DiskSystem& system, const ContactSums* known) {
  const Packing& p = system.packing();
  const ModelParams& model = system.model();
  const ContactLaw law = model.contact_law(p.mu);
  const std::size_t n = p.size();
  const std::size_t nc = p.contacts.size();
  degree_.assign(n, 0);
  Residuals r;
  double energy = 0.0;
  if (known) {
    energy = known->energy;
    r.max_coulomb_excess = known->max_coulomb_excess;
    for (std::size_t c = 0; c < nc; ++c)
      if ((*known->fn)[c] > 0.0) {
        ++degree_[p.contacts[c].i];
        ++degree_[p.contacts[c].j];
      }
  } else {
    force_.assign(n, Vec2{});
    torque_.assign(n, 0.0);
    fn_.resize(nc);
    for_each_contact(
        p.box, p.diameters, p.contacts, law, [&](std::int32_t i) { return p.positions[i]; },
        [&](std::size_t c) { return p.contacts[c].xi; },
        [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry&,
            const PairForce& f) {
          force_[i] += f.force_i;
          force_[j] -= f.force_i;
          torque_[i] += f.torque;
          torque_[j] += f.torque;
          energy += f.energy_normal + f.energy_tangential;
          fn_[c] = f.fn;
          if (f.fn > 0.0) {
            ++degree_[i];
            ++degree_[j];
          }
          r.max_coulomb_excess =
              std::max(r.max_coulomb_excess, -coulomb_margin(law, f.fn, p.contacts[c].xi));
        });
  }
  const std::vector<Vec2>& force = known ? *known->force : force_;
  const std::vector<double>& torque = known ? *known->torque : torque_;
  const std::vector<double>& fn = known ? *known->fn : fn_;
  r.energy_per_disk = energy / static_cast<double>(n);

  // Recursive rattler removal on the load-bearing network (as find_rattlers).
  offset_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) offset_[i + 1] = offset_[i] + degree_[i];
  neighbour_.resize(static_cast<std::size_t>(offset_[n]));
  fill_.assign(offset_.begin(), offset_.end() - 1);
  for (std::size_t c = 0; c < nc; ++c)
    if (fn[c] > 0.0) {
      const int i = p.contacts[c].i, j = p.contacts[c].j;
      neighbour_[fill_[i]++] = j;
      neighbour_[fill_[j]++] = i;
    }
  const int min_contacts = min_contacts_for(RattlerRule::automatic, p.mu);
  rattler_.assign(n, 0);
  queue_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (degree_[i] < min_contacts) {
      rattler_[i] = 1;
      queue_.push_back(static_cast<int>(i));
    }
  while (!queue_.empty()) {
    const int i = queue_.back();
    queue_.pop_back();
    for (int k = offset_[i]; k < offset_[i + 1]; ++k) {
      const int j = neighbour_[k];
      if (!rattler_[j] && --degree_[j] < min_contacts) {
        rattler_[j] = 1;
        queue_.push_back(j);
      }
    }
  }
  bool any_nonrattler = false;
  for (std::size_t i = 0; i < n; ++i) any_nonrattler = any_nonrattler || !rattler_[i];
  double fn_sum = 0.0;
  int bearing = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    const Contact& k = p.contacts[c];
    if (fn[c] > 0.0 && !rattler_[k.i] && !rattler_[k.j]) {
      fn_sum += fn[c];
      ++bearing;
    }
  }
  r.mean_normal_force = bearing > 0 ? fn_sum / bearing : 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double kinetic;
    if (system.inertial()) {
      kinetic = inertial_kinetic(system, i);
    } else {
      const double omega = torque[i] / model.rotational_drag(p.diameters[i]);
      kinetic = 0.5 * model.mass * norm2((1.0 / model.drag) * force[i]) +
                0.5 * model.moment_of_inertia(p.diameters[i]) * omega * omega;
    }
    r.max_kinetic = std::max(r.max_kinetic, kinetic);
    if (any_nonrattler && rattler_[i]) continue;
    r.max_force = std::max(r.max_force, norm(force[i]));
    r.max_torque = std::max(r.max_torque, std::fabs(torque[i]));
  }
  if (r.mean_normal_force > 0.0) {
    r.rel_force = r.max_force / r.mean_normal_force;
    r.rel_torque = r.max_torque / r.mean_normal_force;
  }
  r.roundoff_force = roundoff_force(p, law);
  return r;
}

Residuals residuals_of(const DiskSystem& system) { return ResidualMonitor{}(system); }

namespace {

bool rule_holds(const Residuals& r, const MinimizerOptions& o, bool inertial) {
  if (o.rule == StopRule::paper) return r.max_kinetic < o.kinetic_tol;
  // Without a load-bearing backbone (every disk a rattler) the relative
  // residuals are 0/0, reported as 0, and the rule would hold vacuously while
  // the disks still move: frictionless random starts were returned as
  // "converged" at U/N ~ 0.05 after t ~ 0.5 (tests/integrate/test_engine_relax.cpp).
  // Keep relaxing until a backbone forms or U/N falls below energy_floor.
  if (!(r.mean_normal_force > 0.0)) return false;
  // Strict: balanced to force_tol relative to the mean contact force; in the
  // inertial model the disks must also have come to rest on that scale.
  // The tolerance is floored (strict_tolerance).
  const double tol = strict_tolerance(o, r.mean_normal_force, r.roundoff_force);
  const bool balanced = r.max_force < tol && r.max_torque < tol;
  if (!inertial) return balanced;
  // The rest scale is the same floored tolerance (a force over b_n = 1): the
  // residual forces of rounding size keep accelerating the disks, so speeds
  // below tol cannot be held. Unfloored, a certification near U_tol asked for
  // K_max < 5e-33 and FIRE ran into its step cap at N = 128 with the forces
  // already balanced (docs/ENGINE.md, "The strict rule in the inertial model").
  return balanced && r.max_kinetic < 0.5 * tol * tol;
}

/// True when the state the integrator published, whose contact sums it
/// formed (`known`), can stop the minimization by neither rule nor the
/// energy floor: a test of necessary conditions, in O(N + N_c) and without
/// the rattler analysis, that never rejects a state ResidualMonitor would
/// stop on. Only the inertial model has a kinetic condition to test (K_max
/// from the state's velocities, formed exactly as the monitor forms it);
/// the strict rule's tolerance is bounded above by taking the largest f_n
/// for the mean over the load-bearing non-rattler contacts. FIRE's
/// iterations are mostly far from rest, and the full residuals then cost
/// as much as the step's own force pass.
bool cannot_stop(const DiskSystem& system, const ContactSums& known,
                 const MinimizerOptions& o) {
  if (!system.inertial()) return false;
  const Packing& p = system.packing();
  const std::size_t n = p.size();
  if (known.energy / static_cast<double>(n) < o.energy_floor) return false;
  double max_kinetic = 0.0;
  for (std::size_t i = 0; i < n; ++i) max_kinetic = std::max(max_kinetic, inertial_kinetic(system, i));
  if (o.rule == StopRule::paper) return !(max_kinetic < o.kinetic_tol);
  double max_fn = 0.0;
  for (double f : *known.fn) max_fn = std::max(max_fn, f);
  // (1 + 1e-9): the mean's rounding cannot lift it above the largest term by more.
  const double tol = strict_tolerance(o, max_fn * (1.0 + 1e-9),
                                      roundoff_force(p, system.model().contact_law(p.mu)));
  return !(max_kinetic < 0.5 * tol * tol * (1.0 + 1e-9));
}

/// Puts every sliding contact exactly on its cone, xi = s mu f_n / Kt. The
/// dynamics keeps a sliding xi on the cone only through its ODE, and the cone
/// is a nonlinear function of the positions, so the state drifts off it by
/// the integration error (relative 1e-6 seen on contacts with f_n ~ 1e-8,
/// outside the cone as often as inside). The correction is of the order of
/// atol and restores what SPEC 5 and 7 require of a result: Coulomb on every
/// contact, sliding contacts exactly on the cone.
void project_sliding_onto_cones(DiskSystem& system) {
  Packing& p = system.mutable_packing();
  const ContactLaw& law = system.law();
  for (Contact& k : p.contacts) {
    if (!k.sliding) continue;
    const PairGeometry g = pair_geometry(p.box.separation(p.positions[k.i], p.positions[k.j]),
                                         p.mean_diameter(k.i, k.j));
    const double fn = std::max(pair_force(law, g, 0.0).fn, 0.0);
    k.xi = (k.xi >= 0.0 ? 1.0 : -1.0) * law.mu * fn / law.k_tangential;
  }
}

}  // namespace

MinimizeResult minimize(const Packing& packing, const ModelParams& model,
                        const DiskSystemOptions& system_options,
                        const IntegratorFactory& make_integrator,
                        const MinimizerOptions& options) {
  options.validate();
  const auto wall_start = std::chrono::steady_clock::now();
  MinimizeResult result;
  result.rule = options.rule;
  DiskSystem system(packing, model, system_options);
  std::unique_ptr<Integrator> integrator = make_integrator();
  ResidualMonitor monitor;
  auto finish = [&](MinimizeStatus status, std::string reason) {
    project_sliding_onto_cones(system);
    result.status = status;
    result.reason = std::move(reason);
    result.packing = system.packing();
    result.residuals = residuals_of(system);
    result.stats = integrator->stats();
    result.t_end = integrator->time();
    return result;
  };
  try {
    integrator->initialize(system, 0.0);
    for (std::int64_t step = 0;; ++step) {
      // The fixed-step backends formed the forces at this state in their step,
      // and most of their states are ruled out without the full residuals.
      const ContactSums* sums = integrator->published_sums();
      if (!(sums && step < options.max_steps && cannot_stop(system, *sums, options))) {
        const Residuals r = monitor(system, sums);
        if (r.energy_per_disk < options.energy_floor)
          return finish(MinimizeStatus::unjammed, "U/N below energy_floor");
        // A disk system released at rest has K = 0: the inertial model is judged
        // only once it has moved.
        if ((step > 0 || !system.inertial()) && rule_holds(r, options, system.inertial()))
          return finish(MinimizeStatus::converged,
                        std::string(to_string(options.rule)) + " rule");
        if (step >= options.max_steps) {
          std::ostringstream why;
          why << "step cap of " << options.max_steps << " reached at t = " << integrator->time()
              << " with rel. force residual " << r.rel_force << ", U/N " << r.energy_per_disk;
          return finish(MinimizeStatus::step_cap, why.str());
        }
      }
      if (options.max_wall_seconds > 0) {
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                                          wall_start)
                                .count();
        if (wall > options.max_wall_seconds) {
          std::ostringstream why;
          why << "wall-time cap of " << options.max_wall_seconds << " s reached at t = "
              << integrator->time();
          return finish(MinimizeStatus::wall_cap, why.str());
        }
      }
      const AdvanceResult a = integrator->advance(options.max_time);
      if (a.status == AdvanceStatus::limit) {
        std::ostringstream why;
        why << "integration-time cap " << options.max_time << " reached";
        return finish(MinimizeStatus::time_cap, why.str());
      }
    }
  } catch (const IntegrationError& e) {
    return finish(MinimizeStatus::solver_error, e.what());
  }
}

}  // namespace jamode
