// The velocity-Verlet backend: analytic two-disk scenes (damped normal
// oscillation with its convergence order, Coulomb slip under the discrete
// reset, contact creation at the known time while the neighbour list follows
// a moving disk), compensated drift keeping moves below an ulp, a frictional
// packing relaxed to the strict rule, divergence
// reported as an error with the last finite state kept, and bad options.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/integrate/verlet_integrator.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

DiskSystemOptions inertial_options() {
  DiskSystemOptions o;
  o.dynamics = Dynamics::inertial;
  return o;
}

/// Two small disks on the x axis of a 10 x 10 box, disk 0 on the right, with
/// centre distance r0 (so n = +x and t = +y for the pair (0, 1)).
Packing pair_scene(double r0, double mu) {
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {{5.0 + 0.5 * r0, 5.0}, {5.0 - 0.5 * r0, 5.0}};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = mu;
  sync_contacts(p);
  return p;
}

/// Runs the integrator until t_end (a whole number of steps) and returns the
/// centre distance of the pair.
double separation_at(double t_end, double dt, double mu) {
  const double r0 = 0.9;
  DiskSystem system(pair_scene(r0, mu), ModelParams{}, inertial_options());
  VerletIntegrator verlet(VerletOptions{dt, 0.3});
  verlet.initialize(system, 0.0);
  while (verlet.advance(t_end).status != AdvanceStatus::limit) {
  }
  REQUIRE(verlet.time() == t_end);
  const Packing& p = system.packing();
  return norm(p.box.separation(p.positions[0], p.positions[1]));
}

bool all_finite(const Packing& p) {
  for (const Vec2& r : p.positions)
    if (!std::isfinite(r.x) || !std::isfinite(r.y)) return false;
  for (double a : p.angles)
    if (!std::isfinite(a)) return false;
  for (const Contact& c : p.contacts)
    if (!std::isfinite(c.xi)) return false;
  return true;
}

}  // namespace

TEST_CASE("verlet: a released overlapping pair follows the damped oscillator to second order",
          "[integrate]") {
  // Both disks move: with delta = sigma - r, m x_i'' = +f_n - b x_i' and
  // m x_j'' = -f_n - b x_j', f_n = (K / sigma) delta, so the reduced mass m/2
  // and the reduced drag b/2 give
  //     delta'' + gamma delta' + omega0^2 delta = 0,
  //     gamma = b/m = 1,  omega0^2 = 2 K / (m sigma) = 2,
  // and from rest delta = delta0 e^{-gamma t/2} (cos wd t + gamma/(2 wd) sin wd t),
  // wd = sqrt(omega0^2 - gamma^2/4). The pair separates at t ~ 1.46; T = 1
  // stays inside the contact, so no event interrupts the smooth motion.
  // With mu > 0 nothing changes: w = 0 by symmetry, xi stays 0.
  const double mu = GENERATE(0.0, 0.5);
  const double delta0 = 0.1, sigma = 1.0, gamma = 1.0, omega0_sq = 2.0, T = 1.0;
  const double wd = std::sqrt(omega0_sq - 0.25 * gamma * gamma);
  const double delta_exact = delta0 * std::exp(-0.5 * gamma * T) *
                             (std::cos(wd * T) + gamma / (2.0 * wd) * std::sin(wd * T));
  const double r_exact = sigma - delta_exact;

  std::vector<double> log_dt, log_error;
  double previous = 0.0;
  for (const double dt : {0.1, 0.05, 0.025, 0.0125}) {
    const double error = std::fabs(separation_at(T, dt, mu) - r_exact);
    // O(dt^2) with a constant of order delta0 omega0^2: a loose ceiling.
    CHECK(error < delta0 * dt * dt);
    if (previous > 0.0) CHECK(previous / error > 3.0);
    previous = error;
    log_dt.push_back(std::log(dt));
    log_error.push_back(std::log(error));
  }
  // Least-squares slope of log(error) against log(dt): the order.
  const double n = static_cast<double>(log_dt.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < log_dt.size(); ++k) {
    sx += log_dt[k];
    sy += log_error[k];
    sxx += log_dt[k] * log_dt[k];
    sxy += log_dt[k] * log_error[k];
  }
  const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  INFO("fitted order " << order);
  CHECK_THAT(order, WithinAbs(2.0, 0.3));
}

