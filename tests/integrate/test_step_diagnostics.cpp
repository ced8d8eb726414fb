// Per-step diagnostics that validate/failure_atlas reads:
// CvodeIntegrator::last_order() and last_step() (BDF order cycling) and
// ArkodeIntegrator::last_step() (the step in use at a grazing contact).
//
// Scene: a frictionless pair relaxing apart (delta0 = 0.05, sigma_ij = 1.2;
// delta(t) = delta0 exp(-2t/1.2), smooth and without events), and the same
// pair with one disk pulled away, whose contact breaks at t* = 0.727 (one
// event, after which CVODE is re-created). In one-step mode every advance()
// that returns `step` ends exactly where CVODE's last step ended, so its
// length is the difference of consecutive times to rounding (a few ulp of t).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <limits>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"
#include "test_engine_support.hpp"

using namespace jamode;

namespace {

constexpr double kSigma = 1.2;  // sigma_ij of the 1.4 / 1.0 pair
Vec2 normal() { return {std::cos(0.3), std::sin(0.3)}; }
Vec2 pull_away(double /*t*/) { return -0.02 * normal(); }

Packing relaxing_pair(double overlap) {
  const Vec2 c{5.0, 5.0};
  return test::pair_packing(1.4, 1.0, c + 0.5 * (kSigma - overlap) * normal(),
                            c - 0.5 * (kSigma - overlap) * normal(), 0.0);
}

}  // namespace

TEST_CASE("cvode-bdf reports the order and length of its last step", "[integrate][cvode]") {
  const int max_order = GENERATE(2, 5);
  CAPTURE(max_order);
  DiskSystem system(relaxing_pair(0.05), ModelParams{}, DiskSystemOptions{});
  CvodeOptions o;
  o.atol = 1e-10;
  o.max_order = max_order;
  CvodeIntegrator bdf(o);
  bdf.initialize(system, 0.0);
  CHECK(bdf.last_order() == 0);  // no step yet
  CHECK(bdf.last_step() == 0.0);
  int highest = 0;
  long steps = 0;
  double t_prev = 0.0;
  while (bdf.time() < 10.0) {
    const AdvanceResult a = bdf.advance(10.0);
    if (a.status == AdvanceStatus::step) {
      ++steps;
      const int q = bdf.last_order();
      CHECK(q >= 1);
      CHECK(q <= max_order);
      highest = std::max(highest, q);
      // The step length against the times of consecutive returns: equal up
      // to the rounding of t_prev + h (a few ulp of t <= 10).
      CHECK_THAT(bdf.last_step(),
                 Catch::Matchers::WithinAbs(a.t - t_prev,
                                            8 * std::numeric_limits<double>::epsilon() * 10.0));
    }
    t_prev = a.t;
    REQUIRE(a.status != AdvanceStatus::event);  // this scene has none
    if (a.status == AdvanceStatus::limit) break;
  }
  CHECK(steps > 10);
  // A smooth decay at atol 1e-10: BDF climbs to its cap (2), or at least past
  // order 2 when allowed 5 (measured: it reaches 5).
  if (max_order == 2) CHECK(highest == 2);
  else CHECK(highest >= 3);
}

TEST_CASE("cvode-bdf's last order and step after an event are those of the step that crossed it",
          "[integrate][cvode]") {
  DiskSystemOptions options;
  options.drives = {Drive{1, &pull_away, nullptr}};
  DiskSystem system(relaxing_pair(0.02), ModelParams{}, options);
  CvodeOptions o;
  o.atol = 1e-10;
  CvodeIntegrator bdf(o);
  bdf.initialize(system, 0.0);
  bool saw_event = false;
  double t_prev = 0.0;
  while (bdf.time() < 2.0) {
    const AdvanceResult a = bdf.advance(2.0);
    if (a.status == AdvanceStatus::event) {
      saw_event = true;
      // The contact broke at t* = 0.727 and CVODE was re-created; the step
      // that crossed the root started at t_prev and ended beyond it.
      CHECK(system.contacts().empty());
      CHECK(bdf.last_order() >= 1);
      CHECK(bdf.last_step() > a.t - t_prev);
      const AdvanceResult next = bdf.advance(2.0);
      CHECK(next.status != AdvanceStatus::event);
      CHECK(bdf.last_order() == 1);  // BDF restarts at order 1
      CHECK_THAT(bdf.last_step(),
                 Catch::Matchers::WithinAbs(next.t - a.t,
                                            8 * std::numeric_limits<double>::epsilon() * 2.0));
      break;
    }
    t_prev = a.t;
  }
  CHECK(saw_event);
}

TEST_CASE("arkode-erk reports the length of its last internal step", "[integrate][arkode]") {
  DiskSystemOptions options;
  options.drives = {Drive{1, &pull_away, nullptr}};
  DiskSystem system(relaxing_pair(0.02), ModelParams{}, options);
  ArkodeOptions o;
  o.atol = 1e-10;
  ArkodeIntegrator erk(o);
  erk.initialize(system, 0.0);
  CHECK(erk.last_step() == 0.0);  // no step yet
  double t_prev = 0.0;
  long steps = 0;
  bool saw_event = false;
  while (erk.time() < 2.0) {
    const AdvanceResult a = erk.advance(2.0);
    if (a.status == AdvanceStatus::step) {
      ++steps;
      CHECK_THAT(erk.last_step(),
                 Catch::Matchers::WithinAbs(a.t - t_prev,
                                            8 * std::numeric_limits<double>::epsilon() * 2.0));
    } else if (a.status == AdvanceStatus::event) {
      // The breakage at t* = 0.727: the step that crossed it ended beyond it.
      saw_event = true;
      CHECK(erk.last_step() > a.t - t_prev);
    }
    t_prev = a.t;
    if (a.status == AdvanceStatus::limit) break;
  }
  CHECK(steps > 5);
  CHECK(saw_event);
}
