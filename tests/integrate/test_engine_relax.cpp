// Invariants of overdamped relaxation on random packings, over every backend:
//   4. the potential energy U never increases along a trajectory, and every
//      contact stays inside the Coulomb cone at every step;
//   5. minimize() returns mechanically stable packings: force and torque
//      balance to force_tol (recomputed with jamode::measure), Coulomb on
//      every contact, sliding contacts on the cone.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "jamode/analysis/measurements.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"
#include "test_engine_support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// sum_i |F_i| + 2 sum_i |tau_i| + Kt sum_c |xi_c|: bounds |dU| for a state
/// error of at most atol per length component and 2 atol per angle (the
/// tolerances ArkodeIntegrator sets), since dU = -F.dr - tau dtheta + Kt xi dxi.
double energy_sensitivity(const ForceEvaluation& e, const Packing& p, const ModelParams& m) {
  double s = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) s += norm(e.forces[i]) + 2.0 * std::fabs(e.torques[i]);
  for (const auto& c : p.contacts) s += m.k_tangential * std::fabs(c.xi);
  return s;
}

}  // namespace

TEST_CASE("U never increases along an overdamped trajectory, and Coulomb holds throughout",
          "[engine]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  if (!test::backend_traits(backend).overdamped) return;
  const std::uint64_t seed = GENERATE(3, 4);
  CAPTURE(backend, seed);
  const ModelParams model;
  const Packing start = test::random_packing(32, 0.86, seed, 0.5);
  DiskSystem system(start, model, DiskSystemOptions{});
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);

  const ContactLaw law = model.contact_law(start.mu);
  ForceEvaluation e = evaluate_forces(system.packing(), model);
  double u_prev = e.energy();
  double sens_prev = energy_sensitivity(e, system.packing(), model);
  const double u0 = u_prev;
  double worst_rise = 0.0;    // largest U_{k+1} - U_k, relative to its allowance
  double worst_excess = 0.0;  // largest Kt|xi| - mu f_n, relative to its allowance
  long steps = 0, events = 0;
  const double t_end = 200.0;
  test::run_until(*integrator, t_end, [&](const AdvanceResult& a) {
    ++steps;
    if (a.status == AdvanceStatus::event) ++events;
    const Packing& p = system.packing();
    e = evaluate_forces(p, model);
    const double u = e.energy();
    // The exact flow has dU/dt <= 0 (SPEC 3; sliding adds -Kt|xi| times the
    // outward slip rate, also <= 0), and the event maps leave U unchanged
    // (creation at zero overlap with xi = 0, breakage at zero overlap,
    // stick -> slip on the cone) or lower it (re-sticking a relative
    // cone_margin and stretch_margin inside). The numerical state differs from the exact one by
    // ~atol per component, which changes U by at most
    // atol * energy_sensitivity; allow 10 x that (either end of the step),
    // plus 1e-12 U for roundoff in summing U.
    const double sens = energy_sensitivity(e, p, model);
    const double allowance = 1e-12 * u_prev + 10 * tol.atol * std::max(sens, sens_prev);
    worst_rise = std::max(worst_rise, (u - u_prev) / allowance);
    REQUIRE(u <= u_prev + allowance);
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      const double fn = e.contacts[c].force.fn;
      const double kt_xi = law.k_tangential * std::fabs(p.contacts[c].xi);
      // A sliding contact follows the cone through the ODE; the cone is a
      // nonlinear function of the positions, so the RK step keeps it only to
      // its local error: ~atol in r (times mu K / sigma) and in xi (times Kt).
      const double drift = 10 * tol.atol * (law.mu * law.k_normal + law.k_tangential);
      const double bound = law.mu * fn * (1 + 1e-9) + drift;
      worst_excess = std::max(worst_excess, (kt_xi - law.mu * fn) / (bound - law.mu * fn));
      REQUIRE(kt_xi <= bound);
    }
    u_prev = u;
    sens_prev = sens;
  });
  const EventCounts& n = system.event_counts();
  INFO("U: " << u0 << " -> " << u_prev << " in " << steps << " steps, " << events
             << " events (creation " << n.creation << ", breakage " << n.breakage
             << ", stick->slip " << n.stick_to_slip << ", slip->stick " << n.slip_to_stick
             << ", neighbours " << n.neighbour_rebuilds << "); worst rise / allowance "
             << worst_rise << ", worst Coulomb excess / allowance " << worst_excess);
  CHECK(u_prev < 0.1 * u0);
  // The scene must exercise every kind of mode change.
  CHECK(n.creation > 0);
  CHECK(n.breakage > 0);
  CHECK(n.stick_to_slip > 0);
  CHECK(n.slip_to_stick > 0);
  CHECK(n.chatter_holds == 0);
}

