// Jamming protocols on small scenes (SPEC 6). The scenes start denser and
// step coarser than the SPEC defaults (phi0 = 0.5, dphi = dgamma = 1e-3) so
// that a packing takes seconds; the bisection still ends inside the SPEC's
// window U_tol < U/N < 2 U_tol, which is what is checked.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/geometry/affine.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/protocols/compression.hpp"
#include "jamode/protocols/rejam.hpp"
#include "jamode/protocols/shear.hpp"
#include "jamode/system/disk_system.hpp"
#include "support.hpp"

using namespace jamode;
using test::relaxer_for;
using test::small_compression;

namespace {

/// Mechanical stability as the strict rule defines it, re-measured from the
/// stored packing alone.
void check_mechanically_stable(const Packing& p, const MinimizerOptions& o = {}) {
  DiskSystem system(p, ModelParams{}, DiskSystemOptions{});
  const Residuals r = residuals_of(system);
  INFO("rel. force " << r.rel_force << ", rel. torque " << r.rel_torque << ", roundoff floor "
                     << o.roundoff_factor * r.roundoff_force / r.mean_normal_force);
  REQUIRE(r.mean_normal_force > 0);
  const double tol = std::max(o.force_tol, o.roundoff_factor * r.roundoff_force / r.mean_normal_force);
  CHECK(r.rel_force < tol);
  CHECK(r.rel_torque < tol);
  CHECK(r.max_coulomb_excess <= 1e-12 * r.mean_normal_force);
}

}  // namespace

TEST_CASE("compression jamming at N = 16 - stable - in the window - certified",
          "[protocols][compression]") {
  const JammingOptions j;
  const Relaxer relaxer = relaxer_for("erk-bdf");
  const ProtocolResult r = compression_jam(small_compression(2), relaxer, j);
  INFO(to_string(r.status) << ": " << r.reason);
  REQUIRE(r.status == ProtocolStatus::jammed_certified);
  CHECK(r.energy_per_disk > j.u_tol);
  CHECK(r.energy_per_disk < 2 * j.u_tol);
  const Measurements m = measure(r.packing);
  CHECK(m.energy_per_disk == Approx(r.energy_per_disk).epsilon(1e-12));
  CHECK(r.phi_J == packing_fraction(r.packing));
  CHECK(r.phi_J > 0.70);
  CHECK(r.phi_J < 0.86);
  CHECK(r.packing.box.gamma == 0.0);
  CHECK(m.z >= 3.0);  // mu > 0: isostatic at z = 3, frictionless at 4
  CHECK(m.z <= 4.0);
  CHECK(r.certification.done);
  CHECK(r.certification.same_network);
  CHECK(r.certification.energy_ratio >= 0.9);
  CHECK(r.counts.halvings > 0);
  CHECK(r.counts.minimizations > r.counts.accepted_steps);
  check_mechanically_stable(r.packing);
}

TEST_CASE("the same compression on two backends gives mechanically stable packings",
          "[protocols][backends]") {
  const JammingOptions j;
  // erk-bdf (the protocols' default), cvode-bdf and fire (the fast mode;
  // arkode-dirk takes minutes on this scene, and arkode-erk floors its force
  // residual above the strict rule near U_tol: docs/ENGINE.md).
  for (const char* backend : {"erk-bdf", "cvode-bdf", "fire"}) {
    INFO(backend);
    const ProtocolResult r = compression_jam(small_compression(3), relaxer_for(backend), j);
    INFO(to_string(r.status) << ": " << r.reason);
    REQUIRE((r.status == ProtocolStatus::jammed_certified ||
             r.status == ProtocolStatus::false_jam));
    CHECK(r.energy_per_disk > j.u_tol);
    CHECK(r.energy_per_disk < 2 * j.u_tol);
    check_mechanically_stable(r.packing);
  }
}

TEST_CASE("shear jamming at N = 16 jams with Sigma_hat_xy > 0 or is recorded with its status",
          "[protocols][shear]") {
  const JammingOptions j;
  const Relaxer relaxer = relaxer_for("erk-bdf");
  ShearOptions s;
  s.compression = small_compression(4);
  s.phi_t = 0.78;
  s.dgamma = 1e-3;
  const ProtocolResult r = shear_jam(s, relaxer, j);
  INFO(to_string(r.status) << ": " << r.reason);
  CHECK(r.protocol == "shear");
  CHECK(r.status != ProtocolStatus::failed);
  if (r.status == ProtocolStatus::jammed_certified || r.status == ProtocolStatus::false_jam) {
    CHECK(r.phi_t == 0.78);
    CHECK(packing_fraction(r.packing) == Approx(0.78).epsilon(1e-12));
    CHECK(r.gamma_J > 0.0);
    CHECK(r.gamma_J <= s.gamma_max);
    CHECK(r.gamma_J == r.packing.box.gamma);
    CHECK(measure(r.packing).sigma_hat_xy > 0.0);
    CHECK(r.energy_per_disk > j.u_tol);
    CHECK(r.energy_per_disk < 2 * j.u_tol);
    check_mechanically_stable(r.packing);
  } else if (r.status == ProtocolStatus::jammed_before_phi_t) {
    CHECK(r.phi_J < 0.78);
  } else {
    CHECK(r.status == ProtocolStatus::unjammed);
    CHECK(r.packing.box.gamma == Approx(s.gamma_max));
  }
}

