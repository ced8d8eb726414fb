// The fixed-step overdamped Euler backend ("euler"): the overlapping pair
// against the closed-form overdamped solution with its first-order
// convergence, compensated drift keeping moves below an ulp, a frictional
// packing relaxed to the strict rule within the Coulomb cone, divergence reported as an error with the last finite state
// kept, and bad options.
#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/integrate/euler_integrator.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::Contains;

namespace {

/// Two small disks on the x axis of a 10 x 10 box at centre distance r0.
Packing pair_scene(double r0) {
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {{5.0 + 0.5 * r0, 5.0}, {5.0 - 0.5 * r0, 5.0}};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = 0.5;
  sync_contacts(p);
  return p;
}

double separation_at(double t_end, double dt) {
  DiskSystem system(pair_scene(0.9), ModelParams{}, DiskSystemOptions{});
  EulerIntegrator euler(EulerOptions{dt, 0.3});
  euler.initialize(system, 0.0);
  while (euler.advance(t_end).status != AdvanceStatus::limit) {
  }
  REQUIRE(euler.time() == t_end);
  const Packing& p = system.packing();
  return norm(p.box.separation(p.positions[0], p.positions[1]));
}

}  // namespace

TEST_CASE("euler: an overlapping pair follows the overdamped solution to first order",
          "[integrate]") {
  // delta = sigma - r obeys d delta/dt = -2 (K/sigma) delta / b_n: delta0 e^{-2t}.
  // Euler gives delta0 (1 - 2 dt)^{t/dt}; the error falls as dt.
  const double t_end = 1.0;
  const double exact = 1.0 - 0.1 * std::exp(-2.0 * t_end);
  double previous = 0.0;
  for (double dt : {0.01, 0.005, 0.0025}) {
    const double error = std::fabs(separation_at(t_end, dt) - exact);
    const double discrete = 1.0 - 0.1 * std::pow(1.0 - 2.0 * dt, t_end / dt);
    // The scheme itself, to the roundoff of 400 steps on coordinates ~5 (eps 5 400 ~ 4e-13).
    CHECK(std::fabs(separation_at(t_end, dt) - discrete) < 1e-12);
    if (previous > 0) CHECK(std::log2(previous / error) == Approx(1.0).margin(0.05));
    previous = error;
  }
}

TEST_CASE("euler: relaxes a frictional packing to the strict rule within the Coulomb cone",
          "[integrate]") {
  const Packing start = test::random_packing(32, 0.86, 7, 0.5);
  const ModelParams model;
  MinimizerOptions options;
  options.force_tol = 1e-6;
  const IntegratorFactory euler = [] { return std::make_unique<EulerIntegrator>(EulerOptions{}); };
  const MinimizeResult result = minimize(start, model, DiskSystemOptions{}, euler, options);
  INFO(to_string(result.status) << ": " << result.reason);
  REQUIRE(result.status == MinimizeStatus::converged);
  CHECK(result.residuals.rel_force < 1e-6);
  CHECK(result.residuals.rel_torque < 1e-6);
  CHECK(result.stats.rhs_evals == result.stats.steps + 1);
  const ForceEvaluation e = evaluate_forces(result.packing, model);
  const ContactLaw law = model.contact_law(result.packing.mu);
  REQUIRE(!result.packing.contacts.empty());
  for (std::size_t c = 0; c < result.packing.contacts.size(); ++c) {
    const double fn = e.contacts[c].force.fn;
    REQUIRE(fn > 0.0);
    REQUIRE(law.k_tangential * std::fabs(result.packing.contacts[c].xi) <=
            law.mu * fn * (1.0 + 1e-12));
  }
  CHECK(measure(result.packing, model).energy < measure(start, model).energy);
}

TEST_CASE("euler: a move below an ulp is lost by plain drift and kept by compensated drift",
          "[integrate]") {
  // The pair 4 ulps of x (at x ~ 5) into overlap: f_n = K delta / sigma ~ 3.6e-15
  // moves each disk by h f_n / b_n ~ 3.6e-16 per dt = 0.1 step, under half an
  // ulp (4.4e-16), so plain drift never moves them; compensated drift does,
  // and the overdamped pair separates (delta ~ delta0 e^{-2t}) to within the
  // positions' resolution.
  Packing start = pair_scene(1.0);
  test::nudge_pair_together(start, 2);
  const auto overlap = test::unit_pair_overlap;
  const double ulp = std::nextafter(5.5, 10.0) - 5.5;
  const double delta0 = overlap(start);
  REQUIRE(delta0 >= 4.0 * ulp);
  REQUIRE(0.1 * delta0 < 0.5 * ulp);  // the plain move is rounded away

  auto run = [&](bool compensated) {
    DiskSystem system(start, ModelParams{}, DiskSystemOptions{});
    EulerOptions o;
    o.compensated = compensated;
    EulerIntegrator euler(o);
    euler.initialize(system, 0.0);
    while (euler.advance(50.0).status != AdvanceStatus::limit) {
    }
    return system.packing();
  };
  const Packing plain = run(false);
  CHECK(plain.positions[0].x == start.positions[0].x);
  CHECK(plain.positions[1].x == start.positions[1].x);
  CHECK(overlap(plain) == delta0);

  const Packing kept = run(true);
  INFO("overlap at t = 50: " << overlap(kept) << ", delta0 " << delta0);
  CHECK(kept.positions[0].x > start.positions[0].x);
  CHECK(kept.positions[1].x < start.positions[1].x);
  CHECK(std::fabs(overlap(kept)) <= 2.0 * ulp);
}

TEST_CASE("euler: an unstable step is an IntegrationError and leaves a finite state",
          "[integrate]") {
  // dt = 2 is far past 2 / lambda_max ~ 0.45 on a dense packing.
  const Packing start = test::random_packing(32, 0.86, 7, 0.5);
  DiskSystem system(start, ModelParams{}, DiskSystemOptions{});
  EulerIntegrator euler(EulerOptions{2.0, 0.3});
  euler.initialize(system, 0.0);
  std::vector<Vec2> before;
  double t_before = 0.0;
  bool failed = false;
  for (int k = 0; k < 1000 && !failed; ++k) {
    try {
      before = system.packing().positions;
      t_before = euler.time();
      euler.advance(1e9);
    } catch (const IntegrationError& e) {
      failed = true;
      CHECK_THAT(std::string(e.what()), Contains("euler") && Contains("dt = 2"));
    }
  }
  REQUIRE(failed);
  CHECK(euler.time() == t_before);
  for (std::size_t i = 0; i < before.size(); ++i) {
    CHECK(system.packing().positions[i].x == before[i].x);
    CHECK(system.packing().positions[i].y == before[i].y);
  }
}

TEST_CASE("euler: bad options and an inertial system are rejected", "[integrate]") {
  const double dt = GENERATE(0.0, -0.05, std::nan(""), INFINITY);
  EulerOptions o;
  o.dt = dt;
  CHECK_THROWS_WITH(o.validate(), Contains("euler.dt"));
  CHECK_THROWS_AS(EulerIntegrator(o), ConfigError);
  DiskSystemOptions inertial;
  inertial.dynamics = Dynamics::inertial;
  DiskSystem system(test::random_packing(8, 0.8, 1, 0.1), ModelParams{}, inertial);
  EulerIntegrator euler(EulerOptions{});
  CHECK_THROWS_AS(euler.initialize(system, 0.0), ConfigError);
}