TEST_CASE("every relaxed packing is mechanically stable", "[engine][minimize]") {
  const std::string backend = GENERATE(from_range(test::relaxation_backends()));
  const int n_disks = GENERATE(32, 64);
  const double phi = GENERATE(0.86, 0.84);
  const double mu = GENERATE(0.0, 0.1, 0.5);
  CAPTURE(backend, n_disks, phi, mu);
  const ModelParams model;
  const Packing start = test::random_packing(n_disks, phi, 100 + n_disks, mu);
  DiskSystemOptions system_options;
  if (!test::backend_traits(backend).overdamped) system_options.dynamics = Dynamics::inertial;
  MinimizerOptions options;  // strict rule, force_tol = 1e-6
  const MinimizeResult result = minimize(
      start, model, system_options, [&] { return test::make_backend(backend); }, options);
  INFO("status " << to_string(result.status) << " (" << result.reason << "), t_end " << result.t_end
                 << ", " << result.stats.steps << " steps, " << result.stats.events.total()
                 << " events");
  REQUIRE(result.status == MinimizeStatus::converged);

  // Recomputed from the returned packing, not taken from the minimizer.
  const Measurements m = measure(result.packing, model);
  CHECK(m.mean_normal_force > 0.0);
  CHECK(m.rel_force_residual < options.force_tol);
  CHECK(m.rel_torque_residual < options.force_tol);
  // Once more by hand over every non-rattler.
  const ForceEvaluation e = evaluate_forces(result.packing, model);
  for (std::size_t i = 0; i < result.packing.size(); ++i) {
    if (m.rattler[i]) continue;
    REQUIRE(norm(e.forces[i]) < options.force_tol * m.mean_normal_force);
    REQUIRE(std::fabs(e.torques[i]) < options.force_tol * m.mean_normal_force);
  }
  // Coulomb on every contact; sliding contacts on the cone. 1e-9 relative:
  // the minimizer puts sliding contacts onto the cone at the end (roundoff
  // ~1e-16 relative), and sticking ones are inside by root location.
  const ContactLaw law = model.contact_law(mu);
  int sliding = 0;
  for (std::size_t c = 0; c < result.packing.contacts.size(); ++c) {
    const Contact& k = result.packing.contacts[c];
    const double fn = e.contacts[c].force.fn;
    const double kt_xi = law.k_tangential * std::fabs(k.xi);
    CHECK(kt_xi <= law.mu * fn * (1 + 1e-9));
    if (k.sliding) {
      ++sliding;
      CHECK_THAT(kt_xi, WithinRel(law.mu * fn, 1e-9));
    }
  }
  INFO(result.stats.steps << " steps, U/N " << m.energy_per_disk << ", rel force "
                          << m.rel_force_residual << ", rel torque " << m.rel_torque_residual
                          << ", " << sliding << " sliding");
  if (mu == 0.0) CHECK(sliding == 0);
}