TEST_CASE("verlet: a separating pair drops its contact and counts one breakage", "[integrate]") {
  const double mu = GENERATE(0.0, 0.5);
  DiskSystem system(pair_scene(0.9, mu), ModelParams{}, inertial_options());
  REQUIRE(system.contacts().size() == 1);
  VerletIntegrator verlet(VerletOptions{0.01, 0.3});
  verlet.initialize(system, 0.0);
  while (verlet.advance(3.0).status != AdvanceStatus::limit) {
  }
  CHECK(system.contacts().empty());
  const SolverStats s = verlet.stats();
  CHECK(s.events.breakage == 1);
  CHECK(s.events.creation == 0);
  CHECK(s.steps == 300);
  CHECK(s.rhs_evals == s.steps + 1);  // one force evaluation per step, plus the start
  // Free flight after the breakage: the disks keep moving apart, never back.
  const Packing& p = system.packing();
  CHECK(norm(p.box.separation(p.positions[0], p.positions[1])) > 1.0);
  CHECK(system.velocities()[0].x > 0.0);
  CHECK_THAT(system.velocities()[0].x, WithinAbs(-system.velocities()[1].x, 1e-15));
}

TEST_CASE("verlet: a tangentially driven pair slides on the Coulomb cone", "[integrate]") {
  // Disk 0 moves along +t, disk 1 along -t: w = 1 at first, xi grows until
  // Kt|xi| reaches mu f_n, where the reset puts it on the cone (sliding).
  const double mu = 0.5;
  DiskSystem system(pair_scene(0.9, mu), ModelParams{}, inertial_options());
  system.set_velocities({{0.0, 0.5}, {0.0, -0.5}}, {0.0, 0.0});
  VerletIntegrator verlet(VerletOptions{0.01, 0.3});
  verlet.initialize(system, 0.0);
  const ContactLaw law = system.law();
  bool slid = false;
  while (verlet.advance(1.0).status != AdvanceStatus::limit) {
    const Packing& p = system.packing();
    if (p.contacts.empty()) break;
    const ForceEvaluation e = evaluate_forces(p, system.model());
    const Contact& c = p.contacts[0];
    const double cone = mu * e.contacts[0].force.fn;
    // The reset is exact up to the rounding of mu f_n / Kt * Kt (a few ulp).
    REQUIRE(law.k_tangential * std::fabs(c.xi) <= cone * (1.0 + 1e-12));
    if (c.sliding) {
      slid = true;
      REQUIRE_THAT(law.k_tangential * std::fabs(c.xi), WithinRel(cone, 1e-12));
      REQUIRE(c.xi > 0.0);  // stretched the way disk 0 moves relative to disk 1
    }
  }
  CHECK(slid);
  CHECK(verlet.stats().events.stick_to_slip >= 1);
}

