// Lees-Edwards box: minimum image, wrap, affine steps and the cell-list
// neighbour search, checked against brute force over explicit images at many
// strains, including |gamma| >= 0.5 and strains reached by many small steps.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "jamode/core/random.hpp"
#include "jamode/geometry/affine.hpp"
#include "jamode/geometry/box.hpp"
#include "jamode/geometry/cell_list.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;

namespace {

// Nearest image by explicit enumeration: image (a, b) of j sits at
// r_j + (a L + b gamma L, b L). For ri, rj inside the box the nearest image
// has |b| <= 1 (any other is more than L away, the nearest at most L/sqrt 2);
// |a| <= 30 covers the image shifts of every strain used here (|gamma| < 18).
Vec2 brute_force_image(const Box& box, Vec2 ri, Vec2 rj) {
  Vec2 best{1e300, 1e300};
  for (int b = -1; b <= 1; ++b)
    for (int a = -30; a <= 30; ++a) {
      const Vec2 d = ri - (rj + Vec2{a * box.L + b * box.gamma * box.L, b * box.L});
      if (norm2(d) < norm2(best)) best = d;
    }
  return best;
}

std::vector<Vec2> random_positions(const Box& box, int n, std::uint64_t seed) {
  Random rng(seed);
  std::vector<Vec2> r(n);
  for (auto& p : r) p = {rng.uniform() * box.L, rng.uniform() * box.L};
  return r;
}

std::set<std::pair<int, int>> brute_force_pairs(const Box& box, const std::vector<Vec2>& r,
                                                double cutoff) {
  std::set<std::pair<int, int>> s;
  for (int i = 0; i < static_cast<int>(r.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(r.size()); ++j)
      if (norm(brute_force_image(box, r[i], r[j])) < cutoff) s.insert({i, j});
  return s;
}

}  // namespace

TEST_CASE("minimum image equals the nearest explicit image at any strain", "[geometry]") {
  // The SPEC formula picks the nearest row of images first, so it is the
  // nearest image whenever that image is closer than L/2 (every pair within
  // any cutoff jamode uses); beyond that it is still a valid image.
  const double gamma = GENERATE(0.0, 0.3, 0.5, -0.5, 0.77, -1.3, 3.7, 12.25);
  Box box{10.0, gamma};
  Random rng(42);
  for (int k = 0; k < 2000; ++k) {
    const Vec2 ri{rng.uniform() * box.L, rng.uniform() * box.L};
    const Vec2 rj{rng.uniform() * box.L, rng.uniform() * box.L};
    const Vec2 d = box.separation(ri, rj);
    const Vec2 e = brute_force_image(box, ri, rj);
    // Both are the same image up to roundoff of coordinates of size ~ 10 gamma.
    if (norm(e) < 0.5 * box.L)
      REQUIRE_THAT(norm(d), WithinAbs(norm(e), 1e-12 * (1 + std::fabs(gamma))));
    REQUIRE(std::fabs(d.y) <= 0.5 * box.L + 1e-12);
    REQUIRE(std::fabs(d.x) <= 0.5 * box.L + 1e-12);
  }
}

TEST_CASE("wrap keeps a disk the same physical disk", "[geometry]") {
  const double gamma = GENERATE(0.0, 0.45, -0.8, 2.6);
  Box box{7.0, gamma};
  Random rng(3);
  const Vec2 other{3.1, 2.2};
  for (int k = 0; k < 500; ++k) {
    // Any image of a point in the box: (x + a L + b gamma L, y + b L).
    const Vec2 r0{rng.uniform() * box.L, rng.uniform() * box.L};
    const int a = static_cast<int>(rng.below(9)) - 4;
    const int b = static_cast<int>(rng.below(9)) - 4;
    const Vec2 image = r0 + Vec2{a * box.L + b * gamma * box.L, b * box.L};
    const Vec2 w = box.wrap(image);
    REQUIRE(w.x >= 0.0);
    REQUIRE(w.x < box.L);
    REQUIRE(w.y >= 0.0);
    REQUIRE(w.y < box.L);
    REQUIRE_THAT(w.x, WithinAbs(r0.x, 1e-11 * (1 + std::fabs(gamma))));
    REQUIRE_THAT(w.y, WithinAbs(r0.y, 1e-11));
    const Vec2 d0 = box.separation(r0, other);
    const Vec2 d1 = box.separation(w, other);
    REQUIRE_THAT(d1.x, WithinAbs(d0.x, 1e-11 * (1 + std::fabs(gamma))));
    REQUIRE_THAT(d1.y, WithinAbs(d0.y, 1e-11));
  }
}

TEST_CASE("an affine shear step changes every separation by dgamma * d_y", "[geometry]") {
  Box box{9.0, 0.42};
  auto r = random_positions(box, 60, 11);
  const auto before = r;
  const double dgamma = 1e-3;
  Box sheared = box;
  affine_shear(sheared, r, dgamma);
  CHECK_THAT(sheared.gamma, WithinAbs(0.42 + dgamma, 1e-15));
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i + 1; j < r.size(); ++j) {
      const Vec2 d0 = box.separation(before[i], before[j]);
      const Vec2 d1 = sheared.separation(r[i], r[j]);
      REQUIRE_THAT(d1.x, WithinAbs(d0.x + dgamma * d0.y, 1e-12));
      REQUIRE_THAT(d1.y, WithinAbs(d0.y, 1e-12));
    }
}