TEST_CASE("solver statistics are cumulative over event restarts", "[engine]") {
  const std::string backend = GENERATE(from_range(test::relaxation_backends()));
  CAPTURE(backend);
  DiskSystemOptions system_options;
  if (!test::backend_traits(backend).overdamped) system_options.dynamics = Dynamics::inertial;
  DiskSystem system(test::random_packing(32, 0.86, 3, 0.5), ModelParams{}, system_options);
  auto integrator = test::make_backend(backend);
  integrator->initialize(system, 0.0);
  const SolverStats s0 = integrator->stats();
  CHECK(s0.steps == 0);
  CHECK(s0.events.total() == 0);

  SolverStats prev = s0;
  long calls = 0, event_returns = 0;
  bool monotone = true;
  test::run_until(*integrator, 20.0, [&](const AdvanceResult& a) {
    ++calls;
    if (a.status == AdvanceStatus::event) ++event_returns;
    const SolverStats s = integrator->stats();
    monotone = monotone && s.steps >= prev.steps && s.failed_steps >= prev.failed_steps &&
               s.rhs_evals >= prev.rhs_evals && s.root_evals >= prev.root_evals &&
               s.restarts >= prev.restarts && s.resizes >= prev.resizes &&
               s.events.creation >= prev.events.creation &&
               s.events.breakage >= prev.events.breakage &&
               s.events.stick_to_slip >= prev.events.stick_to_slip &&
               s.events.slip_to_stick >= prev.events.slip_to_stick &&
               s.events.neighbour_rebuilds >= prev.events.neighbour_rebuilds;
    // Every event stop restarts the backend exactly once.
    if (a.status == AdvanceStatus::event)
      monotone = monotone && s.restarts + s.resizes == prev.restarts + prev.resizes + 1;
    prev = s;
  });
  const SolverStats s = integrator->stats();
  INFO(calls << " calls, " << event_returns << " event stops; steps " << s.steps << ", failed "
             << s.failed_steps << ", rhs " << s.rhs_evals << ", roots " << s.root_evals
             << ", restarts " << s.restarts << ", resizes " << s.resizes);
  CHECK(monotone);
  CHECK(event_returns > 50);
  // Several roots may be handled at one stop, so kinds add up to at least the stops.
  CHECK(s.events.total() >= event_returns);
  const EventCounts& n = system.event_counts();
  CHECK(s.events.creation == n.creation);
  CHECK(s.events.breakage == n.breakage);
  CHECK(s.events.stick_to_slip == n.stick_to_slip);
  CHECK(s.events.slip_to_stick == n.slip_to_stick);
  CHECK(s.events.neighbour_rebuilds == n.neighbour_rebuilds);
  CHECK(s.restarts + s.resizes == event_returns);
  // Contacts come and go, so some restarts must have resized the state.
  CHECK(s.resizes > 0);
  CHECK(s.rhs_evals == system.rhs_evaluations());
  CHECK(s.root_evals == system.root_evaluations());
  if (backend == "arkode-erk") {
    // One internal step per advance() in ARK_ONE_STEP mode, counted across
    // every Reset and Resize.
    CHECK(s.steps == calls);
    // Dormand-Prince has 7 stages, the first reusable (FSAL): at least 6 new
    // right-hand sides per attempted step.
    CHECK(s.rhs_evals >= 6 * (s.steps + s.failed_steps));
    // Roots are evaluated at least once per step.
    CHECK(s.root_evals >= s.steps);
  }
}

TEST_CASE("after every event each sliding contact slips outward - no inconsistent slide",
          "[engine]") {
  // An event can move forces and velocities discontinuously (a re-stuck
  // stretch steps inside its cone by the stretch margin; contacts appear and
  // go). A sliding contact whose outward slip rate is then not positive would
  // never see its slip-to-stick root cross zero and would slide inward for
  // good (DiskSystem::settle_sliding_modes). Checked on the state the
  // integrator restarts from, after every event. (On these scenes the check
  // also passed without settle_sliding_modes; the case that showed the
  // problem is protocol B's, tests/protocols/test_protocols.cpp.)
  const std::string backend = GENERATE(from_range(test::relaxation_backends()));
  const std::uint64_t seed = GENERATE(8, 9);
  CAPTURE(backend, seed);
  const ModelParams model;
  const Packing start = test::random_packing(32, 0.86, seed, 0.3);
  DiskSystem system(start, model, DiskSystemOptions{});
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);
  const ContactLaw law = model.contact_law(start.mu);
  long checked = 0, worst = 0;
  test::run_until(*integrator, 100.0, [&](const AdvanceResult& a) {
    if (a.status != AdvanceStatus::event) return;
    const Packing& p = system.packing();
    const ForceEvaluation e = evaluate_forces(p, model);
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      const Contact& k = p.contacts[c];
      if (!k.sliding) continue;
      auto v = [&](std::int32_t i) { return (1.0 / model.drag) * e.forces[i]; };
      auto w = [&](std::int32_t i) {
        return e.torques[i] / model.rotational_drag(p.diameters[i]);
      };
      const PairGeometry& g = e.contacts[c].geometry;
      const double s = k.xi >= 0.0 ? 1.0 : -1.0;
      const double outward = s * tangential_slip_rate(g, v(k.i), v(k.j), w(k.i), w(k.j)) -
                             (law.mu / law.k_tangential) * normal_force_rate(law, g, v(k.i), v(k.j));
      ++checked;
      if (!(outward > 0.0)) ++worst;
    }
  });
  INFO(checked << " sliding contacts checked after events, " << worst << " not slipping outward");
  CHECK(checked > 0);
  CHECK(worst == 0);
}
