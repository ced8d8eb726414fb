// The pair law by hand (SPEC section 3): two overlapping disks, the signs of
// the tangential force and torque, and the pair's tangential power -Kt xi w.
#include <catch2/catch.hpp>

#include "jamode/analysis/measurements.hpp"
#include "jamode/contact/contact_law.hpp"
#include "jamode/core/random.hpp"
#include "jamode/system/force_field.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Packing two_disks(Vec2 ri, Vec2 rj, double si, double sj, double L, double xi = 0.0,
                  double mu = 0.5) {
  Packing p;
  p.diameters = {si, sj};
  p.positions = {ri, rj};
  p.angles = {0.0, 0.0};
  p.box = Box{L, 0.0};
  p.mu = mu;
  p.contacts = {Contact{0, 1, xi, false}};
  return p;
}

}  // namespace

TEST_CASE("two overlapping disks: normal force, energy and stress by hand", "[contact]") {
  // Small disks 0.9 apart: overlap 0.1 of sigma_ij = 1.
  const double L = 10.0;
  Packing p = two_disks({5.4, 5.0}, {4.5, 5.0}, 1.0, 1.0, L);
  const ModelParams model;
  const ForceEvaluation e = evaluate_forces(p, model);
  // f_n = K (1 - r / sigma) = 0.1, along +x on disk 0.
  CHECK_THAT(e.forces[0].x, WithinAbs(0.1, 1e-15));
  CHECK_THAT(e.forces[0].y, WithinAbs(0.0, 1e-15));
  CHECK_THAT(e.forces[1].x, WithinAbs(-0.1, 1e-15));
  // U_n = (K sigma / 2)(1 - r / sigma)^2 = 0.005.
  CHECK_THAT(e.energy_normal, WithinAbs(0.005, 1e-16));
  CHECK_THAT(e.energy_tangential, WithinAbs(0.0, 1e-16));
  const StressTensor s = stress_tensor(p, e);
  // Sigma_xx = f_x d_x / L^2 = 0.1 * 0.9 / 100.
  CHECK_THAT(s.xx, WithinAbs(0.09 / (L * L), 1e-16));
  CHECK_THAT(s.xy, WithinAbs(0.0, 1e-16));
  CHECK_THAT(s.yy, WithinAbs(0.0, 1e-16));
  CHECK_THAT(s.pressure(), WithinAbs(0.045 / (L * L), 1e-16));
}

TEST_CASE("mixed pair with a tangential stretch: force, torque and stress by hand",
          "[contact]") {
  // A large (1.4) and a small (1) disk along y, 1.1 apart: sigma_ij = 1.2,
  // f_n = 1 - 1.1/1.2 = 1/12. n = (0, 1), t = (-1, 0). xi = 0.06, Kt = 1/3:
  // tangential force on 0 = -Kt xi t = (+0.02, 0); torques (r/2) Kt xi = 0.011.
  const double L = 8.0;
  Packing p = two_disks({3.0, 4.6}, {3.0, 3.5}, 1.4, 1.0, L, 0.06);
  const ForceEvaluation e = evaluate_forces(p, ModelParams{});
  CHECK_THAT(e.forces[0].x, WithinAbs(0.02, 1e-15));
  CHECK_THAT(e.forces[0].y, WithinAbs(1.0 / 12.0, 1e-15));
  CHECK_THAT(e.forces[1].x, WithinAbs(-0.02, 1e-15));
  CHECK_THAT(e.forces[1].y, WithinAbs(-1.0 / 12.0, 1e-15));
  CHECK_THAT(e.torques[0], WithinAbs(0.55 * 0.02, 1e-15));
  CHECK_THAT(e.torques[1], WithinAbs(0.55 * 0.02, 1e-15));
  CHECK_THAT(e.energy_normal, WithinAbs(0.6 / 144.0, 1e-15));
  CHECK_THAT(e.energy_tangential, WithinAbs(0.5 / 3.0 * 0.0036, 1e-16));
  CHECK_THAT(e.contacts[0].force.ft, WithinAbs(-0.02, 1e-15));
  const StressTensor s = stress_tensor(p, e);
  // d = (0, 1.1): Sigma_xy = f_x d_y / L^2, Sigma_yy = f_y d_y / L^2.
  CHECK_THAT(s.xy, WithinAbs(0.02 * 1.1 / 64.0, 1e-16));
  CHECK_THAT(s.yy, WithinAbs(1.1 / 12.0 / 64.0, 1e-16));
  CHECK_THAT(s.xx, WithinAbs(0.0, 1e-16));
  CHECK_THAT(s.yx, WithinAbs(0.0, 1e-16));
  // The torque is that of the tangential force at the contact point.
  const Vec2 lever = -0.55 * e.contacts[0].geometry.n;  // from centre of 0 to contact
  CHECK_THAT(cross(lever, e.contacts[0].force.ft * e.contacts[0].geometry.t),
             WithinAbs(e.torques[0], 1e-15));
}

