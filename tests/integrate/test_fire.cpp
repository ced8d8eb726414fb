// The FIRE 2.0 backend: step-by-step agreement with an independent
// transcription of Guenole et al. (2020) Algorithm 2 on a frictionless
// packing, relaxation of random packings to the strict rule with Coulomb on
// every contact (and far fewer force evaluations than the verlet backend),
// divergence reported as an error with a finite state, bad options and the
// backend registry.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/integrate/fire_integrator.hpp"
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

IntegratorFactory fire_factory(const FireOptions& options = {}) {
  return [options] { return std::make_unique<FireIntegrator>(options); };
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

/// FIRE 2.0 as printed (Guenole et al. 2020, Algorithm 2, semi-implicit
/// Euler, half step back), for frictionless disks of mass m, with forces from
/// evaluate_forces on contacts re-derived from the geometry (sync_contacts).
/// Written independently of FireIntegrator, in the paper's order.
struct ReferenceFire {
  FireOptions o;
  double m = 1.0;
  Packing p;  // positions are the state x
  std::vector<Vec2> v, f;
  double dt = 0.0, alpha = 0.0, last_h = 0.0;
  long n_pos = 0, n_neg = 0, iteration = 0, resets = 0;

  ReferenceFire(const Packing& start, const FireOptions& options) : o(options), p(start) {
    v.assign(p.size(), Vec2{});
    dt = o.dt;
    alpha = o.alpha0;
    forces();
  }
  void forces() {
    sync_contacts(p);
    f = evaluate_forces(p, ModelParams{}).forces;
  }
  void iterate() {
    if (iteration > 0) {
      double power = 0.0;
      for (std::size_t i = 0; i < v.size(); ++i) power += dot(f[i], v[i]);
      if (power > 0.0) {
        ++n_pos;
        n_neg = 0;
        if (n_pos > o.n_delay) {
          dt = std::min(dt * o.f_inc, o.dt_max);
          alpha *= o.f_alpha;
        }
      } else {
        n_pos = 0;
        ++n_neg;
        if (!(o.initial_delay && iteration < o.n_delay)) {
          if (dt * o.f_dec >= o.dt_min) dt *= o.f_dec;
          alpha = o.alpha0;
        }
        for (std::size_t i = 0; i < v.size(); ++i) {
          p.positions[i] = p.box.wrap(p.positions[i] - 0.5 * last_h * v[i]);
          v[i] = Vec2{};
        }
        forces();
        ++resets;
      }
    }
    // MD step: v += dt F / m, mix, x += dt v.
    double vv = 0.0, ff = 0.0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      v[i] += (dt / m) * f[i];
      vv += m * norm2(v[i]);
      ff += norm2(f[i]) / m;
    }
    for (std::size_t i = 0; i < v.size(); ++i) {
      v[i] = (1.0 - alpha) * v[i] + (alpha * std::sqrt(vv / ff) / m) * f[i];
      p.positions[i] = p.box.wrap(p.positions[i] + dt * v[i]);
    }
    last_h = dt;
    forces();
    ++iteration;
  }
};

}  // namespace

TEST_CASE("fire: follows FIRE 2.0 (Algorithm 2) step by step on a frictionless packing",
          "[integrate][fire]") {
  // 400 iterations from a random start take in the delay, the growth of dt
  // up to dt_max, and several P <= 0 resets (each checked below).
  const Packing start = test::random_packing(32, 0.86, 1, 0.0);
  const FireOptions options;
  ReferenceFire reference(start, options);
  DiskSystem system(start, ModelParams{}, inertial_options());
  FireIntegrator fire(options);
  fire.initialize(system, 0.0);
  double largest_dt = 0.0;
  for (int k = 0; k < 400; ++k) {
    fire.advance(1e9);
    reference.iterate();
    largest_dt = std::max(largest_dt, reference.dt);
    INFO("iteration " << k);
    // The same operations in a different code path: agreement to rounding,
    // amplified over 400 steps; 1e-10 is far below any overlap that matters.
    const Packing& p = system.packing();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec2 d = p.box.separation(p.positions[i], reference.p.positions[i]);
      REQUIRE_THAT(d.x, WithinAbs(0.0, 1e-10));
      REQUIRE_THAT(d.y, WithinAbs(0.0, 1e-10));
      REQUIRE_THAT(system.velocities()[i].x, WithinAbs(reference.v[i].x, 1e-10));
      REQUIRE_THAT(system.velocities()[i].y, WithinAbs(reference.v[i].y, 1e-10));
    }
    REQUIRE(fire.uphill_resets() == reference.resets);
    REQUIRE_THAT(fire.dt(), WithinRel(reference.dt, 1e-12));
    REQUIRE_THAT(fire.alpha(), WithinRel(reference.alpha, 1e-12));
    if (k < options.n_delay) REQUIRE(fire.dt() == options.dt);  // the initial delay
  }
  CHECK(fire.uphill_resets() >= 2);
  CHECK(largest_dt == options.dt_max);
  const SolverStats s = fire.stats();
  CHECK(s.steps == 400);
  CHECK(s.failed_steps == fire.uphill_resets());
  // One evaluation per step, one per half step back, one at initialize().
  CHECK(s.rhs_evals == s.steps + fire.uphill_resets() + 1);
}

