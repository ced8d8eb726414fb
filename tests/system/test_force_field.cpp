// Invariants of the force field on random frictional packings: Newton's third
// law, zero net force, angular momentum balance, translation invariance,
// invariance under Lees-Edwards image shifts, dissipation along the overdamped
// flow, and the affine shear of a lattice against a hand-computed stress.
#include <catch2/catch.hpp>

#include <cmath>

#include "support.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/random.hpp"
#include "jamode/geometry/affine.hpp"
#include "jamode/system/force_field.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("net force vanishes and each pair obeys Newton's third law", "[system]") {
  const double gamma = GENERATE(0.0, 0.3, -0.7);
  Packing p = test::random_packing(64, 0.86, 21, 0.5, gamma);
  REQUIRE(p.contacts.size() > 50);
  const ForceEvaluation e = evaluate_forces(p, ModelParams{});
  Vec2 total{};
  double max_force = 0.0;
  for (const auto& f : e.forces) {
    total += f;
    max_force = std::max(max_force, norm(f));
  }
  // Sum of O(1e-1) terms: roundoff ~ 1e-16 per term.
  CHECK_THAT(total.x, WithinAbs(0.0, 1e-14));
  CHECK_THAT(total.y, WithinAbs(0.0, 1e-14));
  CHECK(max_force > 1e-2);
  // Angular momentum: per pair, tau_i + tau_j + d x f_i = 0.
  for (const auto& c : e.contacts) {
    const Vec2 d = c.geometry.r * c.geometry.n;
    REQUIRE_THAT(2.0 * c.force.torque + cross(d, c.force.force_i), WithinAbs(0.0, 1e-15));
  }
}

TEST_CASE("forces, energy and stress are invariant under a translation", "[system]") {
  Packing p = test::random_packing(48, 0.84, 22, 0.3, 0.55);
  const Measurements m0 = measure(p);
  const ForceEvaluation e0 = evaluate_forces(p, ModelParams{});
  Packing q = p;
  const Vec2 shift{3.21, -7.65};
  for (auto& r : q.positions) r = q.box.wrap(r + shift);
  const Measurements m1 = measure(q);
  const ForceEvaluation e1 = evaluate_forces(q, ModelParams{});
  for (std::size_t i = 0; i < p.size(); ++i) {
    REQUIRE_THAT(e1.forces[i].x, WithinAbs(e0.forces[i].x, 1e-13));
    REQUIRE_THAT(e1.forces[i].y, WithinAbs(e0.forces[i].y, 1e-13));
    REQUIRE_THAT(e1.torques[i], WithinAbs(e0.torques[i], 1e-13));
  }
  CHECK_THAT(m1.energy, WithinRel(m0.energy, 1e-12));
  CHECK_THAT(m1.stress.xy, WithinAbs(m0.stress.xy, 1e-14));
  CHECK_THAT(m1.pressure, WithinRel(m0.pressure, 1e-12));
  CHECK(m1.z == m0.z);
}

TEST_CASE("a pair across the Lees-Edwards boundary feels the same force both ways",
          "[system]") {
  const double gamma = GENERATE(0.0, 0.2, 0.5, -0.5, 0.9, 2.35);
  const double L = 10.0;
  // Reference: the same relative placement well inside the box.
  const Vec2 d{0.37, 0.81};  // r_i - r_j, |d| < 1.2
  auto evaluate_pair = [&](Vec2 ri, Vec2 rj) {
    Packing p;
    p.diameters = {1.4, 1.0};
    p.positions = {ri, rj};
    p.angles = {0, 0};
    p.box = Box{L, gamma};
    p.mu = 0.5;
    p.contacts = {Contact{0, 1, 0.013, false}};
    for (auto& r : p.positions) r = p.box.wrap(r);
    return evaluate_forces(p, ModelParams{});
  };
  const ForceEvaluation inside = evaluate_pair(Vec2{5.0, 5.0} + d, {5.0, 5.0});
  // i just above the top edge (wrapped to the bottom), j just below it.
  const Vec2 rj_top{2.0, L - 0.3};
  const ForceEvaluation across_up = evaluate_pair(rj_top + d, rj_top);
  // j just below the bottom edge (wrapped to the top), i just above it.
  const Vec2 ri_bottom{7.5, 0.2};
  const ForceEvaluation across_down = evaluate_pair(ri_bottom, ri_bottom - d);
  // And the same pair with j replaced by an explicit image of itself.
  const ForceEvaluation imaged =
      evaluate_pair(ri_bottom, ri_bottom - d + Vec2{3 * L + gamma * L, L});
  for (const ForceEvaluation* e : {&across_up, &across_down, &imaged}) {
    CHECK_THAT(e->forces[0].x, WithinAbs(inside.forces[0].x, 1e-13));
    CHECK_THAT(e->forces[0].y, WithinAbs(inside.forces[0].y, 1e-13));
    CHECK_THAT(e->torques[0], WithinAbs(inside.torques[0], 1e-14));
    CHECK_THAT(e->energy(), WithinAbs(inside.energy(), 1e-14));
  }
}