TEST_CASE("a seed that jams before phi_t is recorded as such - with its phi_J",
          "[protocols][shear]") {
  ShearOptions s;
  s.compression = small_compression(2);
  s.phi_t = 0.85;  // above this seed's compression phi_J (checked above: < 0.86)
  const ProtocolResult r = shear_jam(s, relaxer_for("erk-bdf"), JammingOptions{});
  INFO(to_string(r.status) << ": " << r.reason);
  CHECK(r.status == ProtocolStatus::jammed_before_phi_t);
  CHECK(r.phi_J < 0.85);
  CHECK(std::isnan(r.gamma_J) == false);
}

TEST_CASE("a seed whose RSA start cannot be made is a failed result - not an exception",
          "[protocols][compression][shear]") {
  CompressionOptions c = small_compression(3);
  c.start.phi = 0.7;  // valid, but RSA jams near 0.55
  c.start.rsa_max_attempts = 1000;
  const Relaxer relaxer = relaxer_for("erk-bdf");
  const ProtocolResult r = compression_jam(c, relaxer, JammingOptions{});
  CHECK(r.protocol == "compress");
  CHECK(r.status == ProtocolStatus::failed);
  CHECK(r.reason.rfind("rsa_cap: random sequential addition could not place disk", 0) == 0);
  CHECK(r.packing.size() == 16);
  CHECK(std::isnan(r.phi_J));
  CHECK(r.counts.minimizations == 0);

  ShearOptions s;
  s.compression = c;
  s.phi_t = 0.75;
  const ProtocolResult sr = shear_jam(s, relaxer, JammingOptions{});
  CHECK(sr.protocol == "shear");
  CHECK(sr.status == ProtocolStatus::failed);
  CHECK(sr.reason.rfind("rsa_cap: ", 0) == 0);
  CHECK(sr.phi_t == 0.75);
  CHECK(sr.packing.size() == 16);
}

// The issue asks that A and B return the same network for most packings:
// asserted as a majority of the rejammed results (measured: 2 of 2, with the
// event locator and ERKStep; 1 of 3 before the sliding-mode fix).
TEST_CASE("protocols A and B rejam and report the differences from their source",
          "[protocols][rejam]") {
  const JammingOptions j;
  const Relaxer relaxer = relaxer_for("erk-bdf");
  int compared = 0, same = 0;
  for (std::uint64_t seed : {2, 4}) {
    const ProtocolResult cj = compression_jam(small_compression(seed), relaxer, j);
    INFO("seed " << seed << ": " << to_string(cj.status) << ": " << cj.reason);
    REQUIRE(cj.status == ProtocolStatus::jammed_certified);
    // Unjamming increments of 1e-9 instead of the paper's 1e-12: the loop is
    // the same, with 1000x fewer minimizations (U/N ~ 1.5e-16 needs a strain
    // of ~1e-7 to fall below U_tol).
    ProtocolBOptions bo;
    bo.delta_gamma = 1e-9;
    bo.max_strain = 3e-7;
    const ProtocolResult b = protocol_b(cj.packing, bo, relaxer, j);
    INFO("B: " << to_string(b.status) << ": " << b.reason);
    CHECK(b.protocol == "B");
    if (!b.has_comparison) {
      // Seed 4 cannot be shear-unjammed this close to its jamming point:
      // U/N rises in both directions (measured over 3e-7 of strain in steps
      // of 1e-9: from 1.06e-16 to 1.71e-16 in the -sign(Sigma_hat_xy)
      // direction and to 1.30e-16 in the other). Its U(gamma) has its
      // minimum above U_tol, so no small strain unjams it. It must be
      // reported as failed with its reason, never dropped.
      UNSCOPED_INFO("protocol B did not unjam seed " << seed << ": " << b.reason);
      CHECK(b.status == ProtocolStatus::failed);
      CHECK_FALSE(b.reason.empty());
      // Not by a creeping minimization: before DiskSystem::settle_sliding_modes
      // seed 4's unjamming shear hit the integration-time cap in a state that
      // spun a disk with inconsistent sliding contacts at constant U.
      CHECK_THAT(b.reason, !Catch::Matchers::Contains("time_cap"));
    } else {
      CHECK(std::fabs(b.delta) > 0.0);  // it had to shear to unjam
      CHECK(b.packing.box.gamma == Approx(cj.packing.box.gamma).margin(1e-15));
      CHECK(std::isfinite(b.comparison.delta_r));
      CHECK(std::isfinite(b.comparison.delta_sigma_hat_xy));
      ++compared;
      same += b.comparison.same_network ? 1 : 0;
    }

    // A on a shear-jammed packing of the same seed.
    ShearOptions s;
    s.compression = small_compression(seed);
    s.phi_t_offset = 0.01;
    s.dgamma = 1e-3;
    const ProtocolResult sj = shear_jam(s, relaxer, j);
    INFO("SJ: " << to_string(sj.status) << ": " << sj.reason);
    if (sj.status != ProtocolStatus::jammed_certified) continue;
    CHECK(sj.phi_t == Approx(sj.phi_J_compression - 0.01).margin(1e-15));
    const ProtocolResult a = protocol_a(sj.packing, relaxer, j);
    INFO("A: " << to_string(a.status) << ": " << a.reason);
    REQUIRE(a.has_comparison);
    CHECK(a.delta > 0.0);
    CHECK(packing_fraction(a.packing) == Approx(packing_fraction(sj.packing)).epsilon(1e-12));
    ++compared;
    same += a.comparison.same_network ? 1 : 0;
  }
  INFO(same << " of " << compared << " rejammed to the same network");
  REQUIRE(compared >= 2);
  CHECK(2 * same > compared);
}