TEST_CASE("fire: relaxes random packings to the strict rule, Coulomb on every contact",
          "[integrate][fire]") {
  const int n = GENERATE(32, 128);
  const double mu = GENERATE(0.0, 0.5);
  INFO("N = " << n << ", mu = " << mu);
  const Packing start = test::random_packing(n, 0.86, 1, mu);
  const ModelParams model;
  MinimizerOptions options;
  options.rule = StopRule::strict;
  options.force_tol = 1e-6;
  const MinimizeResult result = minimize(start, model, inertial_options(), fire_factory(), options);
  INFO(to_string(result.status) << ": " << result.reason);
  REQUIRE(result.status == MinimizeStatus::converged);
  CHECK(result.residuals.rel_force < 1e-6);
  CHECK(result.residuals.rel_torque < 1e-6);
  // The strict rule in the inertial model: at rest on the force scale too.
  const double v_scale = 1e-6 * result.residuals.mean_normal_force;
  CHECK(result.residuals.max_kinetic < 0.5 * v_scale * v_scale);

  const ForceEvaluation e = evaluate_forces(result.packing, model);
  const ContactLaw law = model.contact_law(mu);
  REQUIRE(!result.packing.contacts.empty());
  for (std::size_t c = 0; c < result.packing.contacts.size(); ++c) {
    const double fn = e.contacts[c].force.fn;
    REQUIRE(fn > 0.0);  // contacts follow the geometry: every one overlaps
    // mu f_n / Kt * Kt rounds within a few ulp of mu f_n.
    REQUIRE(law.k_tangential * std::fabs(result.packing.contacts[c].xi) <=
            law.mu * fn * (1.0 + 1e-12));
  }
  CHECK(measure(result.packing, model).energy < measure(start, model).energy);

  // The same start with the verlet backend (damped dynamics, b_n = 1,
  // dt = 0.05). Measured on these four scenes: fire 267-878 force
  // evaluations, verlet 7.9k-72.5k, ratios 30-94; 10x leaves a wide margin.
  const MinimizeResult verlet = minimize(
      start, model, inertial_options(),
      [] { return std::make_unique<VerletIntegrator>(VerletOptions{}); }, options);
  REQUIRE(verlet.status == MinimizeStatus::converged);
  INFO("force evaluations: fire " << result.stats.rhs_evals << ", verlet "
                                  << verlet.stats.rhs_evals);
  CHECK(10 * result.stats.rhs_evals < verlet.stats.rhs_evals);
}

namespace {

/// A backend with its contact sums hidden: the minimizer then forms every
/// residual from the packing itself, as it did before the sums existed.
class WithoutSums final : public Integrator {
 public:
  explicit WithoutSums(std::unique_ptr<Integrator> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return inner_->name(); }
  void initialize(DiskSystem& s, double t0) override { inner_->initialize(s, t0); }
  AdvanceResult advance(double t_limit) override { return inner_->advance(t_limit); }
  double time() const override { return inner_->time(); }
  SolverStats stats() const override { return inner_->stats(); }

 private:
  std::unique_ptr<Integrator> inner_;
};

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::unique_ptr<Integrator> fixed_step_backend(const std::string& name) {
  if (name == "fire") return std::make_unique<FireIntegrator>(FireOptions{});
  return std::make_unique<VerletIntegrator>(VerletOptions{});
}

}  // namespace

