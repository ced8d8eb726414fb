// The shared stepping loop with bisection (SPEC 6.1), on a synthetic 1-D
// "packing": the state is the control x itself and U/N(x) is a known
// function, so every branch (accept, revert and halve, stop in the window,
// limit, underflow, unjam goal) is checked against what it must do.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamode/protocols/bisection.hpp"

using namespace jamode;

namespace {

/// U/N = c (x - x_J)^2 above x_J, 0 below: jammed at x_J.
struct Ramp {
  double x_jam;
  double c;
  double operator()(double x) const { return x > x_jam ? c * (x - x_jam) * (x - x_jam) : 0.0; }
};

template <class Energy>
auto trial_of(Energy energy, std::vector<double>* applied = nullptr) {
  return [energy, applied](const double& accepted, double control, double step) {
    if (applied) applied->push_back(step);
    BisectionTrial<double> t;
    t.state = accepted + step;
    CHECK(accepted == Approx(control).margin(1e-15));
    t.energy_per_disk = energy(t.state);
    return t;
  };
}

}  // namespace

TEST_CASE("bisection stops inside the jamming window and never accepts an overshoot",
          "[protocols][bisection]") {
  const Ramp u{0.8123456789, 1e-12};  // U_tol = 1e-16 reached 1e-2 past x_J
  BisectionOptions o;
  o.initial_step = 1e-2;
  std::vector<double> steps;
  std::vector<double> accepted;
  auto r = advance_with_bisection(0.3, 0.3, 0.0, trial_of(u, &steps), o,
                                  [&](const BisectionResult<double>& p) {
                                    const double x = p.state;
                                    accepted.push_back(x);
                                    CHECK(u(x) < 2 * o.u_tol);
                                  });
  REQUIRE(r.stop == BisectionStop::jammed);
  CHECK(u(r.state) > o.u_tol);
  CHECK(u(r.state) < 2 * o.u_tol);
  CHECK(r.energy_per_disk == u(r.state));
  CHECK(r.control == r.state);
  CHECK(r.counts.trials == static_cast<std::int64_t>(steps.size()));
  // The observer sees every accepted state but the one the loop stopped at.
  CHECK(r.counts.accepted == static_cast<std::int64_t>(accepted.size()) + 1);
  CHECK(accepted.back() < r.state);
  CHECK(r.counts.halvings == r.counts.trials - r.counts.accepted);
  CHECK(r.counts.halvings > 0);
  // The step only ever shrinks, by halving.
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const double ratio = steps[k] / steps[k - 1];
    CHECK((ratio == 1.0 || ratio == 0.5));
  }
}

TEST_CASE("bisection clips the last step onto the limit and reports it", "[protocols][bisection]") {
  const Ramp u{10.0, 1.0};  // never jams before the limit
  BisectionOptions o;
  o.initial_step = 0.3;
  o.limit = 1.0;
  auto r = advance_with_bisection(0.0, 0.0, 0.0, trial_of(u), o);
  CHECK(r.stop == BisectionStop::limit);
  CHECK(r.control == 1.0);  // exactly, not 0.3 * 4 = 1.2 or 0.9
  CHECK(r.counts.trials == 4);
}

TEST_CASE("bisection in the negative direction and the unjam goal", "[protocols][bisection]") {
  // U/N falls linearly to zero at x = -5e-12 (protocol B shears back).
  auto u = [](double x) { return x > -5e-12 ? 1e-15 * (x + 5e-12) / 5e-12 : 0.0; };
  BisectionOptions o;
  o.goal = BisectionGoal::unjam;
  o.initial_step = -1e-12;
  o.limit = -1e-9;
  auto r = advance_with_bisection(0.0, 0.0, u(0.0), trial_of(u), o);
  CHECK(r.stop == BisectionStop::unjammed);
  CHECK(u(r.state) < o.u_tol);
  CHECK(r.control < 0.0);
  CHECK(r.counts.halvings == 0);
  CHECK(r.counts.trials == r.counts.accepted);
}

TEST_CASE("bisection stops on step underflow - failed trials and the trial cap",
          "[protocols][bisection]") {
  SECTION("a jump that no step size can land in the window") {
    auto u = [](double x) { return x > 0.5 ? 1.0 : 0.0; };
    BisectionOptions o;
    o.initial_step = 0.1;
    auto r = advance_with_bisection(0.0, 0.0, 0.0, trial_of(u), o);
    CHECK(r.stop == BisectionStop::step_underflow);
    CHECK(r.control <= 0.5);
    CHECK(r.control > 0.5 - 1e-13);
    CHECK_THAT(r.reason, Catch::Matchers::Contains("underflow"));
  }
  SECTION("a failed minimization ends the run with its reason") {
    auto trial = [](const double& x, double, double step) {
      BisectionTrial<double> t;
      t.state = x + step;
      t.ok = t.state < 0.35;
      t.reason = "solver_error: test";
      return t;
    };
    BisectionOptions o;
    o.initial_step = 0.1;
    auto r = advance_with_bisection(0.0, 0.0, 0.0, trial, o);
    CHECK(r.stop == BisectionStop::failed);
    CHECK(r.reason == "solver_error: test");
    CHECK(r.control == Approx(0.3));
  }
  SECTION("the cap on minimizations") {
    BisectionOptions o;
    o.initial_step = 1e-3;
    o.max_trials = 7;
    auto r = advance_with_bisection(0.0, 0.0, 0.0, trial_of(Ramp{10.0, 1.0}), o);
    CHECK(r.stop == BisectionStop::trial_cap);
    CHECK(r.counts.trials == 7);
  }
  SECTION("bad options are refused") {
    BisectionOptions o;
    o.initial_step = 0.0;
    CHECK_THROWS_AS(advance_with_bisection(0.0, 0.0, 0.0, trial_of(Ramp{1, 1}), o), ConfigError);
  }
}

