// Rattler removal on hand-built contact networks, and z, residuals and
// mobility on small hand-built packings.
#include <catch2/catch.hpp>

#include <algorithm>

#include "support.hpp"
#include "jamode/analysis/measurements.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;

namespace {
using Pairs = std::vector<std::array<int, 2>>;
int count(const std::vector<bool>& v) { return static_cast<int>(std::count(v.begin(), v.end(), true)); }
}  // namespace

TEST_CASE("rattler removal: a chain unravels recursively", "[analysis]") {
  // 0-1-2-3: the ends have one contact; removing them leaves 1-2 with one each.
  const Pairs chain{{0, 1}, {1, 2}, {2, 3}};
  CHECK(count(find_rattlers(4, chain, 2)) == 4);
}

TEST_CASE("rattler removal: a triangle survives the frictional rule only", "[analysis]") {
  const Pairs triangle{{0, 1}, {1, 2}, {0, 2}};
  CHECK(count(find_rattlers(3, triangle, 2)) == 0);
  CHECK(count(find_rattlers(3, triangle, 3)) == 3);
}

TEST_CASE("rattler removal: a pendant on a rigid cluster", "[analysis]") {
  // K4 (each disk has 3 contacts), disk 4 touching 0 and 1, disk 5 touching 4,
  // disk 6 touching nothing.
  const Pairs net{{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}, {4, 0}, {4, 1}, {5, 4}};
  const auto frictional = find_rattlers(7, net, 2);
  CHECK(frictional == std::vector<bool>{false, false, false, false, false, true, true});
  // Frictionless: 5 goes (1 contact), then 4 has 2 < 3 and goes too; K4 stays.
  const auto frictionless = find_rattlers(7, net, 3);
  CHECK(frictionless == std::vector<bool>{false, false, false, false, true, true, true});
}

TEST_CASE("rule selection follows mu unless forced", "[analysis]") {
  CHECK(min_contacts_for(RattlerRule::automatic, 0.1) == 2);
  CHECK(min_contacts_for(RattlerRule::automatic, 0.0) == 3);
  CHECK(min_contacts_for(RattlerRule::frictionless, 0.1) == 3);
  CHECK(min_contacts_for(RattlerRule::frictional, 0.0) == 2);
}

TEST_CASE("z, N', N_c and mobility of a hand-built packing", "[analysis]") {
  // Three small disks in a triangle, each pair overlapping by 0.05, plus a
  // far-away rattler. Frictional rule: the triangle stays, z = 2 * 3 / 3 = 2.
  Packing p;
  p.box = Box{10.0, 0.0};
  p.mu = 0.2;
  const double a = 0.95;
  p.positions = {{4.0, 4.0}, {4.0 + a, 4.0}, {4.0 + 0.5 * a, 4.0 + a * std::sqrt(0.75)},
                 {8.0, 8.0}};
  p.diameters = {1.0, 1.0, 1.0, 1.0};
  p.angles = {0, 0, 0, 0};
  sync_contacts(p);
  REQUIRE(p.contacts.size() == 3);
  p.contacts[0].xi = 0.3 * 0.05 * 3.0 * 0.2;  // 30% mobilised: Kt xi / (mu f_n) = 0.3
  p.contacts[1].xi = -0.2 * 0.05 * 3.0 * 0.2;  // 20%, negative stretch
  p.contacts[2].sliding = true;
  p.contacts[2].xi = 0.2 * (1.0 - a) * 3.0;  // on the cone
  const Measurements m = measure(p);
  CHECK(m.n_nonrattlers == 3);
  CHECK(m.n_contacts == 3);
  CHECK(m.z == Approx(2.0).epsilon(1e-15));
  CHECK(m.rattler[3]);
  CHECK(m.n_sliding == 1);
  CHECK_THAT(m.mobility[0], WithinAbs(0.3, 1e-12));
  CHECK_THAT(m.mobility[1], WithinAbs(0.2, 1e-12));
  CHECK_THAT(m.mobility[2], WithinAbs(1.0, 1e-12));
  CHECK_THAT(m.mean_normal_force, WithinAbs(0.05, 1e-12));
  CHECK(m.max_coulomb_excess < 1e-15);
  // The same triangle under the frictionless rule has no non-rattlers.
  const Measurements f = measure(p, ModelParams{}, RattlerRule::frictionless);
  CHECK(f.n_nonrattlers == 0);
  CHECK(f.z == 0.0);
}