TEST_CASE("fire and verlet: contact sums are a fresh pass's; skipping residuals changes no bit",
          "[integrate][fire][verlet]") {
  const std::string backend = GENERATE("fire", "verlet");
  const double mu = GENERATE(0.0, 0.1, 3.0);
  const StopRule rule = GENERATE(StopRule::strict, StopRule::paper);
  INFO(backend << ", mu = " << mu << ", rule " << to_string(rule));
  const Packing start = test::random_packing(32, 0.86, 3, mu);
  const ModelParams model;

  // Step by step: the sums the backend publishes give the residuals a fresh
  // pass over the published packing gives, to the bit.
  DiskSystem system(start, model, inertial_options());
  std::unique_ptr<Integrator> integrator = fixed_step_backend(backend);
  integrator->initialize(system, 0.0);
  ResidualMonitor with, without;
  for (int step = 0; step < 300; ++step) {
    REQUIRE(integrator->published_sums() != nullptr);
    const Residuals a = with(system, integrator->published_sums());
    const Residuals b = without(system);
    REQUIRE(same_bits(a.energy_per_disk, b.energy_per_disk));
    REQUIRE(same_bits(a.max_force, b.max_force));
    REQUIRE(same_bits(a.max_torque, b.max_torque));
    REQUIRE(same_bits(a.mean_normal_force, b.mean_normal_force));
    REQUIRE(same_bits(a.max_kinetic, b.max_kinetic));
    REQUIRE(same_bits(a.max_coulomb_excess, b.max_coulomb_excess));
    integrator->advance(1e9);
  }

  // Whole minimizations: the one that skips the residuals of states that
  // cannot stop ends on the same step with the same packing.
  MinimizerOptions options;
  options.rule = rule;
  const MinimizeResult fast = minimize(start, model, inertial_options(),
                                       [&] { return fixed_step_backend(backend); }, options);
  const MinimizeResult full = minimize(
      start, model, inertial_options(),
      [&] { return std::make_unique<WithoutSums>(fixed_step_backend(backend)); }, options);
  INFO(to_string(fast.status) << ": " << fast.reason);
  REQUIRE(fast.status == full.status);
  REQUIRE(fast.stats.steps == full.stats.steps);
  REQUIRE(fast.stats.rhs_evals == full.stats.rhs_evals);
  REQUIRE(fast.packing.positions.size() == full.packing.positions.size());
  for (std::size_t i = 0; i < fast.packing.positions.size(); ++i) {
    REQUIRE(same_bits(fast.packing.positions[i].x, full.packing.positions[i].x));
    REQUIRE(same_bits(fast.packing.positions[i].y, full.packing.positions[i].y));
  }
  REQUIRE(fast.packing.contacts.size() == full.packing.contacts.size());
  for (std::size_t c = 0; c < fast.packing.contacts.size(); ++c)
    REQUIRE(same_bits(fast.packing.contacts[c].xi, full.packing.contacts[c].xi));
}

TEST_CASE("fire: dt_max far above the stability limit is held near it by the P <= 0 resets",
          "[integrate][fire]") {
  // Semi-implicit Euler goes unstable once dt exceeds 2/sqrt(lambda_max)
  // (~0.9); the unstable mode then turns P negative within a step or two and
  // the reset halves dt. Measured with dt_max = 1e3: the largest dt was
  // 0.68-0.91 on the N = 32 and 128 scenes, which all converged (at 1.4-7x
  // the force evaluations of dt_max = 0.5). The bound allows dt to grow by
  // f_inc = 1.1 for two steps past 0.9 before the resets catch it.
  const double mu = GENERATE(0.0, 0.5);
  const Packing start = test::random_packing(32, 0.86, 1, mu);
  FireOptions options;
  options.dt_max = 1e3;
  DiskSystem system(start, ModelParams{}, inertial_options());
  FireIntegrator fire(options);
  fire.initialize(system, 0.0);
  double largest_dt = 0.0;
  for (int k = 0; k < 2000; ++k) {
    fire.advance(1e9);
    largest_dt = std::max(largest_dt, fire.dt());
  }
  CHECK(fire.uphill_resets() > 0);
  CHECK(largest_dt < 0.9 * 1.1 * 1.1);
  CHECK(all_finite(system.packing()));
  const MinimizeResult result =
      minimize(start, ModelParams{}, inertial_options(), fire_factory(options), {});
  INFO(to_string(result.status) << ": " << result.reason);
  CHECK(result.status == MinimizeStatus::converged);
}

