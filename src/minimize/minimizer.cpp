#include "jamode/minimize/minimizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "jamode/analysis/measurements.hpp"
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
  else if (!(energy_floor >= 0)) msg << "energy_floor must be >= 0 (got " << energy_floor << ")";
  else if (max_steps < 1) msg << "max_steps must be >= 1 (got " << max_steps << ")";
  else if (!(max_time > 0)) msg << "max_time must be > 0 (got " << max_time << ")";
  else if (!(max_wall_seconds >= 0)) msg << "max_wall_seconds must be >= 0 (got " << max_wall_seconds << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

Residuals residuals_of(const DiskSystem& system) {
  const Packing& p = system.packing();
  const ModelParams& model = system.model();
  const Measurements m = measure(p, model);
  Residuals r;
  r.max_force = m.max_force_residual;
  r.max_torque = m.max_torque_residual;
  r.mean_normal_force = m.mean_normal_force;
  r.rel_force = m.rel_force_residual;
  r.rel_torque = m.rel_torque_residual;
  r.energy_per_disk = m.energy_per_disk;
  r.max_coulomb_excess = m.max_coulomb_excess;
  if (system.inertial()) {
    double k = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
      k = std::max(k, 0.5 * model.mass * norm2(system.velocities()[i]) +
                          0.5 * model.moment_of_inertia(p.diameters[i]) * system.spins()[i] *
                              system.spins()[i]);
    r.max_kinetic = k;
  } else {
    r.max_kinetic = m.max_kinetic;
  }
  return r;
}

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
  const bool balanced = r.rel_force < o.force_tol && r.rel_torque < o.force_tol;
  if (!inertial) return balanced;
  const double v_scale = o.force_tol * r.mean_normal_force;
  return balanced && r.max_kinetic < 0.5 * v_scale * v_scale;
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
      const Residuals r = residuals_of(system);
      if (r.energy_per_disk < options.energy_floor)
        return finish(MinimizeStatus::unjammed, "U/N below energy_floor");
      // A disk system released at rest has K = 0: the inertial model is judged
      // only once it has moved.
      if ((step > 0 || !system.inertial()) && rule_holds(r, options, system.inertial()))
        return finish(MinimizeStatus::converged, std::string(to_string(options.rule)) + " rule");
      if (step >= options.max_steps) {
        std::ostringstream why;
        why << "step cap of " << options.max_steps << " reached at t = " << integrator->time()
            << " with rel. force residual " << r.rel_force << ", U/N " << r.energy_per_disk;
        return finish(MinimizeStatus::step_cap, why.str());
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