TEST_CASE("verlet: a pair across the Lees-Edwards boundary moves as it does inside the box",
          "[integrate]") {
  // The same pair (d = r_0 - r_1 = (0, 0.9), sliding past each other in x and
  // drifting together in y) once in the middle of the box and once straddling
  // the top/bottom boundary, which the drift makes them cross (both ways).
  const double gamma = GENERATE(0.3, -0.7);
  const double drift = GENERATE(1.0, -1.0);  // moves the pair by ~0.86 by t = 2
  const double L = 10.0;
  auto scene = [&](Vec2 r1) {
    Packing p;
    p.diameters = {1.0, 1.0};
    p.box = Box{L, gamma};
    p.positions = {p.box.wrap(r1 + Vec2{0.0, 0.9}), p.box.wrap(r1)};
    p.angles = {0.0, 0.0};
    p.mu = 0.5;
    sync_contacts(p);
    return p;
  };
  DiskSystem inside(scene({5.0, 4.55}), ModelParams{}, inertial_options());
  DiskSystem across(scene({2.0, L - 0.45}), ModelParams{}, inertial_options());
  REQUIRE(across.contacts().size() == 1);
  for (DiskSystem* s : {&inside, &across})
    s->set_velocities({{0.3, drift}, {-0.3, drift}}, {0.0, 0.0});
  VerletIntegrator a(VerletOptions{0.01, 0.3}), b(VerletOptions{0.01, 0.3});
  a.initialize(inside, 0.0);
  b.initialize(across, 0.0);
  bool crossed = false;
  while (a.advance(2.0).status != AdvanceStatus::limit) {
    b.advance(2.0);
    const Packing& p = inside.packing();
    const Packing& q = across.packing();
    crossed = crossed || (q.positions[0].y > 0.5 * L) == (q.positions[1].y > 0.5 * L);
    const Vec2 dp = p.box.separation(p.positions[0], p.positions[1]);
    const Vec2 dq = q.box.separation(q.positions[0], q.positions[1]);
    // Positions of order L = 10 carry rounding ~ 1e-15 per step: 1e-12 over 200 steps.
    REQUIRE_THAT(dq.x, WithinAbs(dp.x, 1e-12));
    REQUIRE_THAT(dq.y, WithinAbs(dp.y, 1e-12));
    REQUIRE(q.contacts.size() == p.contacts.size());
    for (std::size_t c = 0; c < p.contacts.size(); ++c) {
      REQUIRE_THAT(q.contacts[c].xi, WithinAbs(p.contacts[c].xi, 1e-12));
      REQUIRE(q.contacts[c].sliding == p.contacts[c].sliding);
    }
  }
  CHECK(crossed);  // the pair ended up on one side: the boundary was crossed
  CHECK(a.stats().events.stick_to_slip >= 1);  // and the contact slid on the way
}

TEST_CASE("verlet: a launched disk makes contact at the predicted time", "[integrate]") {
  // Disk 0 leaves x = 2 with speed 3 under drag only: x(t) = 2 + 3 (1 - e^{-t}).
  // It touches disk 1 at x = 5 when x = 4, at t* = ln 3, after moving 2
  // diameters: the neighbour list must be rebuilt on the way.
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {{2.0, 5.0}, {5.0, 5.0}};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = GENERATE(0.0, 0.5);
  DiskSystem system(p, ModelParams{}, inertial_options());
  system.set_velocities({{3.0, 0.0}, {0.0, 0.0}}, {0.0, 0.0});
  const double dt = 0.01;
  VerletIntegrator verlet(VerletOptions{dt, 0.3});
  verlet.initialize(system, 0.0);
  const double t_contact = std::log(3.0);
  double first_contact = -1.0;
  while (verlet.advance(2.0).status != AdvanceStatus::limit) {
    const double t = verlet.time();
    if (first_contact < 0.0 && !system.contacts().empty()) first_contact = t;
    if (first_contact < 0.0) {
      // Free flight: second order, error ~ t dt^2 v0 / 12 well below 1e-4.
      REQUIRE_THAT(system.packing().positions[0].x,
                   WithinAbs(2.0 + 3.0 * (1.0 - std::exp(-t)), 1e-4));
    }
  }
  // Found at the end of the step that crosses t* (the trajectory error shifts
  // the crossing by far less than dt).
  CHECK(first_contact >= t_contact - 1e-3 * dt);
  CHECK(first_contact <= t_contact + dt * (1.0 + 1e-3));
  const SolverStats s = verlet.stats();
  CHECK(s.events.creation >= 1);
  CHECK(s.events.neighbour_rebuilds >= 12);  // 2 / (skin/2) = 13 half-skins travelled
}