TEST_CASE("fire: an unstable step is an IntegrationError and leaves a finite state",
          "[integrate][fire]") {
  // dt = dt_max = 5: omega_max dt ~ 10, far past 2, from the first step on.
  // The P <= 0 resets cannot help: during the initial delay they do not
  // shrink dt, and each step amplifies the stiff modes ~100-fold.
  const Packing start = test::random_packing(32, 0.86, 1, 0.5);
  FireOptions absurd;
  absurd.dt = 5.0;
  absurd.dt_max = 5.0;

  SECTION("through minimize: solver_error naming the backend, no NaN in the result") {
    const MinimizeResult result =
        minimize(start, ModelParams{}, inertial_options(), fire_factory(absurd), {});
    CHECK(result.status == MinimizeStatus::solver_error);
    CHECK_THAT(result.reason, Contains("fire") && Contains("dt_max = 5"));
    CHECK(all_finite(result.packing));
    CHECK(std::isfinite(result.residuals.energy_per_disk));
    CHECK(std::isfinite(result.residuals.max_kinetic));
  }
  SECTION("directly: the system keeps the last published state") {
    const bool balanced = GENERATE(false, true);
    Packing initial = start;
    if (balanced) {
      MinimizerOptions loose;
      loose.force_tol = 1e-3;
      const MinimizeResult relaxed =
          minimize(start, ModelParams{}, inertial_options(), fire_factory(), loose);
      REQUIRE(relaxed.status == MinimizeStatus::converged);
      initial = relaxed.packing;
    }
    DiskSystem system(initial, ModelParams{}, inertial_options());
    FireIntegrator fire(absurd);
    fire.initialize(system, 0.0);
    std::vector<Vec2> before = system.packing().positions;
    double t_before = fire.time();
    std::int64_t steps_before = 0;
    bool failed = false;
    for (int k = 0; k < 1000 && !failed; ++k) {
      try {
        before = system.packing().positions;
        t_before = fire.time();
        steps_before = fire.stats().steps;
        fire.advance(1e9);
      } catch (const IntegrationError& e) {
        failed = true;
        const std::string step = "step " + std::to_string(steps_before + 1);
        CHECK_THAT(std::string(e.what()), Contains("fire") && Contains(step));
      }
    }
    REQUIRE(failed);
    if (balanced) CHECK(steps_before > 1);  // the instability grew from small residuals
    CHECK(fire.time() == t_before);
    CHECK(fire.stats().steps == steps_before);
    CHECK(all_finite(system.packing()));
    for (std::size_t i = 0; i < before.size(); ++i) {
      CHECK(system.packing().positions[i].x == before[i].x);
      CHECK(system.packing().positions[i].y == before[i].y);
    }
  }
}

TEST_CASE("fire: consecutive P <= 0 steps beyond n_p_negative_max abort the run",
          "[integrate][fire]") {
  // A released overlapping pair flies apart; once separated F = 0, so every
  // later step has P = 0: reset, v = 0, and the kick adds nothing. (The
  // minimizer would stop earlier on U/N < energy_floor; here the integrator
  // is driven directly.)
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {{5.45, 5.0}, {4.55, 5.0}};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = GENERATE(0.0, 0.5);
  sync_contacts(p);
  REQUIRE(p.contacts.size() == 1);
  DiskSystem system(p, ModelParams{}, inertial_options());
  FireOptions options;
  options.n_p_negative_max = 5;
  FireIntegrator fire(options);
  fire.initialize(system, 0.0);
  std::string message;
  int steps = 0;
  for (; steps < 1000 && message.empty(); ++steps) {
    try {
      fire.advance(1e9);
    } catch (const IntegrationError& e) {
      message = e.what();
    }
  }
  INFO(message);
  CHECK_THAT(message, Contains("fire") && Contains("n_p_negative_max = 5"));
  CHECK(system.contacts().empty());
  CHECK(all_finite(system.packing()));
}

TEST_CASE("fire: starts from rest, and its last step lands on t_limit", "[integrate][fire]") {
  const Packing start = test::random_packing(32, 0.86, 1, 0.5);
  DiskSystem system(start, ModelParams{}, inertial_options());
  std::vector<Vec2> v(start.size(), Vec2{0.3, -0.2});
  system.set_velocities(v, std::vector<double>(start.size(), 1.0));
  FireIntegrator fire(FireOptions{});
  fire.initialize(system, 1.0);
  for (std::size_t i = 0; i < start.size(); ++i) {
    REQUIRE(system.velocities()[i].x == 0.0);
    REQUIRE(system.velocities()[i].y == 0.0);
    REQUIRE(system.spins()[i] == 0.0);
  }
  // Within the initial delay dt stays 0.05: two full steps, then 0.02.
  CHECK(fire.advance(1.12).status == AdvanceStatus::step);
  CHECK(fire.advance(1.12).status == AdvanceStatus::step);
  const AdvanceResult last = fire.advance(1.12);
  CHECK(last.status == AdvanceStatus::limit);
  CHECK(last.t == 1.12);
  CHECK(fire.time() == 1.12);
  CHECK(fire.advance(1.12).status == AdvanceStatus::limit);  // nothing left to do
  CHECK(fire.stats().steps == 3);
}

