// Analytic two-disk scenes for the event machinery (DESIGN "Events"), run
// over every backend:
//   1. two overlapping disks relaxing apart (closed-form overdamped decay),
//      and the same pair with one disk pulled away, which breaks the contact
//      at a closed-form time;
//   2. two disks driven together: contact creation at t* = (r0 - sigma)/v_rel;
//   3. a pair under an imposed tangential motion: xi = w t while sticking,
//      stick -> slip at Kt |xi| = mu f_n, sliding on the cone, re-sticking
//      when the motion reverses, and xi then decreasing at the new rate.
// Each scene also checks the solver statistics it must have produced.
//
// Conventions (SPEC 3, contact_law.hpp): d = r_i - r_j, n = d / r, t = perp(n),
// f_n = K (1 - r/sigma_ij) on i along +n, w = (v_i - v_j).t - (r/2)(omega_i + omega_j).
// Units: K = b_n = 1, Kt = 1/3.
//
// Where the event-time tolerances come from. A root of g is located to
// tau = 100 U (|t| + |h|) (SUNDIALS.md 1.3), U the unit roundoff. On top of
// that the state is only accurate to the integration error, about atol per
// component, which moves the root by atol / |dg/dt| (g in length units).
// Event-time tolerances are 10 x the sum of the two.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "jamode/core/error.hpp"
#include "test_engine_support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();  // 2 U

/// Root-location tolerance of SUNDIALS at time t with steps up to h: 100 U (|t| + |h|).
double root_tolerance(double t, double h) { return 100.0 * 0.5 * kEps * (std::fabs(t) + h); }

// ---------------------------------------------------------------- scene 1

// A large disk (sigma 1.4) and a small one (1.0): sigma_ij = 1.2, along a
// line of centres tilted by 0.3 rad so no component is special.
constexpr double kRelaxAngle = 0.3;
constexpr double kRelaxSigma = 1.2;
constexpr double kPullSpeed = 0.02;  // u, speed of the driven disk away from the other

Vec2 relax_normal() { return {std::cos(kRelaxAngle), std::sin(kRelaxAngle)}; }
Vec2 pull_away(double /*t*/) { return -kPullSpeed * relax_normal(); }

// ---------------------------------------------------------------- scene 2

constexpr double kApproachSpeed = 0.1;  // each disk, so v_rel = 0.2
constexpr double kApproachAngle = -1.1;
Vec2 approach_normal() { return {std::cos(kApproachAngle), std::sin(kApproachAngle)}; }
Vec2 approach_i(double /*t*/) { return -kApproachSpeed * approach_normal(); }
Vec2 approach_j(double /*t*/) { return kApproachSpeed * approach_normal(); }

// ---------------------------------------------------------------- scene 3

// Two small disks (sigma_ij = 1) held at r0 = 0.99: f_n = 0.01, and with
// mu = 0.5, Kt = 1/3 the cone is at xi_c = mu f_n / Kt = 0.015. The imposed
// slip rate is +w0 until t_rev and -w0 after it.
constexpr double kSlipR0 = 0.99;
constexpr double kSlipMu = 0.5;
constexpr double kSlipRate = 0.01;  // w0
constexpr double kReverse = 3.0;    // t_rev

double imposed_slip_rate(double t) { return t < kReverse ? kSlipRate : -kSlipRate; }
Vec2 at_rest(double /*t*/) { return {}; }
// Spin variant: both disks fixed, i spinning; w = -(r/2) omega_i.
double spin_i(double t) { return -(2.0 / kSlipR0) * imposed_slip_rate(t); }
// Orbit variant: j fixed, i carried around j on the circle r = r0 at the
// tangential speed w(t); its polar angle is the integral of w / r0.
Vec2 orbit_i(double t) {
  const double phi = (kSlipRate / kSlipR0) * (t < kReverse ? t : 2.0 * kReverse - t);
  return imposed_slip_rate(t) * Vec2{-std::sin(phi), std::cos(phi)};
}

bool same_counts(const EventCounts& a, const EventCounts& b) {
  return a.creation == b.creation && a.breakage == b.breakage &&
         a.stick_to_slip == b.stick_to_slip && a.slip_to_stick == b.slip_to_stick &&
         a.neighbour_rebuilds == b.neighbour_rebuilds && a.chatter_holds == b.chatter_holds;
}

}  // namespace

