// The minimizer's allocation-free residual monitor agrees with measure(),
// the reference definition of every residual (SPEC sections 5 and 7).
#include <catch2/catch.hpp>

#include "jamode/analysis/measurements.hpp"
#include "jamode/minimize/minimizer.hpp"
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
