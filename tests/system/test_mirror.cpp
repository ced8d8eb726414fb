// Mirror symmetry. Under the reflection x -> -x (with the Lees-Edwards strain
// gamma -> -gamma, every angle and every tangential stretch negated) the force
// law maps onto itself: F_x -> -F_x, F_y -> F_y, tau -> -tau, U unchanged,
// Sigma_xy -> -Sigma_xy. Each relaxation backend must then commute with the
// reflection too; that is what makes an isotropic protocol's P(Sigma_hat_xy)
// symmetric about zero (SPEC 8: CJ's Gaussian of zero mean). A backend with a
// handedness (a sign slip between a torque and the slip rate it drives, say)
// would relax a packing and its mirror image to packings that are not mirror
// images of each other.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>

#include "jamode/analysis/measurements.hpp"
#include "jamode/packing/generate.hpp"
#include "jamode/protocols/compression.hpp"
#include "jamode/protocols/protocol.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("the force law commutes with the mirror x -> -x", "[system]") {
  const double gamma = GENERATE(0.0, 0.3, -1.35);
  CAPTURE(gamma);
  const Packing p = test::random_packing(48, 0.86, 31, 0.5, gamma);
  const Packing q = mirror_image(p);
  REQUIRE(p.contacts.size() > 40);
  const ForceEvaluation e = evaluate_forces(p, ModelParams{});
  const ForceEvaluation m = evaluate_forces(q, ModelParams{});
  REQUIRE(m.contacts.size() == e.contacts.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE_THAT(m.forces[i].x, WithinAbs(-e.forces[i].x, 1e-13));
    REQUIRE_THAT(m.forces[i].y, WithinAbs(e.forces[i].y, 1e-13));
    REQUIRE_THAT(m.torques[i], WithinAbs(-e.torques[i], 1e-13));
  }
  for (std::size_t c = 0; c < e.contacts.size(); ++c)
    REQUIRE_THAT(m.contacts[c].slip_rate, WithinAbs(-e.contacts[c].slip_rate, 1e-13));
  const Measurements a = measure(p), b = measure(q);
  CHECK_THAT(b.energy, WithinRel(a.energy, 1e-12));
  CHECK_THAT(b.stress.xy, WithinAbs(-a.stress.xy, 1e-14));
  CHECK_THAT(b.stress.xx, WithinRel(a.stress.xx, 1e-12));
  CHECK_THAT(b.stress.yy, WithinRel(a.stress.yy, 1e-12));
  CHECK_THAT(b.sigma_hat_xy, WithinAbs(-a.sigma_hat_xy, 1e-12));
  CHECK(std::fabs(a.sigma_hat_xy) > 1e-3);  // a test of the sign, not of zero
}

TEST_CASE("every backend relaxes a frictional packing and its mirror image to mirror images",
          "[system][engine]") {
  // The default, its two overdamped halves and the inertial fixed-step and
  // FIRE backends (the ensembles of validate/ use the first and the last).
  const std::string backend = GENERATE("erk-bdf", "arkode-erk", "cvode-bdf", "verlet", "fire");
  const double mu = GENERATE(0.1, 1.0);
  CAPTURE(backend, mu);
  const Packing start = test::random_packing(16, 0.84, 7, mu);
  const Relaxer relax = test::relaxer_for(backend);
  const MinimizeResult r = relax(start);
  const MinimizeResult s = relax(mirror_image(start));
  REQUIRE(r.ok());
  REQUIRE(s.ok());
  const Packing image = mirror_image(r.packing);
  const Measurements a = measure(r.packing), b = measure(s.packing);
  INFO("Sigma_hat_xy " << a.sigma_hat_xy << " and, mirrored, " << b.sigma_hat_xy
                       << "; largest displacement from the mirror image "
                       << test::max_displacement(image, s.packing));
  // The two runs differ by rounding only (-x wraps to L - x), which the
  // relaxation carries to its end; it must not grow to a different packing.
  CHECK(test::max_displacement(image, s.packing) < 1e-6);
  CHECK(s.packing.contacts.size() == r.packing.contacts.size());
  CHECK_THAT(b.sigma_hat_xy, WithinAbs(-a.sigma_hat_xy, 1e-6));
  CHECK_THAT(b.phi, WithinRel(a.phi, 1e-12));
  CHECK(std::fabs(a.sigma_hat_xy) > 1e-3);
}

TEST_CASE("a whole compression by the default from a start and from its mirror image jams to "
          "mirror images",
          "[system][engine][protocols]") {
  // Hundreds of minimizations, each a bisection decision on U/N: the rounding
  // that separates the two runs (-x wraps to L - x) must stay far below every
  // threshold, and the faithful overdamped path keeps it there (measured:
  // 1.5e-10 to 1.2e-8 at the end over the four cases). FIRE's inertial path
  // does not: at mu = 1 on the same two seeds it ends 4e-5 and 6e-4 away from
  // the mirror image, seed 2 on another packing (Sigma_hat_xy 0.162 against a
  // mirrored -0.043), so FIRE is held to the single relaxation above.
  const std::uint64_t seed = GENERATE(1, 2);
  const double mu = GENERATE(0.1, 1.0);
  CAPTURE(seed, mu);
  const CompressionOptions c = test::small_compression(seed, mu);
  const Relaxer relax = test::relaxer_for("erk-bdf");
  const JammingOptions jamming;
  auto jam = [&](const Packing& start) {
    SolverStats stats;
    const double e0 = measure(start, relax.model).energy_per_disk;
    return compress_with_bisection(start, e0, c.dphi, c.dphi, c.phi_max, relax, jamming, stats);
  };
  const Packing start = generate_packing(c.start);
  const BisectionResult<Packing> a = jam(start);
  const BisectionResult<Packing> b = jam(mirror_image(start));
  REQUIRE(a.stop == BisectionStop::jammed);
  REQUIRE(b.stop == BisectionStop::jammed);
  const Measurements ma = measure(a.state), mb = measure(b.state);
  INFO("phi_J " << ma.phi << " and " << mb.phi << "; Sigma_hat_xy " << ma.sigma_hat_xy << " and "
                << mb.sigma_hat_xy << "; largest displacement from the mirror image "
                << test::max_displacement(mirror_image(a.state), b.state));
  CHECK(a.counts.accepted == b.counts.accepted);
  CHECK(a.counts.trials == b.counts.trials);
  CHECK_THAT(mb.phi, WithinRel(ma.phi, 1e-12));
  CHECK(test::max_displacement(mirror_image(a.state), b.state) < 1e-7);
  // At U/N ~ 1e-16 the pressure is small, so Sigma_hat_xy magnifies the
  // difference: 8e-5 at seed 2 for a displacement of 1.4e-9.
  CHECK_THAT(mb.sigma_hat_xy, WithinAbs(-ma.sigma_hat_xy, 1e-3));
  CHECK(mb.z == ma.z);
}