TEST_CASE("two overlapping disks relax apart as delta0 exp(-2 K t / (b_n sigma))",
          "[engine][events]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  const double mu = GENERATE(0.0, 0.5);
  CAPTURE(backend, mu);
  // Overdamped, both disks free: v_i = f_n n / b_n = -v_j, so
  // dr/dt = n.(v_i - v_j) = 2 f_n / b_n = (2K / b_n)(1 - r/sigma), i.e.
  // delta = sigma - r obeys d delta/dt = -(2K / (b_n sigma)) delta. xi = 0 stays
  // 0: the relative velocity is along n, so w = 0 and there is no torque.
  // The contact never breaks (r -> sigma only as t -> infinity).
  const double delta0 = 0.05;
  const Vec2 centre{5.0, 5.0};
  const Vec2 r_i0 = centre + 0.5 * (kRelaxSigma - delta0) * relax_normal();
  const Vec2 r_j0 = centre - 0.5 * (kRelaxSigma - delta0) * relax_normal();
  DiskSystem system(test::pair_packing(1.4, 1.0, r_i0, r_j0, mu), ModelParams{},
                    DiskSystemOptions{});
  REQUIRE(system.contacts().size() == 1);
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);
  const double rate = 2.0 / kRelaxSigma;  // 2 K / (b_n sigma)
  for (double t : {0.25, 0.5, 1.0, 2.0, 4.0}) {
    const long calls = test::run_until(
        *integrator, t, [](const AdvanceResult& a) { REQUIRE(a.status != AdvanceStatus::event); });
    REQUIRE(calls > 0);
    REQUIRE(integrator->time() == t);
    const Packing& p = system.packing();
    // Global error of a contracting scalar decay: about one local error, atol.
    CHECK_THAT(kRelaxSigma - test::distance(p, 0, 1),
               WithinAbs(delta0 * std::exp(-rate * t), 10 * tol.atol));
    // Symmetric motion: the midpoint stays put, to the same accuracy.
    const Vec2 mid = 0.5 * (p.positions[0] + p.positions[1]);
    CHECK_THAT(mid.x, WithinAbs(centre.x, 10 * tol.atol));
    CHECK_THAT(mid.y, WithinAbs(centre.y, 10 * tol.atol));
  }
  REQUIRE(system.contacts().size() == 1);
  // w is a dot product of two perpendicular vectors: zero to roundoff.
  CHECK_THAT(system.contacts()[0].xi, WithinAbs(0.0, 1e-15));
  CHECK(same_counts(integrator->stats().events, EventCounts{}));
}

