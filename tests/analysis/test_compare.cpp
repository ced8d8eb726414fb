// Packing comparison: identical packings, a rigid image shift, a perturbation.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("identical packings: same network, zero differences", "[analysis]") {
  const Packing p = test::random_packing(48, 0.86, 31, 0.3);
  const PackingComparison c = compare_packings(p, p);
  CHECK(c.same_network);
  CHECK(c.network_a > 0);
  CHECK(c.common == c.network_a);
  CHECK(c.delta_r == 0.0);
  CHECK(c.delta_sigma_hat_xy == 0.0);
}

TEST_CASE("a uniform displacement eps gives Delta r = eps", "[analysis]") {
  const Packing a = test::random_packing(48, 0.86, 32, 0.3, 0.2);
  Packing b = a;
  const Vec2 eps{3e-7, -4e-7};  // |eps| = 5e-7
  for (auto& r : b.positions) r = b.box.wrap(r + eps);
  const PackingComparison c = compare_packings(a, b);
  CHECK(c.same_network);
  CHECK_THAT(c.delta_r, WithinRel(5e-7, 1e-6));
  // Stress is translation invariant: only roundoff remains.
  CHECK_THAT(c.delta_sigma_hat_xy, WithinAbs(0.0, 1e-12));
}

TEST_CASE("moving one disk away changes the network", "[analysis]") {
  Packing a = test::random_packing(32, 0.86, 33, 0.3);
  Packing b = a;
  // Push a load-bearing disk far from everything it touched.
  const Measurements m = measure(a);
  int i = 0;
  while (m.rattler[i]) ++i;
  b.positions[i] = b.box.wrap(b.positions[i] + Vec2{0.5 * b.box.L, 0.5 * b.box.L});
  sync_contacts(b);
  const PackingComparison c = compare_packings(a, b);
  CHECK_FALSE(c.same_network);
  CHECK(c.delta_r > 0.0);
  CHECK(c.delta_sigma_hat_xy > 0.0);
}