TEST_CASE("affine scaling multiplies every separation by the factor", "[geometry]") {
  Box box{9.0, -0.6};
  auto r = random_positions(box, 40, 12);
  const auto before = r;
  Box scaled = box;
  const double factor = std::sqrt(0.80 / 0.81);
  affine_scale(scaled, r, factor);
  for (std::size_t i = 0; i < r.size(); ++i)
    for (std::size_t j = i + 1; j < r.size(); ++j) {
      const Vec2 d0 = box.separation(before[i], before[j]);
      const Vec2 d1 = scaled.separation(r[i], r[j]);
      REQUIRE_THAT(d1.x, WithinAbs(factor * d0.x, 1e-12));
      REQUIRE_THAT(d1.y, WithinAbs(factor * d0.y, 1e-12));
    }
}

TEST_CASE("cell list finds exactly the pairs within the cutoff at any strain", "[geometry]") {
  const double gamma = GENERATE(0.0, 0.25, 0.5, -0.5, 0.93, -2.41, 17.5);
  const double L = GENERATE(5.5, 13.0);  // 3 cells (fallback edge) and 7 cells per side
  Box box{L, gamma};
  const auto r = random_positions(box, static_cast<int>(L * L * 0.9), 100 + static_cast<int>(L));
  const double cutoff = 1.7;
  CellList cells;
  const auto found = cells.pairs_within(box, r, cutoff);
  std::set<std::pair<int, int>> got;
  for (const auto& p : found) {
    REQUIRE(p.i < p.j);
    got.insert({p.i, p.j});
  }
  REQUIRE(got.size() == found.size());  // no duplicates
  CHECK(got == brute_force_pairs(box, r, cutoff));
  CHECK(std::is_sorted(found.begin(), found.end(), [](CandidatePair a, CandidatePair b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  }));
}

TEST_CASE("cell list stays correct after many small shear steps and boundary wraps",
          "[geometry]") {
  Box box{12.0, 0.0};
  auto r = random_positions(box, 120, 5);
  CellList cells;
  // 3700 steps of 1e-3 take gamma to 3.7: every disk near the boundary has
  // been wrapped across it and the image shift has cycled more than 3 times.
  for (int step = 1; step <= 3700; ++step) {
    affine_shear(box, r, 1e-3);
    if (step % 925 == 0) {
      const auto found = cells.pairs_within(box, r, 1.6);
      std::set<std::pair<int, int>> got;
      for (const auto& p : found) got.insert({p.i, p.j});
      REQUIRE(got == brute_force_pairs(box, r, 1.6));
    }
  }
  CHECK_THAT(box.gamma, WithinAbs(3.7, 1e-9));
}

TEST_CASE("cell list refuses a box too small for a unique image", "[geometry]") {
  Box box{3.0, 0.0};
  std::vector<Vec2> r{{0.5, 0.5}, {2.0, 2.0}};
  CellList cells;
  CHECK_THROWS_WITH(cells.pairs_within(box, r, 1.6),
                    Catch::Contains("not larger than twice the neighbour cutoff"));
}

TEST_CASE("cell list in a dilute box - a few disks in a box of 1e5 or 1e12 cutoffs", "[geometry]") {
  // One cell per cutoff would be 5e9 cells for L = 1e5 (a 20 GB allocation)
  // and more than INT_MAX per side for L = 1e12 (an undefined conversion);
  // the cell count is capped, and the pairs must still be exactly those
  // within the cutoff, across the periodic boundary too.
  const double L = GENERATE(1e5, 1e12);
  const double gamma = GENERATE(0.0, 0.3);
  Box box{L, gamma};
  Random rng(11);
  std::vector<Vec2> r;
  for (int k = 0; k < 8; ++k)  // a cluster on the corner, wrapped into the box
    r.push_back(box.wrap({rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)}));
  for (int k = 0; k < 8; ++k) r.push_back({rng.uniform() * L, rng.uniform() * L});
  CellList cells;
  const auto found = cells.pairs_within(box, r, 1.7);
  std::set<std::pair<int, int>> got;
  for (const auto& p : found) got.insert({p.i, p.j});
  const auto expected = brute_force_pairs(box, r, 1.7);
  CHECK(got == expected);
  CHECK(expected.size() >= 4);  // the cluster really has pairs, some across the boundary
}