TEST_CASE("energy decreases at the dissipation rate along the overdamped flow", "[system]") {
  // While every contact sticks, dU/dt = -sum(b_n |v|^2 + b_t omega^2) with
  // v = F/b_n, omega = tau/b_t and dxi/dt = w (SPEC section 3).
  Packing p = test::random_packing(32, 0.86, 23, 0.5);
  const ModelParams model;
  const ForceEvaluation e = evaluate_forces(p, model);
  double dissipation = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    dissipation += norm2(e.forces[i]) / model.drag +
                   e.torques[i] * e.torques[i] / model.rotational_drag(p.diameters[i]);
  REQUIRE(dissipation > 1e-4);
  auto energy_at = [&](double h) {
    Packing q = p;
    for (std::size_t i = 0; i < q.size(); ++i)
      q.positions[i] = q.box.wrap(q.positions[i] + (h / model.drag) * e.forces[i]);
    for (std::size_t c = 0; c < q.contacts.size(); ++c)
      q.contacts[c].xi += h * e.contacts[c].slip_rate;
    return evaluate_forces(q, model).energy();
  };
  const double h = 1e-5;
  const double dudt = (energy_at(h) - energy_at(-h)) / (2 * h);
  // Central difference: error O(h^2 U''') ~ 1e-10, plus roundoff U eps / h ~ 1e-12.
  CHECK_THAT(dudt, WithinRel(-dissipation, 1e-6));
}

TEST_CASE("affine shear of a triangular lattice gives the hand-computed stress", "[system]") {
  // 7 x 8 nearly triangular lattice in a square box of side 7: spacing 1
  // along x, rows 7/8 apart, alternate rows offset by 1/2. Monodisperse
  // diameter 1.02 overlaps the 6 nearest neighbours only.
  const int nx = 7, ny = 8;
  const double L = 7.0, ax = 1.0, ay = L / ny, sigma = 1.02;
  const double gamma0 = GENERATE(0.0, 1.0);  // gamma L = L is no shift at all
  const double dgamma = 0.02;
  Packing p;
  p.box = Box{L, gamma0};
  p.mu = 0.5;
  for (int row = 0; row < ny; ++row)
    for (int col = 0; col < nx; ++col) {
      p.positions.push_back({col * ax + 0.5 * (row % 2) * ax + 0.25, row * ay + 0.1});
      p.diameters.push_back(sigma);
      p.angles.push_back(0.0);
    }
  affine_shear(p.box, p.positions, dgamma);
  sync_contacts(p);
  REQUIRE(p.contacts.size() == static_cast<std::size_t>(3 * nx * ny));

  // By hand: three bonds per disk, b' = (b_x + gamma b_y, b_y), f = K(1 - |b'|/sigma),
  // Sigma_ab = (N / L^2) sum_bonds f b'_a b'_b / |b'|.
  double sxx = 0, sxy = 0, syy = 0;
  const Vec2 bonds[3] = {{ax, 0.0}, {0.5 * ax, ay}, {-0.5 * ax, ay}};
  for (Vec2 b : bonds) {
    const Vec2 s{b.x + dgamma * b.y, b.y};
    const double r = norm(s);
    const double f = 1.0 - r / sigma;
    sxx += f * s.x * s.x / r;
    sxy += f * s.x * s.y / r;
    syy += f * s.y * s.y / r;
  }
  const double scale = nx * ny / (L * L);
  const Measurements m = measure(p);
  CHECK_THAT(m.stress.xx, WithinRel(scale * sxx, 1e-12));
  CHECK_THAT(m.stress.xy, WithinRel(scale * sxy, 1e-12));
  CHECK_THAT(m.stress.yx, WithinRel(scale * sxy, 1e-12));
  CHECK_THAT(m.stress.yy, WithinRel(scale * syy, 1e-12));
  // Positive shear shortens the (-1/2, 7/8) bonds (compressive axis (1, -1))
  // and lengthens the (1/2, 7/8) ones, so Sigma_xy < 0 and Sigma_hat_xy > 0.
  CHECK(m.sigma_hat_xy > 0.0);
  CHECK_THAT(m.sigma_hat_xy, WithinRel(-sxy / (0.5 * (sxx + syy)), 1e-12));
  CHECK(m.z == Approx(6.0).epsilon(1e-15));
  CHECK(m.max_force_residual < 1e-14);  // a perfect lattice is balanced
}