TEST_CASE("a contact pulled apart breaks at the closed-form time", "[engine][events]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  if (!test::backend_traits(backend).locates_events) return;
  const double mu = GENERATE(0.0, 0.5);
  CAPTURE(backend, mu);
  // Disk j is driven away along -n at speed u; disk i is free, v_i = f_n n / b_n.
  // With a = K / (b_n sigma):  d delta/dt = -a delta - u, so
  //     delta(t) = (delta0 + u/a) exp(-a t) - u/a,
  // which reaches 0 at  t* = ln(1 + a delta0 / u) / a.
  const double delta0 = 0.02;
  const double a = 1.0 / kRelaxSigma;
  const double u = kPullSpeed;
  const double t_break = std::log1p(a * delta0 / u) / a;
  auto delta_exact = [&](double t) { return (delta0 + u / a) * std::exp(-a * t) - u / a; };

  const Vec2 r_j0{5.0, 5.0};
  const Vec2 r_i0 = r_j0 + (kRelaxSigma - delta0) * relax_normal();
  DiskSystemOptions options;
  options.drives = {Drive{1, &pull_away, nullptr}};
  DiskSystem system(test::pair_packing(1.4, 1.0, r_i0, r_j0, mu), ModelParams{}, options);
  REQUIRE(system.contacts().size() == 1);
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);

  long calls = 0;
  for (double f : {0.25, 0.5, 0.75}) {
    const double t = f * t_break;
    calls += test::run_until(
        *integrator, t, [](const AdvanceResult& r) { REQUIRE(r.status != AdvanceStatus::event); });
    CHECK_THAT(kRelaxSigma - test::distance(system.packing(), 0, 1),
               WithinAbs(delta_exact(t), 10 * tol.atol));
    // The driven disk moves exactly linearly (ERK integrates a constant exactly).
    CHECK_THAT(system.packing().positions[1].x,
               WithinAbs(r_j0.x - u * t * relax_normal().x, 1e-13));
  }
  const AdvanceResult hit = test::run_to_event(*integrator, 10.0, &calls);
  REQUIRE(hit.status == AdvanceStatus::event);
  // g = delta falls at |d delta/dt| = u at the root.
  const double t_tol = 10 * (tol.atol / u + root_tolerance(t_break, t_break));
  CHECK_THAT(hit.t, WithinAbs(t_break, t_tol));
  UNSCOPED_INFO("breakage time error " << hit.t - t_break << " (tolerance " << t_tol << ")");
  CHECK(system.contacts().empty());
  EventCounts expected;
  expected.breakage = 1;
  CHECK(same_counts(system.event_counts(), expected));

  // Apart, nothing else happens: disk i is at rest, j drifts on.
  calls += test::run_until(*integrator, t_break + 1.0, [](const AdvanceResult& r) {
    REQUIRE(r.status != AdvanceStatus::event);
  });
  CHECK(system.contacts().empty());

  // Statistics (cumulative over the restart at the breakage).
  const SolverStats s = integrator->stats();
  CHECK(same_counts(s.events, expected));
  CHECK(s.steps > 0);
  CHECK(s.rhs_evals > s.steps);
  // The only restart: mu = 0 keeps y's length (positions only), mu > 0 drops
  // the contact's xi, so the backend must resize.
  if (backend == "arkode-erk") {
    CHECK(s.restarts + s.resizes == 1);
    CHECK(s.resizes == (mu > 0 ? 1 : 0));
    // One internal step per advance() call in ARK_ONE_STEP mode.
    CHECK(s.steps == calls);
  }
}

TEST_CASE("two disks driven together touch at t* = (r0 - sigma) / v_rel", "[engine][events]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  if (!test::backend_traits(backend).locates_events) return;
  const double mu = GENERATE(0.0, 0.5);
  // r0 = 1.3 starts inside the neighbour list's reach (max sigma + skin = 1.7);
  // r0 = 2.95 does not, so the pair must first enter it through neighbour
  // rebuilds, one each time a disk has moved skin/2 = 0.15: at t = 1.5, 3, 4.5,
  // 6, 7.5 (at t = 6 the pair is at 1.75, still outside; at 7.5 inside).
  const double r0 = GENERATE(1.3, 2.95);
  CAPTURE(backend, mu, r0);
  const double sigma = 1.2;  // (1.0 + 1.4) / 2
  const double v_rel = 2.0 * kApproachSpeed;
  const double t_touch = (r0 - sigma) / v_rel;
  const int rebuilds = r0 < 2.0 ? 0 : 5;

  const Vec2 r_j0{4.0, 6.0};
  const Vec2 r_i0 = r_j0 + r0 * approach_normal();
  DiskSystemOptions options;
  options.drives = {Drive{0, &approach_i, nullptr}, Drive{1, &approach_j, nullptr}};
  DiskSystem system(test::pair_packing(1.0, 1.4, r_i0, r_j0, mu), ModelParams{}, options);
  REQUIRE(system.contacts().empty());
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);

  AdvanceResult hit;
  int events = 0;
  while (true) {
    hit = test::run_to_event(*integrator, 20.0);
    REQUIRE(hit.status == AdvanceStatus::event);
    ++events;
    if (system.event_counts().creation > 0) break;
    REQUIRE(system.contacts().empty());
  }
  CHECK(events == rebuilds + 1);
  // The motion is linear in t, integrated exactly up to roundoff, so only the
  // root location contributes (steps never exceed t*).
  const double t_tol = 10 * root_tolerance(t_touch, t_touch);
  CHECK_THAT(hit.t, WithinAbs(t_touch, t_tol));
  UNSCOPED_INFO("creation time error " << hit.t - t_touch << " (tolerance " << t_tol << ")");
  REQUIRE(system.contacts().size() == 1);
  const Contact& c = system.contacts()[0];
  CHECK(c.i == 0);
  CHECK(c.j == 1);
  CHECK(c.xi == 0.0);
  CHECK_FALSE(c.sliding);
  // The new contact lies strictly on the contact side (the root is reported
  // at the far end of its bracket), by no more than the time tolerance allows.
  const double overlap = sigma - test::distance(system.packing(), 0, 1);
  CHECK(overlap >= 0.0);
  CHECK(overlap <= v_rel * t_tol + 1e-14);
  EventCounts expected;
  expected.creation = 1;
  expected.neighbour_rebuilds = rebuilds;
  CHECK(same_counts(system.event_counts(), expected));

  // Keep pushing: the overlap grows as v_rel (t - t*), head-on so xi stays 0,
  // and no further event happens.
  const double t_end = t_touch + 0.2;
  test::run_until(*integrator, t_end,
                  [](const AdvanceResult& a) { REQUIRE(a.status != AdvanceStatus::event); });
  REQUIRE(system.contacts().size() == 1);
  CHECK_THAT(sigma - test::distance(system.packing(), 0, 1),
             WithinAbs(v_rel * (t_end - t_touch), 1e-12));
  CHECK_THAT(system.contacts()[0].xi, WithinAbs(0.0, 1e-15));
  CHECK(same_counts(integrator->stats().events, expected));
}

