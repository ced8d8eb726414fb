// The minimizer's allocation-free residual monitor agrees with measure(),
// the reference definition of every residual (SPEC sections 5 and 7).
#include <catch2/catch.hpp>

#include "jamode/analysis/measurements.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/packing/generate.hpp"

#include <limits>
#include <string>
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::WithinRel;

TEST_CASE("residual monitor equals measure() on random packings", "[minimize]") {
  const double mu = GENERATE(0.0, 0.1, 0.5);
  const double phi = GENERATE(0.80, 0.86);
  const Packing p = test::random_packing(64, phi, 41, mu, 0.3);
  DiskSystem system(p, ModelParams{}, DiskSystemOptions{});
  const Measurements m = measure(system.packing());
  ResidualMonitor monitor;
  for (int repeat = 0; repeat < 2; ++repeat) {  // buffers reused on the second call
    const Residuals r = monitor(system);
    // Same sums in the same order up to the accumulation pattern: 1e-12 relative.
    CHECK_THAT(r.max_force, WithinRel(m.max_force_residual, 1e-12));
    CHECK_THAT(r.max_torque, WithinRel(m.max_torque_residual, 1e-12));
    CHECK_THAT(r.mean_normal_force, WithinRel(m.mean_normal_force, 1e-12));
    CHECK_THAT(r.rel_force, WithinRel(m.rel_force_residual, 1e-12));
    CHECK_THAT(r.energy_per_disk, WithinRel(m.energy_per_disk, 1e-12));
    CHECK_THAT(r.max_kinetic, WithinRel(m.max_kinetic, 1e-12));
    CHECK(r.max_coulomb_excess == Approx(m.max_coulomb_excess).margin(1e-15));
  }
}

namespace {

/// The scene of the two floor tests below: a frictionless random packing at
/// phi = 0.86, N = 32, relaxed by `backend_name` under `o`.
MinimizeResult relax_floor_scene(const std::string& backend_name, const MinimizerOptions& o) {
  GenerateOptions g;
  g.n_disks = 32;
  g.phi = 0.86;
  g.mu = 0.0;
  g.seed = 3;
  g.placement = Placement::random;
  BackendOptions backend;
  backend.name = backend_name;
  return minimize(generate_packing(g), ModelParams{}, system_options_for(backend),
                  make_integrator_factory(backend), o);
}

}  // namespace

TEST_CASE("the strict rule's tolerance is floored at the rounding error of a contact force",
          "[minimize]") {
  // A frictionless random packing at phi = 0.86 relaxes to <f_n> ~ 1e-2, where
  // a relative tolerance of 1e-15 asks for |F| ~ 1e-17, below the rounding
  // error eps L K ~ 3e-15 of a single contact force. With the floor the
  // minimization converges and its residual is below the floor; without it
  // (roundoff_factor 0) the same run cannot converge and hits its step cap.
  MinimizerOptions o;
  o.force_tol = 1e-15;
  const MinimizeResult m = relax_floor_scene("cvode-bdf", o);
  INFO(to_string(m.status) << ": " << m.reason);
  REQUIRE(m.status == MinimizeStatus::converged);
  const double floor = o.roundoff_factor * m.residuals.roundoff_force;
  CHECK(m.residuals.roundoff_force ==
        std::numeric_limits<double>::epsilon() * m.packing.box.L * ModelParams{}.contact_law(0.0).k_normal);
  CHECK(m.residuals.max_force < floor);
  CHECK(m.residuals.max_force > o.force_tol * m.residuals.mean_normal_force);

  MinimizerOptions no_floor = o;
  no_floor.roundoff_factor = 0.0;
  no_floor.max_steps = 2000;
  const MinimizeResult n = relax_floor_scene("cvode-bdf", no_floor);
  CHECK(n.status == MinimizeStatus::step_cap);
}

TEST_CASE("the inertial model's rest scale is floored as the force tolerance is",
          "[minimize]") {
  // The scene of the test above relaxed by FIRE (the inertial model) under
  // force_tol 1e-15. Once the forces are balanced to the rounding floor, the
  // residual forces of that size keep the disks moving at speeds of about
  // floor / b_n, so the strict rule's rest condition must use the floored
  // tolerance too. With a rest scale of force_tol <f_n> (K_max < 0.5 (1e-15
  // <f_n>)^2) the run cannot converge and hits its step cap: that was FIRE's
  // certification failure at N = 128 (docs/ENGINE.md).
  MinimizerOptions o;
  o.force_tol = 1e-15;
  o.max_steps = 200000;
  const MinimizeResult m = relax_floor_scene("fire", o);
  INFO(to_string(m.status) << ": " << m.reason);
  REQUIRE(m.status == MinimizeStatus::converged);
  const double floor = o.roundoff_factor * m.residuals.roundoff_force;
  CHECK(m.residuals.max_force < floor);
  CHECK(m.residuals.max_torque < floor);
  CHECK(m.residuals.max_kinetic < 0.5 * floor * floor);
  CHECK(m.residuals.max_force > o.force_tol * m.residuals.mean_normal_force);
}
