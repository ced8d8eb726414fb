// Packing comparison: identical packings, a rigid image shift, a perturbation.
#include <catch2/catch.hpp>

#include <cmath>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"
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

TEST_CASE("a contact below the resolution is not compared - one above it is",
          "[analysis]") {
  // b lacks a's weakest load-bearing contact. At a resolution just above that
  // contact's share of <f_n> both networks leave it out and agree; just below
  // it, a keeps it and they differ.
  const Packing a = test::random_packing(32, 0.86, 34, 0.3);
  const ForceEvaluation e = evaluate_forces(a, ModelParams{});
  const Measurements m = measure(a);
  std::size_t weakest = a.contacts.size();
  for (std::size_t c = 0; c < a.contacts.size(); ++c) {
    const Contact& k = a.contacts[c];
    if (e.contacts[c].force.fn <= 0.0 || m.rattler[k.i] || m.rattler[k.j]) continue;
    if (weakest == a.contacts.size() || e.contacts[c].force.fn < e.contacts[weakest].force.fn)
      weakest = c;
  }
  REQUIRE(weakest < a.contacts.size());
  const double share = e.contacts[weakest].force.fn / m.mean_normal_force;
  REQUIRE(share < 0.5);
  Packing b = a;
  b.contacts.erase(b.contacts.begin() + static_cast<std::ptrdiff_t>(weakest));
  CHECK_FALSE(compare_packings(a, b).same_network);
  CHECK_FALSE(compare_packings(a, b, ModelParams{}, 0.99 * share).same_network);
  CHECK(compare_packings(a, b, ModelParams{}, 1.01 * share).same_network);
  CHECK_THROWS_AS(compare_packings(a, b, ModelParams{}, -1e-3), ConfigError);
  CHECK_THROWS_AS(compare_packings(a, b, ModelParams{}, 1.0), ConfigError);
}

TEST_CASE("resolved_contacts drops contacts of rounding-size force and measure then finds their disk a rattler",
          "[analysis][compare]") {
  // A 4 x 4 square lattice of unit disks, every contact overlapping by delta,
  // except disk 5, shrunk so that its four contacts overlap by 1e-6 delta.
  const Packing p = test::lattice_with_weak_disk();
  REQUIRE(p.contacts.size() == 32);
  const Measurements all = measure(p);
  CHECK(all.n_nonrattlers == 16);
  CHECK(all.z == Approx(4.0).epsilon(1e-15));

  // At 1e-4 <f_n> disk 5's contacts (about 1e-6 <f_n>) go; it is a rattler.
  const Packing q = resolved_contacts(p, ModelParams{}, 1e-4);
  CHECK(q.contacts.size() == 28);
  for (const Contact& c : q.contacts) CHECK((c.i != 5 && c.j != 5));
  const Measurements m = measure(q);
  CHECK(m.n_nonrattlers == 15);
  CHECK(m.rattler[5]);
  CHECK(m.z == Approx(2.0 * 28 / 15).epsilon(1e-15));
  // Resolution 0 is the packing itself; just below 1 the 28 full contacts
  // (f_n = 8/7 <f_n>) stay.
  CHECK(resolved_contacts(p, ModelParams{}, 0.0).contacts.size() == 32);
  CHECK(resolved_contacts(p, ModelParams{}, 0.99).contacts.size() == 28);
  CHECK_THROWS_AS(resolved_contacts(p, ModelParams{}, 1.0), ConfigError);
  CHECK_THROWS_AS(resolved_contacts(p, ModelParams{}, -1e-9), ConfigError);
}
