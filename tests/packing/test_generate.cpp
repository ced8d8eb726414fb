// Bidisperse generation: composition, packing fraction, reproducibility,
// non-overlap for random sequential addition, contact sync, validation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>

#include "jamode/core/error.hpp"
#include "jamode/packing/generate.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinRel;

TEST_CASE("generated packings have N/2 small and N/2 large disks at the requested phi",
          "[packing]") {
  const auto placement = GENERATE(Placement::random, Placement::rsa);
  GenerateOptions o;
  o.n_disks = 64;
  o.phi = placement == Placement::rsa ? 0.3 : 0.86;
  o.seed = 3;
  o.placement = placement;
  const Packing p = generate_packing(o);
  REQUIRE(p.size() == 64);
  CHECK(std::count(p.diameters.begin(), p.diameters.end(), 1.0) == 32);
  CHECK(std::count(p.diameters.begin(), p.diameters.end(), 1.4) == 32);
  CHECK_THAT(packing_fraction(p), WithinRel(o.phi, 1e-14));
  for (const auto& r : p.positions) {
    REQUIRE(r.x >= 0.0);
    REQUIRE(r.x < p.box.L);
    REQUIRE(r.y >= 0.0);
    REQUIRE(r.y < p.box.L);
  }
  CHECK_NOTHROW(validate_packing(p));
}

TEST_CASE("random sequential addition places no overlapping pair", "[packing]") {
  GenerateOptions o;
  o.n_disks = 200;
  o.phi = 0.3;
  o.seed = 17;
  o.placement = Placement::rsa;
  const Packing p = generate_packing(o);
  CHECK(p.contacts.empty());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      REQUIRE(norm(p.box.separation(p.positions[i], p.positions[j])) >=
              p.mean_diameter(static_cast<int>(i), static_cast<int>(j)));
}

TEST_CASE("random placement at phi = 0.86 overlaps, and contacts match the overlaps",
          "[packing]") {
  GenerateOptions o;
  o.n_disks = 128;
  o.phi = 0.86;
  o.seed = 1;
  o.placement = Placement::random;
  const Packing p = generate_packing(o);
  std::size_t overlapping = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (norm(p.box.separation(p.positions[i], p.positions[j])) <
          p.mean_diameter(static_cast<int>(i), static_cast<int>(j)))
        ++overlapping;
  CHECK(overlapping > 100);
  CHECK(p.contacts.size() == overlapping);
  for (const auto& c : p.contacts) {
    CHECK(c.xi == 0.0);
    CHECK_FALSE(c.sliding);
  }
}

TEST_CASE("the same seed gives the same bits, another seed does not", "[packing]") {
  GenerateOptions o;
  o.n_disks = 32;
  o.phi = 0.3;
  o.placement = Placement::rsa;
  o.seed = 99;
  const Packing a = generate_packing(o);
  const Packing b = generate_packing(o);
  REQUIRE(std::memcmp(a.positions.data(), b.positions.data(), sizeof(Vec2) * a.size()) == 0);
  o.seed = 100;
  const Packing c = generate_packing(o);
  CHECK(std::memcmp(a.positions.data(), c.positions.data(), sizeof(Vec2) * a.size()) != 0);
}

TEST_CASE("generation options are validated with the field named", "[packing]") {
  GenerateOptions o;
  o.n_disks = 7;
  CHECK_THROWS_WITH(o.validate(), Contains("N must be even") && Contains("got 7"));
  o.n_disks = -4;
  CHECK_THROWS_AS(o.validate(), ConfigError);
  o.n_disks = 16;
  o.phi = 1.2;
  CHECK_THROWS_WITH(o.validate(), Contains("phi must lie in (0, 1)"));
  o.phi = 0.5;
  o.mu = -0.1;
  CHECK_THROWS_WITH(o.validate(), Contains("mu must be finite and >= 0"));
  o.mu = 0.1;
  o.placement = Placement::rsa;
  o.phi = 0.8;
  CHECK_THROWS_WITH(o.validate(), Contains("random sequential addition"));
}

TEST_CASE("random sequential addition at its attempt cap says so - and keeps the start as far as it got",
          "[packing]") {
  GenerateOptions o;
  o.n_disks = 16;
  o.phi = 0.7;  // valid, but far above where RSA jams (about 0.55)
  o.seed = 5;
  o.rsa_max_attempts = 1000;
  try {
    generate_packing(o);
    FAIL("RSA placed 16 disks at phi = 0.7");
  } catch (const RsaCapError& e) {
    CHECK_THAT(e.what(), Contains("random sequential addition could not place disk") &&
                             Contains("of 16 at phi = 0.7") &&
                             Contains("within its cap of 1000 attempts per disk"));
    const Packing& p = e.start();
    REQUIRE(p.size() == 16);
    CHECK_THAT(packing_fraction(p), WithinRel(0.7, 1e-14));
    CHECK_NOTHROW(validate_packing(p));
    REQUIRE(e.placed() > 0);
    REQUIRE(e.placed() < 16);
    // The disks it placed (large ones first, from the last index down) do
    // not overlap.
    for (int a = 16 - e.placed(); a < 16; ++a)
      for (int b = a + 1; b < 16; ++b) {
        const double s = 0.5 * (p.diameters[a] + p.diameters[b]);
        CHECK(norm2(p.box.separation(p.positions[a], p.positions[b])) >= s * s);
      }
    // It is a ConfigError, as `jamode generate` reports it.
    CHECK_THROWS_AS(generate_packing(o), ConfigError);
  }
}

TEST_CASE("sync_contacts keeps surviving stretches and drops separated pairs", "[packing]") {
  Packing p;
  p.box = Box{10.0, 0.0};
  p.diameters = {1.0, 1.0, 1.0};
  p.angles = {0, 0, 0};
  p.positions = {{2.0, 2.0}, {2.9, 2.0}, {2.0, 2.95}};
  sync_contacts(p);
  REQUIRE(p.contacts.size() == 2);
  p.contacts[0].xi = 0.01;
  p.contacts[0].sliding = true;
  p.positions[2] = {2.0, 3.5};  // pair (0, 2) separates
  sync_contacts(p);
  REQUIRE(p.contacts.size() == 1);
  CHECK(p.contacts[0].j == 1);
  CHECK(p.contacts[0].xi == 0.01);
  CHECK(p.contacts[0].sliding);
}