TEST_CASE("fire: bad options are rejected with the field named", "[integrate][fire]") {
  auto rejects = [](const FireOptions& o, const std::string& field) {
    CHECK_THROWS_AS(o.validate(), ConfigError);
    CHECK_THROWS_WITH(o.validate(), Contains(field));
    CHECK_THROWS_AS(FireIntegrator(o), ConfigError);
    BackendOptions backend;
    backend.name = "fire";
    backend.fire = o;
    CHECK_THROWS_WITH(make_integrator_factory(backend), Contains(field));
  };
  const double nan = std::nan("");
  SECTION("dt") {
    const double dt = GENERATE_COPY(0.0, -0.05, nan, INFINITY);
    FireOptions o;
    o.dt = dt;
    rejects(o, "fire.dt ");
  }
  SECTION("dt_max") {
    const double dt_max = GENERATE_COPY(0.01, nan, INFINITY);  // 0.01 < dt = 0.05
    FireOptions o;
    o.dt_max = dt_max;
    rejects(o, "fire.dt_max");
  }
  SECTION("dt_min") {
    const double dt_min = GENERATE_COPY(0.0, -1e-4, 0.1, nan);  // 0.1 > dt = 0.05
    FireOptions o;
    o.dt_min = dt_min;
    rejects(o, "fire.dt_min");
  }
  SECTION("n_delay") {
    FireOptions o;
    o.n_delay = -1;
    rejects(o, "fire.n_delay");
  }
  SECTION("alpha0") {
    const double alpha0 = GENERATE_COPY(-0.1, 1.0, nan);
    FireOptions o;
    o.alpha0 = alpha0;
    rejects(o, "fire.alpha0");
  }
  SECTION("f_alpha") {
    const double f_alpha = GENERATE_COPY(0.0, 1.5, nan);
    FireOptions o;
    o.f_alpha = f_alpha;
    rejects(o, "fire.f_alpha");
  }
  SECTION("f_inc") {
    const double f_inc = GENERATE_COPY(0.9, nan, INFINITY);
    FireOptions o;
    o.f_inc = f_inc;
    rejects(o, "fire.f_inc");
  }
  SECTION("f_dec") {
    const double f_dec = GENERATE_COPY(0.0, 1.0, nan);
    FireOptions o;
    o.f_dec = f_dec;
    rejects(o, "fire.f_dec");
  }
  SECTION("n_p_negative_max") {
    FireOptions o;
    o.n_p_negative_max = 0;
    rejects(o, "fire.n_p_negative_max");
  }
  SECTION("skin") {
    const double skin = GENERATE_COPY(0.0, -1.0, nan);
    FireOptions o;
    o.skin = skin;
    rejects(o, "fire.skin");
  }
  SECTION("the overdamped model, drives, advance before initialize") {
    const Packing p = test::random_packing(32, 0.86, 1, 0.5);
    DiskSystem overdamped(p, ModelParams{}, DiskSystemOptions{});
    FireIntegrator fire(FireOptions{});
    CHECK_THROWS_AS(fire.initialize(overdamped, 0.0), ConfigError);
    CHECK_THROWS_WITH(fire.initialize(overdamped, 0.0), Contains("inertial"));
    DiskSystemOptions driven = inertial_options();
    driven.drives.push_back(Drive{0, [](double) { return Vec2{1.0, 0.0}; }, nullptr});
    DiskSystem with_drive(p, ModelParams{}, driven);
    CHECK_THROWS_WITH(fire.initialize(with_drive, 0.0), Contains("drives"));
    FireIntegrator fresh(FireOptions{});
    CHECK_THROWS_AS(fresh.advance(1.0), IntegrationError);
  }
}

TEST_CASE("fire: registered as a backend on the inertial model", "[integrate][fire]") {
  const auto names = backend_names();
  CHECK(std::find(names.begin(), names.end(), "fire") != names.end());
  BackendOptions backend;
  backend.name = "fire";
  CHECK(dynamics_of(backend) == Dynamics::inertial);
  const DiskSystemOptions system = system_options_for(backend);
  CHECK(system.dynamics == Dynamics::inertial);
  CHECK(system.stretch_margin == 0.0);  // it resets onto the cone itself
  const auto integrator = make_integrator_factory(backend)();
  CHECK(integrator->name() == "fire");
  const MinimizeResult result = minimize(test::random_packing(32, 0.86, 1, 0.5), ModelParams{},
                                         system, make_integrator_factory(backend), {});
  CHECK(result.status == MinimizeStatus::converged);
}