TEST_CASE("protocol helpers - zeroed stretches - the overlap-removal factor", "[protocols]") {
  GenerateOptions g;
  g.n_disks = 16;
  g.phi = 0.85;
  g.placement = Placement::random;
  Packing p = generate_packing(g);
  REQUIRE(!p.contacts.empty());
  for (Contact& c : p.contacts) {
    c.xi = 1e-3;
    c.sliding = true;
  }
  zero_stretches(p);
  for (const Contact& c : p.contacts) {
    CHECK(c.xi == 0.0);
    CHECK_FALSE(c.sliding);
  }
  const double s = overlap_removal_factor(p);
  CHECK(s > 1.0);
  Packing q = p;
  affine_scale(q.box, q.positions, s);
  sync_contacts(q);
  for (const Contact& c : q.contacts) {
    const double r = norm(q.box.separation(q.positions[c.i], q.positions[c.j]));
    CHECK(r >= q.mean_diameter(c.i, c.j) * (1 - 1e-14));
  }
}

TEST_CASE("zero_nascent_stretches keeps the stretches of contacts the source has",
          "[protocols][rejam]") {
  Packing source;
  source.contacts = {{0, 1, 1e-3, true}, {0, 3, -2e-3, false}, {2, 3, 4e-3, true}};
  Packing p;
  // (0, 1) and (2, 3) persist; (0, 2) and (1, 3) are nascent.
  p.contacts = {{0, 1, 5e-4, true}, {0, 2, 1e-3, true}, {1, 3, -1e-3, true}, {2, 3, 3e-3, false}};
  zero_nascent_stretches(p, source);
  CHECK(p.contacts[0].xi == 5e-4);
  CHECK(p.contacts[0].sliding);
  CHECK(p.contacts[1].xi == 0.0);
  CHECK_FALSE(p.contacts[1].sliding);
  CHECK(p.contacts[2].xi == 0.0);
  CHECK_FALSE(p.contacts[2].sliding);
  CHECK(p.contacts[3].xi == 3e-3);
}

TEST_CASE("protocol B's reset experiments exclude each other", "[protocols][rejam]") {
  ProtocolBOptions b;
  b.keep_stretches = true;
  CHECK_NOTHROW(b.validate());
  b.reset_nascent_only = true;
  CHECK_THROWS_AS(b.validate(), ConfigError);
  b.keep_stretches = false;
  CHECK_NOTHROW(b.validate());
}

TEST_CASE("the unjamming direction lowers U to first order under affine shear",
          "[protocols][rejam]") {
  // With the stress conventions of docs/PHYSICS.md, dU/dgamma under an
  // affine strain has the sign of Sigma_hat_xy, so a shear by
  // -sign(Sigma_hat_xy) (protocol B's direction) must lower U.
  int positive = 0, negative = 0;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    GenerateOptions g;
    g.n_disks = 32;
    g.phi = 0.86;
    g.seed = seed;
    g.placement = Placement::random;
    const Packing p = generate_packing(g);
    const double sxy = measure(p).sigma_hat_xy;
    if (std::fabs(sxy) < 1e-6) continue;
    (sxy > 0 ? positive : negative) += 1;
    const double d = unjamming_direction(sxy);
    const double h = 1e-7;
    Packing forward = p, backward = p;
    shear_packing(forward, d * h);
    shear_packing(backward, -d * h);
    INFO("seed " << seed << ", Sigma_hat_xy " << sxy);
    CHECK(measure(forward).energy_per_disk < measure(backward).energy_per_disk);
  }
  CHECK(positive > 0);  // both signs were exercised
  CHECK(negative > 0);
}

TEST_CASE("compress_to lands on the target packing fraction at fixed gamma", "[protocols]") {
  GenerateOptions g;
  g.n_disks = 16;
  g.placement = Placement::rsa;
  Packing p = generate_packing(g);
  p.box.gamma = 0.3;
  for (double target : {0.31, 0.55, 0.29}) {
    compress_to(p, target);
    CHECK(packing_fraction(p) == Approx(target).epsilon(1e-14));
    CHECK(p.box.gamma == 0.3);
  }
  CHECK_THROWS_AS(compress_to(p, 1.0), ConfigError);
}
