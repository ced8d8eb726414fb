// erk-bdf (integrate/hybrid_integrator): ERK while the flow makes progress
// and ERK's step is set by accuracy, BDF once the flow has stalled or turned
// stiff. The stall rule is checked at its two extremes (a rule that never
// sees progress switches after exactly one window; one that sees any
// decrease as progress never switches), the stiffness rule against the
// stability interval of the table, the handover keeps the trajectory (same
// endpoint as pure ERK) and the statistics add up.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "jamode/analysis/compare.hpp"
#include "jamode/core/error.hpp"
#include "jamode/integrate/hybrid_integrator.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "support.hpp"

using namespace jamode;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Advances until the strict rule (force_tol 1e-6, no roundoff issue at
/// these force levels) holds; returns the number of advance() calls.
long relax(Integrator& integrator, DiskSystem& system, long max_calls = 2'000'000) {
  for (long k = 0; k < max_calls; ++k) {
    const Residuals r = residuals_of(system);
    if (r.mean_normal_force > 0 && r.rel_force < 1e-6 && r.rel_torque < 1e-6) return k;
    integrator.advance(kInf);
  }
  return -1;
}

ArkodeOptions erk_options() {
  ArkodeOptions o;
  o.atol = 1e-10;
  return o;
}

CvodeOptions bdf_options() {
  CvodeOptions o;
  o.atol = 1e-10;
  return o;
}

}  // namespace