TEST_CASE("verlet: relaxes a frictional packing to the strict rule within the Coulomb cone",
          "[integrate]") {
  const Packing start = test::random_packing(32, 0.86, 7, 0.5);
  const ModelParams model;
  MinimizerOptions options;
  options.rule = StopRule::strict;
  options.force_tol = 1e-6;
  const IntegratorFactory verlet = [] {
    return std::make_unique<VerletIntegrator>(VerletOptions{});
  };
  const MinimizeResult result = minimize(start, model, inertial_options(), verlet, options);
  INFO(to_string(result.status) << ": " << result.reason);
  REQUIRE(result.status == MinimizeStatus::converged);
  CHECK(result.residuals.rel_force < 1e-6);
  CHECK(result.residuals.rel_torque < 1e-6);
  CHECK(result.stats.steps > 0);
  CHECK(result.stats.rhs_evals == result.stats.steps + 1);

  const ForceEvaluation e = evaluate_forces(result.packing, model);
  const ContactLaw law = model.contact_law(result.packing.mu);
  REQUIRE(!result.packing.contacts.empty());
  for (std::size_t c = 0; c < result.packing.contacts.size(); ++c) {
    const double fn = e.contacts[c].force.fn;
    REQUIRE(fn > 0.0);  // contacts follow the geometry: every one overlaps
    // mu f_n / Kt * Kt rounds within a few ulp of mu f_n.
    REQUIRE(law.k_tangential * std::fabs(result.packing.contacts[c].xi) <=
            law.mu * fn * (1.0 + 1e-12));
  }
  CHECK(measure(result.packing, model).energy < measure(start, model).energy);
}

TEST_CASE("verlet: an unstable step is an IntegrationError and leaves a finite state",
          "[integrate]") {
  const Packing start = test::random_packing(32, 0.86, 7, 0.5);
  const VerletOptions absurd{5.0, 0.3};  // omega_max dt ~ 10, far past 2

  SECTION("through minimize: solver_error naming the backend, no NaN in the result") {
    const IntegratorFactory verlet = [absurd] {
      return std::make_unique<VerletIntegrator>(absurd);
    };
    const MinimizeResult result =
        minimize(start, ModelParams{}, inertial_options(), verlet, MinimizerOptions{});
    CHECK(result.status == MinimizeStatus::solver_error);
    CHECK_THAT(result.reason, Contains("verlet"));
    CHECK_THAT(result.reason, Contains("dt = 5"));
    CHECK(all_finite(result.packing));
    CHECK(std::isfinite(result.residuals.energy_per_disk));
    CHECK(std::isfinite(result.residuals.max_kinetic));
  }
  SECTION("directly: the system keeps the last accepted state") {
    // From the raw start the first half kick already moves a disk by more
    // than half a diameter; from a nearly balanced packing the instability
    // has to grow from small residuals over several steps first.
    const bool balanced = GENERATE(false, true);
    Packing initial = start;
    if (balanced) {
      MinimizerOptions loose;
      loose.force_tol = 1e-3;
      const MinimizeResult relaxed = minimize(
          start, ModelParams{}, inertial_options(),
          [] { return std::make_unique<VerletIntegrator>(VerletOptions{}); }, loose);
      REQUIRE(relaxed.status == MinimizeStatus::converged);
      initial = relaxed.packing;
    }
    DiskSystem system(initial, ModelParams{}, inertial_options());
    VerletIntegrator verlet(absurd);
    verlet.initialize(system, 0.0);
    std::vector<Vec2> before = system.packing().positions;
    double t_before = verlet.time();
    std::int64_t steps_before = 0;
    bool failed = false;
    for (int k = 0; k < 1000 && !failed; ++k) {
      try {
        before = system.packing().positions;
        t_before = verlet.time();
        steps_before = verlet.stats().steps;
        verlet.advance(1e9);
      } catch (const IntegrationError& e) {
        failed = true;
        const std::string step = "step " + std::to_string(steps_before + 1);
        CHECK_THAT(std::string(e.what()),
                   Contains("verlet") && Contains(step) && Contains("dt = 5"));
      }
    }
    REQUIRE(failed);
    if (balanced) CHECK(steps_before > 1);
    CHECK(verlet.time() == t_before);
    CHECK(verlet.stats().steps == steps_before);
    CHECK(all_finite(system.packing()));
    for (std::size_t i = 0; i < before.size(); ++i) {
      CHECK(system.packing().positions[i].x == before[i].x);
      CHECK(system.packing().positions[i].y == before[i].y);
    }
  }
}

