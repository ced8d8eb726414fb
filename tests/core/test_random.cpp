// The generator must give the same stream on every platform: its first values
// are compared with an independent Python implementation of splitmix64 and
// xoshiro256** (integer arithmetic only, so there is no rounding to differ).
#include <catch2/catch.hpp>

#include "jamode/core/random.hpp"

using jamode::Random;

TEST_CASE("xoshiro256** seeded by splitmix64 matches the reference stream", "[core]") {
  Random a(1);
  CHECK(a.next_u64() == 0xb3f2af6d0fc710c5ull);
  CHECK(a.next_u64() == 0x853b559647364ceaull);
  CHECK(a.next_u64() == 0x92f89756082a4514ull);
  Random b(12345);
  CHECK(b.uniform() == 0.7438081631565894);
  CHECK(b.uniform() == 0.13004553462783452);
  CHECK(b.uniform() == 0.9633344930128545);
}

TEST_CASE("uniform draws lie in the unit interval and below(n) under n", "[core]") {
  Random r(7);
  double sum = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  // Mean of n uniforms: sd 1/sqrt(12 n) ~ 9e-4; 5 sd.
  CHECK(sum / n == Approx(0.5).margin(5e-3));
  for (int k = 0; k < 1000; ++k) REQUIRE(r.below(7) < 7u);
}