TEST_CASE("erk-bdf: a rule that never sees progress switches after exactly one window",
          "[integrate][hybrid]") {
  const Packing start = test::random_packing(32, 0.86, 5, 0.1);
  HybridOptions rule;
  rule.window = 50;
  rule.decay = 1e-300;                                    // no window ever falls that far
  rule.max_events = std::numeric_limits<std::int64_t>::max();  // never "eventful"
  rule.stiff_window = 0;  // the stall rule alone
  DiskSystem hybrid_system(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator hybrid(erk_options(), bdf_options(), rule);
  hybrid.initialize(hybrid_system, 0.0);

  // The same ERK alone, for its time after `window` accepted steps.
  DiskSystem erk_system(start, ModelParams{}, DiskSystemOptions{});
  ArkodeIntegrator erk(erk_options());
  erk.initialize(erk_system, 0.0);
  long accepted = 0;
  while (accepted < rule.window)
    if (erk.advance(kInf).status == AdvanceStatus::step) ++accepted;

  long calls = 0;
  while (!hybrid.switched() && calls < 100000) {
    hybrid.advance(kInf);
    ++calls;
  }
  REQUIRE(hybrid.switched());
  CHECK(hybrid.switch_reason() == "stalled");
  CHECK(hybrid.switch_time() == erk.time());  // same steps, same bits
  CHECK(hybrid.time() == hybrid.switch_time());
  // BDF takes it from there to mechanical stability.
  REQUIRE(relax(hybrid, hybrid_system) >= 0);
  const SolverStats s = hybrid.stats();
  CHECK(s.steps > rule.window);
  CHECK(s.lin_setups > 0);  // BDF's Newton iterations did run
  CHECK(s.jac_evals > 0);
}

TEST_CASE("erk-bdf: a rule that counts any decrease as progress stays on ERK",
          "[integrate][hybrid]") {
  const Packing start = test::random_packing(32, 0.86, 6, 0.1);
  HybridOptions rule;
  rule.window = 50;
  rule.decay = 1.0 - 1e-15;
  rule.stiff_window = 0;  // the stall rule alone
  DiskSystem system(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator hybrid(erk_options(), bdf_options(), rule);
  hybrid.initialize(system, 0.0);
  REQUIRE(relax(hybrid, system) >= 0);
  CHECK_FALSE(hybrid.switched());
  const SolverStats s = hybrid.stats();
  CHECK(s.lin_setups == 0);
  CHECK(s.jac_evals == 0);
}

TEST_CASE("erk-bdf: the handover keeps the trajectory - same endpoint as ERK alone",
          "[integrate][hybrid]") {
  const Packing start = test::random_packing(32, 0.86, 7, 0.1);
  HybridOptions rule;
  rule.window = 100;
  rule.decay = 1e-300;  // switch early, in the eventful transient
  rule.max_events = std::numeric_limits<std::int64_t>::max();
  rule.stiff_window = 0;  // at the stall check, not a stiffness check
  DiskSystem a(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator hybrid(erk_options(), bdf_options(), rule);
  hybrid.initialize(a, 0.0);
  REQUIRE(relax(hybrid, a) >= 0);
  REQUIRE(hybrid.switched());

  DiskSystem b(start, ModelParams{}, DiskSystemOptions{});
  ArkodeIntegrator erk(erk_options());
  erk.initialize(b, 0.0);
  REQUIRE(relax(erk, b) >= 0);

  const PackingComparison c = compare_packings(a.packing(), b.packing());
  INFO("Delta r " << c.delta_r);
  CHECK(c.same_network);
  // Both follow the same flow to atol = 1e-10; their endpoints differ by the
  // accumulated integration error and by where along the last approach each
  // met the rule (relative residual 1e-6 of f_n ~ 1e-2 with K = 1).
  CHECK(c.delta_r < 1e-6);
}

TEST_CASE("erk-bdf: a stiff flow is handed to BDF - at the same endpoint as ERK alone",
          "[integrate][hybrid]") {
  // A dense random packing relaxing to a jammed state: near the end the
  // force balance converges along the softest mode while the stiffest holds
  // ERK at its stability limit. The stall rule is disabled (any decrease is
  // progress) and events never block, so only the stiffness rule can switch.
  const Packing start = test::random_packing(32, 0.86, 8, 0.1);
  HybridOptions rule;
  rule.decay = 1.0 - 1e-15;
  rule.max_events = std::numeric_limits<std::int64_t>::max();
  DiskSystem a(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator hybrid(erk_options(), bdf_options(), rule);
  hybrid.initialize(a, 0.0);
  REQUIRE(relax(hybrid, a) >= 0);
  REQUIRE(hybrid.switched());
  CHECK(hybrid.switch_reason() == "stiff");

  // With the threshold out of reach (10 stability intervals) it stays on ERK.
  rule.stiff_fraction = 10.0;
  DiskSystem b(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator erk_only(erk_options(), bdf_options(), rule);
  erk_only.initialize(b, 0.0);
  REQUIRE(relax(erk_only, b) >= 0);
  CHECK_FALSE(erk_only.switched());
  CHECK(hybrid.stats().steps < erk_only.stats().steps);

  const PackingComparison c = compare_packings(a.packing(), b.packing());
  INFO("Delta r " << c.delta_r);
  CHECK(c.same_network);
  CHECK(c.delta_r < 1e-6);
}

TEST_CASE("erk-bdf: an eventful BDF phase hands back to ERK - same endpoint as ERK alone",
          "[integrate][hybrid]") {
  // The stall rule switches in the eventful transient (as in the handover
  // test above); a return window of 5 BDF steps with one event hands back.
  const Packing start = test::random_packing(32, 0.86, 7, 0.1);
  HybridOptions rule;
  rule.window = 100;
  rule.decay = 1e-300;
  rule.max_events = std::numeric_limits<std::int64_t>::max();
  rule.return_events = 0;
  rule.stiff_window = 0;
  rule.return_window = 5;
  DiskSystem a(start, ModelParams{}, DiskSystemOptions{});
  HybridIntegrator hybrid(erk_options(), bdf_options(), rule);
  hybrid.initialize(a, 0.0);
  REQUIRE(relax(hybrid, a) >= 0);
  CHECK(hybrid.switches_to_bdf() >= 1);
  CHECK(hybrid.returns_to_erk() >= 1);
  CHECK(hybrid.returns_to_erk() <= hybrid.switches_to_bdf());
  const SolverStats s = hybrid.stats();
  CHECK(s.lin_setups > 0);

  DiskSystem b(start, ModelParams{}, DiskSystemOptions{});
  ArkodeIntegrator erk(erk_options());
  erk.initialize(b, 0.0);
  REQUIRE(relax(erk, b) >= 0);
  const PackingComparison c = compare_packings(a.packing(), b.packing());
  INFO("Delta r " << c.delta_r);
  CHECK(c.same_network);
  CHECK(c.delta_r < 1e-6);
  // The phases' own counters add up: more steps than ERK alone would need
  // only by what BDF and the restarts cost, and every phase is counted.
  CHECK(s.steps > 0);
  CHECK(s.rhs_evals == a.rhs_evaluations());
}

TEST_CASE("Real stability intervals of explicit tables", "[integrate][hybrid]") {
  // R(z) = sum_k z^k / k! for explicit methods of order p = s <= 4 (Heun,
  // Bogacki-Shampine's 3rd-order solution); Dormand-Prince's 7-stage R has
  // the known interval 3.31.
  CHECK_THAT(real_stability_boundary("ARKODE_HEUN_EULER_2_1_2"), Catch::Matchers::WithinAbs(2.0, 2e-3));
  CHECK_THAT(real_stability_boundary("ARKODE_BOGACKI_SHAMPINE_4_2_3"),
             Catch::Matchers::WithinAbs(2.5127, 2e-3));
  CHECK_THAT(real_stability_boundary("ARKODE_DORMAND_PRINCE_7_4_5"),
             Catch::Matchers::WithinAbs(3.3066, 2e-3));
  CHECK_THROWS_AS(real_stability_boundary("ARKODE_NO_SUCH_TABLE"), ConfigError);
}

TEST_CASE("erk-bdf: bad switch options are rejected with the field named",
          "[integrate][hybrid]") {
  HybridOptions o;
  o.window = 0;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("window"));
  o = HybridOptions{};
  o.decay = 1.0;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("decay"));
  o = HybridOptions{};
  o.max_events = -1;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("max_events"));
  o = HybridOptions{};
  o.stiff_window = -1;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("stiffness window"));
  o = HybridOptions{};
  o.return_window = -1;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("return window"));
  o = HybridOptions{};
  o.stiff_fraction = 0.0;
  CHECK_THROWS_WITH(HybridIntegrator(erk_options(), bdf_options(), o),
                    Catch::Matchers::Contains("stiffness fraction"));
  DiskSystemOptions inertial;
  inertial.dynamics = Dynamics::inertial;
  DiskSystem system(test::random_packing(8, 0.8, 1, 0.1), ModelParams{}, inertial);
  HybridIntegrator h(erk_options(), bdf_options(), HybridOptions{});
  CHECK_THROWS_AS(h.initialize(system, 0.0), ConfigError);
}

TEST_CASE("set_tolerances reaches every adaptive backend", "[integrate][hybrid]") {
  BackendOptions b;
  b.set_tolerances(3e-11, 1e-9);
  CHECK(b.arkode.atol == 3e-11);
  CHECK(b.cvode.atol == 3e-11);
  CHECK(b.arkode.rtol == 1e-9);
  CHECK(b.cvode.rtol == 1e-9);
  CHECK(b.name == "erk-bdf");
  CHECK(b.atol() == 3e-11);
}

TEST_CASE("set_klu_ordering reaches both implicit solvers - and rejects unknown names",
          "[integrate]") {
  BackendOptions b;
  b.set_klu_ordering("colamd");
  CHECK(b.cvode.ordering == KluOrdering::colamd);
  CHECK(b.arkode.klu_ordering == 1);
  b.set_klu_ordering("natural");
  CHECK(b.cvode.ordering == KluOrdering::natural);
  CHECK(b.arkode.klu_ordering == 2);
  CHECK_THROWS_AS(b.set_klu_ordering("metis"), ConfigError);
}