TEST_CASE("verlet: a move below an ulp is lost by plain drift and kept by compensated drift",
          "[integrate]") {
  // A frictionless pair near x = 5 overlapping by a few ulps of x (the
  // overlap of a packing near U_tol = 1e-16 is ~1e-8, but its residual forces
  // are ~1e-14, the same scale). Each disk drifts at v -> f_n / b = K delta /
  // (b sigma) ~ 4e-15, so h v ~ 2e-16 per dt = 0.05 step: under half an ulp of
  // x (4.4e-16), so plain drift rounds every move away and the overlap never
  // relaxes. Kahan-compensated drift carries the lost part until it makes an
  // ulp, and the pair separates as the damped oscillator says it must
  // (delta decays as e^{-t/2}, gone by t = 100).
  Packing start = pair_scene(1.0, 0.0);
  test::nudge_pair_together(start, 2);
  const auto overlap = test::unit_pair_overlap;
  const double delta0 = overlap(start);
  REQUIRE(delta0 > 2e-15);
  REQUIRE(delta0 < 1e-14);

  auto run = [&](bool compensated) {
    DiskSystem system(start, ModelParams{}, inertial_options());
    VerletOptions o;
    o.compensated = compensated;
    VerletIntegrator verlet(o);
    verlet.initialize(system, 0.0);
    while (verlet.advance(100.0).status != AdvanceStatus::limit) {
    }
    return system.packing();
  };
  const Packing plain = run(false);
  CHECK(plain.positions[0].x == start.positions[0].x);  // every move rounded away
  CHECK(plain.positions[1].x == start.positions[1].x);
  CHECK(overlap(plain) == delta0);

  const Packing kept = run(true);
  CHECK(kept.positions[0].x > start.positions[0].x);  // the disks moved apart
  CHECK(kept.positions[1].x < start.positions[1].x);
  // Relaxed to within the resolution of the positions, an ulp of x per disk
  // (at m = b_n = 1 the pair is underdamped and may end an ulp or two apart).
  const double ulp = std::nextafter(5.5, 10.0) - 5.5;
  INFO("overlap at t = 100: " << overlap(kept) << ", delta0 " << delta0);
  CHECK(std::fabs(overlap(kept)) <= 2.0 * ulp);
  CHECK(delta0 >= 4.0 * ulp);
  CHECK(kept.positions[0].y == start.positions[0].y);  // no force along y
}

TEST_CASE("verlet: the last step is shortened to land on t_limit", "[integrate]") {
  DiskSystem system(pair_scene(0.9, 0.5), ModelParams{}, inertial_options());
  VerletIntegrator verlet(VerletOptions{0.1, 0.3});
  verlet.initialize(system, 1.0);
  CHECK(verlet.advance(1.25).status == AdvanceStatus::step);
  CHECK(verlet.advance(1.25).status == AdvanceStatus::step);
  const AdvanceResult last = verlet.advance(1.25);
  CHECK(last.status == AdvanceStatus::limit);
  CHECK(last.t == 1.25);
  CHECK(verlet.time() == 1.25);
  CHECK(verlet.advance(1.25).status == AdvanceStatus::limit);  // nothing left to do
  CHECK(verlet.stats().steps == 3);
}

TEST_CASE("verlet: bad options and an overdamped system are rejected", "[integrate]") {
  SECTION("dt") {
    const double dt = GENERATE(0.0, -0.05, std::nan(""), INFINITY);
    VerletOptions o;
    o.dt = dt;
    CHECK_THROWS_AS(o.validate(), ConfigError);
    CHECK_THROWS_WITH(o.validate(), Contains("verlet.dt"));
    CHECK_THROWS_AS(VerletIntegrator(o), ConfigError);
  }
  SECTION("skin") {
    const double skin = GENERATE(0.0, -1.0, std::nan(""));
    VerletOptions o;
    o.skin = skin;
    CHECK_THROWS_WITH(o.validate(), Contains("verlet.skin"));
  }
  SECTION("the overdamped model") {
    DiskSystem system(pair_scene(0.9, 0.5), ModelParams{}, DiskSystemOptions{});
    VerletIntegrator verlet(VerletOptions{});
    CHECK_THROWS_AS(verlet.initialize(system, 0.0), ConfigError);
    CHECK_THROWS_WITH(verlet.initialize(system, 0.0), Contains("inertial"));
  }
  SECTION("advance before initialize") {
    VerletIntegrator verlet(VerletOptions{});
    CHECK_THROWS_AS(verlet.advance(1.0), IntegrationError);
  }
}