TEST_CASE("max_step > 0 (--regrow-step, not SPEC): the step doubles back after each accept",
          "[protocols][bisection]") {
  SECTION("on a fixed jamming point it still stops in the window, never past an overshoot") {
    const Ramp u{0.8123456789, 1e-12};
    BisectionOptions o;
    o.initial_step = 1e-2;
    o.max_step = 1e-2;
    std::vector<double> steps;
    auto r = advance_with_bisection(0.3, 0.3, 0.0, trial_of(u, &steps), o,
                                    [&](const BisectionResult<double>& p) {
                                      CHECK(u(p.state) <= o.u_tol);
                                      CHECK(std::fabs(p.step) <= o.max_step);
                                    });
    REQUIRE(r.stop == BisectionStop::jammed);
    CHECK(u(r.state) > o.u_tol);
    CHECK(u(r.state) < 2 * o.u_tol);
    // After an accepted trial the next step is twice it (capped), after a
    // discarded one half of it.
    double x = 0.3;
    for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
      const bool accepted = u(x + steps[k]) <= o.u_tol;
      INFO("trial " << k);
      if (accepted) {
        CHECK(steps[k + 1] == std::fmin(2 * steps[k], o.max_step));
        x += steps[k];
      } else {
        CHECK(steps[k + 1] == 0.5 * steps[k]);
      }
    }
    CHECK(r.counts.halvings > 0);
  }
  SECTION("a jamming point that recedes: SPEC's rule crawls, regrowth does not") {
    // The accepted state jams at x = 0.5 until it passes 0.5 - 1e-7; then it
    // "rearranges" and jams only at 0.51. Under the halving rule the run
    // reaches 0.5 - 1e-7 at a step of ~1e-7 and has to cross 0.01 with it.
    auto trial = [](const double& x, double, double step) {
      BisectionTrial<double> t;
      t.state = x + step;
      const double x_jam = x < 0.5 - 1e-7 ? 0.5 : 0.51;
      const double d = t.state - x_jam;
      t.energy_per_disk = d > 0 ? 1e-4 * d * d : 0.0;  // the window: 1e-6 < d < 1.4e-6
      return t;
    };
    BisectionOptions o;
    o.initial_step = 1e-3;
    // From 0.40037 the 1e-3 grid steps over 0.5 - 1e-7 only after the halvings.
    const auto fixed = advance_with_bisection(0.40037, 0.40037, 0.0, trial, o);
    o.max_step = 1e-3;
    const auto regrown = advance_with_bisection(0.40037, 0.40037, 0.0, trial, o);
    REQUIRE(fixed.stop == BisectionStop::jammed);
    REQUIRE(regrown.stop == BisectionStop::jammed);
    for (const auto* r : {&fixed, &regrown}) {
      CHECK(r->control > 0.51);
      CHECK(r->control < 0.51 + 1.5e-6);
    }
    // The crossing of 0.01 at a step of about 2e-6: some 5000 trials.
    CHECK(fixed.counts.trials > 5000);
    CHECK(regrown.counts.trials < 200);
  }
  SECTION("resumed from any accepted state, the same run") {
    const Ramp u{0.8123456789, 1e-12};
    BisectionOptions o;
    o.initial_step = 1e-2;
    o.max_step = 1e-2;
    std::vector<BisectionResult<double>> seen;
    const auto whole = advance_with_bisection(
        0.3, 0.3, 0.0, trial_of(u), o, [&](const BisectionResult<double>& p) { seen.push_back(p); });
    REQUIRE(seen.size() > 10);
    for (std::size_t k : {std::size_t{0}, seen.size() / 2, seen.size() - 1}) {
      const auto resumed = resume_bisection(seen[k], trial_of(u), o);
      CHECK(resumed.state == whole.state);
      CHECK(resumed.counts.trials == whole.counts.trials);
      CHECK(resumed.counts.halvings == whole.counts.halvings);
    }
  }
  SECTION("a negative max_step is refused") {
    BisectionOptions o;
    o.max_step = -1.0;
    CHECK_THROWS_AS(advance_with_bisection(0.0, 0.0, 0.0, trial_of(Ramp{1, 1}), o), ConfigError);
  }
}