TEST_CASE("tangential force and torque signs give pair power -Kt xi w", "[contact]") {
  Random rng(9);
  const ContactLaw law{1.0, 1.0 / 3.0, 0.4};
  for (int k = 0; k < 200; ++k) {
    const double angle = rng.uniform(0.0, 2 * M_PI);
    const double r = rng.uniform(0.9, 1.19);
    const PairGeometry g = pair_geometry({r * std::cos(angle), r * std::sin(angle)}, 1.2);
    const double xi = rng.uniform(-0.1, 0.1);
    const PairForce f = pair_force(law, g, xi);
    const Vec2 vi{rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const Vec2 vj{rng.uniform(-1, 1), rng.uniform(-1, 1)};
    const double wi = rng.uniform(-1, 1);
    const double wj = rng.uniform(-1, 1);
    const Vec2 ft_i = f.ft * g.t;
    const double power = dot(ft_i, vi) + dot(-ft_i, vj) + f.torque * (wi + wj);
    const double w = tangential_slip_rate(g, vi, vj, wi, wj);
    REQUIRE_THAT(power, WithinAbs(-law.k_tangential * xi * w, 1e-15));
  }
}

TEST_CASE("slip rate is the relative velocity of the two surface points", "[contact]") {
  // Pure rotation of disk i (omega = 1) against a resting disk j below it:
  // the contact point of i moves along -t ... check against r x omega directly.
  const PairGeometry g = pair_geometry({0.0, 1.0}, 1.0);  // n = (0, 1), t = (-1, 0)
  const double omega_i = 1.0;
  // Surface point of i at r_i - (r/2) n moves with omega z x (-(r/2) n) = (r/2) omega (1, 0).
  const Vec2 surface_velocity{0.5 * omega_i, 0.0};
  CHECK_THAT(tangential_slip_rate(g, {0, 0}, {0, 0}, omega_i, 0.0),
             WithinAbs(dot(surface_velocity, g.t), 1e-15));
}

TEST_CASE("normal force rate and Coulomb margin", "[contact]") {
  const ContactLaw law{1.0, 1.0 / 3.0, 0.5};
  const PairGeometry g = pair_geometry({1.1, 0.0}, 1.2);
  // Approaching (v_i - v_j along -n) raises f_n at K/sigma per unit speed.
  CHECK_THAT(normal_force_rate(law, g, {-1.0, 0.0}, {0.0, 0.0}), WithinAbs(1.0 / 1.2, 1e-15));
  const double fn = 1.0 - 1.1 / 1.2;
  CHECK_THAT(coulomb_margin(law, fn, 0.0), WithinAbs(0.5 * fn, 1e-15));
  CHECK_THAT(coulomb_margin(law, fn, -1.5 * fn), WithinAbs(0.0, 1e-15));
}