TEST_CASE("imposed tangential motion: stick, slip at the cone, re-stick on reversal",
          "[engine][events]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  if (!test::backend_traits(backend).locates_events) return;
  // "spin": both disks fixed, i spins; "orbit": i is carried around j at
  // constant centre distance, without spin.
  const std::string variant = GENERATE(as<std::string>{}, "spin", "orbit");
  CAPTURE(backend, variant);
  const double fn = 1.0 - kSlipR0;               // K (1 - r0 / sigma), sigma = 1
  const double kt = ModelParams{}.k_tangential;  // 1/3
  const double cone = kSlipMu * fn / kt;         // 0.015
  const double w0 = kSlipRate;
  // Sticking from xi = 0 at rate w0: Kt |xi| = mu f_n at t_s = mu f_n / (Kt w0).
  const double t_slip = cone / w0;  // 1.5
  // Sliding keeps xi = +cone (f_n constant) until w changes sign at t_rev;
  // then it re-sticks just inside, at xi_0 = cone (1 - cone_margin) -
  // stretch_margin, and decreases at -w0 until xi = -cone: the second slip at
  // t_rev + (xi_0 + cone) / w0.
  const DiskSystemOptions defaults;
  const double restuck = cone * (1.0 - defaults.cone_margin) - defaults.stretch_margin;
  const double t_slip2 = kReverse + (restuck + cone) / w0;  // 6
  auto xi_exact = [&](double t) {
    if (t < t_slip) return w0 * t;
    if (t < kReverse) return cone;
    if (t < t_slip2) return restuck - w0 * (t - kReverse);
    return -cone;
  };

  const Vec2 r_j0{5.0, 5.0};
  const Vec2 r_i0 = r_j0 + Vec2{kSlipR0, 0.0};
  DiskSystemOptions options;
  if (variant == "spin")
    options.drives = {Drive{0, &at_rest, &spin_i}, Drive{1, &at_rest, nullptr}};
  else
    options.drives = {Drive{0, &orbit_i, nullptr}, Drive{1, &at_rest, nullptr}};
  DiskSystem system(test::pair_packing(1.0, 1.0, r_i0, r_j0, kSlipMu), ModelParams{}, options);
  REQUIRE(system.contacts().size() == 1);
  const test::BackendTolerances tol;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);

  struct Seen {
    double t;
    EventCounts counts;
  };
  std::vector<Seen> events;
  long calls = 0;
  auto record = [&](const AdvanceResult& a) {
    if (a.status == AdvanceStatus::event) events.push_back({a.t, system.event_counts()});
  };
  // xi is integrated from a constant (spin) or nearly constant (orbit) rate:
  // good to the integration error, ~atol. The orbit's centre distance is a
  // quadrature of the prescribed velocity whose global error grows along the
  // orbit (measured: 1.0e-9 = 10 atol at t = 6.5 with ERKStep's steps), and
  // it moves the cone, hence a sliding xi, by mu/Kt of that: the tolerance
  // adds that term, from the radial error measured at each check.
  double radial_error = 0.0;  // largest |r_ij - r0| seen so far
  double xi_tol = 10 * tol.atol;
  for (double t : {0.5, 1.0, 2.0, 2.5, 4.0, 5.0, 6.5, 7.0}) {
    calls += test::run_until(*integrator, t, record);
    REQUIRE(system.contacts().size() == 1);
    const Contact& c = system.contacts()[0];
    CAPTURE(t);
    radial_error =
        std::max(radial_error, std::fabs(test::distance(system.packing(), 0, 1) - kSlipR0));
    xi_tol = 10 * tol.atol + (kSlipMu / kt) * radial_error;
    CAPTURE(radial_error);
    CHECK_THAT(c.xi, WithinAbs(xi_exact(t), xi_tol));
    const bool sliding_expected = (t > t_slip && t < kReverse) || t > t_slip2;
    CHECK(c.sliding == sliding_expected);
    // Coulomb holds, and a sliding contact sits on the cone.
    const double f_n = 1.0 - test::distance(system.packing(), 0, 1);
    CHECK(kt * std::fabs(c.xi) <= kSlipMu * f_n * (1 + 1e-9) + kt * xi_tol);
    if (c.sliding) CHECK_THAT(kt * std::fabs(c.xi), WithinAbs(kSlipMu * f_n, kt * xi_tol));
  }
  REQUIRE(events.size() == 3);
  // Stick -> slip: g = mu f_n - Kt |xi| falls at Kt w0; an error ~atol in xi
  // moves the root by atol / w0.
  const double t_tol_slip = 10 * (tol.atol / w0 + root_tolerance(t_slip2, t_slip2)) +
                            (kSlipMu / kt) * radial_error / w0;
  // Slip -> stick: g = s w - (mu/Kt) df_n/dt jumps at t_rev, where only time
  // enters: root location alone.
  const double t_tol_rev = 10 * root_tolerance(kReverse, kReverse);
  CHECK_THAT(events[0].t, WithinAbs(t_slip, t_tol_slip));
  CHECK(events[0].counts.stick_to_slip == 1);
  CHECK_THAT(events[1].t, WithinAbs(kReverse, t_tol_rev));
  CHECK(events[1].counts.slip_to_stick == 1);
  CHECK_THAT(events[2].t, WithinAbs(t_slip2, t_tol_slip));
  CHECK(events[2].counts.stick_to_slip == 2);
  UNSCOPED_INFO("event-time errors: slip " << events[0].t - t_slip << ", re-stick "
                                           << events[1].t - kReverse << ", slip again "
                                           << events[2].t - t_slip2);

  EventCounts expected;
  expected.stick_to_slip = 2;
  expected.slip_to_stick = 1;
  const SolverStats s = integrator->stats();
  CHECK(same_counts(s.events, expected));
  if (backend == "arkode-erk") {
    CHECK(s.restarts == 3);  // mode flips keep y's length: Reset, no Resize
    CHECK(s.resizes == 0);
    CHECK(s.steps == calls);
  }
}

TEST_CASE("engine options name the bad field", "[engine]") {
  using Catch::Matchers::Contains;
  ChatterOptions chatter;
  chatter.max_events = 0;
  CHECK_THROWS_WITH(chatter.validate(), Contains("chatter.max_events"));
  chatter = ChatterOptions{};
  chatter.first_hold = -1.0;
  CHECK_THROWS_WITH(chatter.validate(), Contains("chatter.first_hold"));
  // A drive must name an existing disk and a velocity.
  DiskSystemOptions options;
  options.drives = {Drive{7, &at_rest, nullptr}};
  const Packing pair = test::pair_packing(1.0, 1.0, {5.0, 5.0}, {6.0, 5.0}, 0.5);
  CHECK_THROWS_AS(DiskSystem(pair, ModelParams{}, options), ConfigError);
  options.drives = {Drive{0, nullptr, nullptr}};
  CHECK_THROWS_WITH(DiskSystem(pair, ModelParams{}, options), Contains("drive 0"));
  ArkodeOptions arkode;
  arkode.atol = -1.0;
  CHECK_THROWS_WITH(ArkodeIntegrator(arkode), Contains("atol"));
  CHECK_THROWS_AS(test::make_backend("no-such-backend"), std::invalid_argument);
}
