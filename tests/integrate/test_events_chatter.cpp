// Chattering terminates (DESIGN "Events": a contact flipping mode again and
// again within tiny times must not stall a run).
//
// Scene: two small disks held at r0 = 0.99 (f_n = 0.01, mu = 0.5, cone
// xi_c = 0.015), the contact starting on the cone and sliding, and disk i
// spun so that the slip rate is w(t) = w_mean + A sin(Omega t) with
// A > w_mean > 0. Every period w turns negative (the contact re-sticks), then
// positive again, and xi climbs back to the cone a little later (it slides
// again): two events per period, for ever. With Omega = 2 pi 1e7 that is
// 2e7 events per unit time, far faster than ChatterOptions' default
// tolerance of max_events = 8 per window = 1e-6.
//
// Without the chatter mechanism (max_events huge) the run needs 2 events per
// period, a number that grows without bound with the run length. With it,
// the pair is held after every max_events + 1 events, for first_hold,
// 2 first_hold, 4 first_hold, ...; so in a run of length T there are at most
//     H = floor(log2(T / first_hold + 1)) + 1
// holds and at most (max_events + 1)(H + 1) events.
#include <catch2/catch.hpp>
#include <cmath>

#include "test_engine_support.hpp"

using namespace jamode;

namespace {

constexpr double kR0 = 0.99;
constexpr double kMu = 0.5;
constexpr double kMeanRate = 0.5;          // w_mean
constexpr double kAmplitude = 1.0;         // A
constexpr double kOmega = 2 * M_PI * 1e7;  // period 1e-7

double chatter_slip_rate(double t) { return kMeanRate + kAmplitude * std::sin(kOmega * t); }
// Both disks fixed; w = -(r/2) omega_i with r = r0.
double chatter_spin(double t) { return -(2.0 / kR0) * chatter_slip_rate(t); }
Vec2 fixed(double /*t*/) { return {}; }

struct ChatterRun {
  EventCounts counts;
  double t_end = 0;
  long calls = 0;
  double worst_mobility = 0;  // max Kt|xi| / (mu f_n) seen after any advance()
};

ChatterRun run_chatter(const std::string& backend, const ChatterOptions& chatter, double t_end) {
  const double fn = 1.0 - kR0;
  const double kt = ModelParams{}.k_tangential;
  Packing p = test::pair_packing(1.0, 1.0, {5.0, 5.0}, {5.0 - kR0, 5.0}, kMu);
  p.contacts = {Contact{0, 1, kMu * fn / kt, true}};  // on the cone
  DiskSystemOptions options;
  options.chatter = chatter;
  options.drives = {Drive{0, &fixed, &chatter_spin}, Drive{1, &fixed, nullptr}};
  DiskSystem system(p, ModelParams{}, options);
  REQUIRE(system.contacts().size() == 1);
  REQUIRE(system.contacts()[0].sliding);  // w(0) = w_mean > 0: outward
  auto integrator = test::make_backend(backend);
  integrator->initialize(system, 0.0);
  ChatterRun run;
  run.calls = test::run_until(*integrator, t_end, [&](const AdvanceResult&) {
    const double xi = system.contacts().at(0).xi;
    run.worst_mobility = std::max(run.worst_mobility, kt * std::fabs(xi) / (kMu * fn));
  });
  run.counts = system.event_counts();
  run.t_end = integrator->time();
  return run;
}

}  // namespace

TEST_CASE("a chattering contact is held and the run terminates", "[engine][events][chatter]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  if (!test::backend_traits(backend).locates_events) return;
  CAPTURE(backend);
  const double t_end = 1e-4;  // 1000 periods
  const long periods = std::lround(t_end * kOmega / (2 * M_PI));

  // Reference: chatter detection effectively off. Every period has its two
  // mode changes, so the event count grows linearly with the run length.
  ChatterOptions off;
  off.max_events = 1 << 30;
  const ChatterRun free_run = run_chatter(backend, off, t_end);
  INFO("without holds: " << free_run.counts.total() << " events (" << free_run.counts.stick_to_slip
                         << " stick->slip, " << free_run.counts.slip_to_stick << " slip->stick)");
  CHECK(free_run.t_end == t_end);
  CHECK(free_run.counts.chatter_holds == 0);
  // Two per period, give or take the first and last periods.
  CHECK(free_run.counts.stick_to_slip >= periods - 2);
  CHECK(free_run.counts.slip_to_stick >= periods - 2);
  CHECK(free_run.counts.total() <= 2 * periods + 2);
  CHECK(free_run.counts.creation + free_run.counts.breakage == 0);
  // Without holds Coulomb is kept (to the root-location accuracy).
  CHECK(free_run.worst_mobility <= 1 + 1e-9);

  // The DiskSystem's defaults.
  const ChatterOptions on;
  const ChatterRun held = run_chatter(backend, on, t_end);
  const int max_holds = static_cast<int>(std::floor(std::log2(t_end / on.first_hold + 1.0))) + 1;
  INFO("with holds: " << held.counts.total() << " events, " << held.counts.chatter_holds
                      << " holds (bound " << max_holds << "), " << held.calls
                      << " advance() calls; worst Kt|xi|/(mu f_n) " << held.worst_mobility);
  CHECK(held.t_end == t_end);
  CHECK(held.counts.chatter_holds > 0);
  CHECK(held.counts.chatter_holds <= max_holds);
  CHECK(held.counts.total() <= (on.max_events + 1) * (max_holds + 1));
  CHECK(held.counts.total() < free_run.counts.total() / 10);
  // A hold freezes the mode. Frozen sticking (the (max_events + 1)-th event
  // here is a re-stick), xi keeps integrating w and leaves the cone by up to
  // max|w| times the hold: Coulomb is broken during holds, by an amount that
  // grows with the doubling hold length. This bounds, not excuses, it.
  const double kt = ModelParams{}.k_tangential;
  const double longest_hold =
      on.first_hold * std::ldexp(1.0, static_cast<int>(held.counts.chatter_holds) - 1);
  CHECK(held.worst_mobility <=
        1 + kt * (kMeanRate + kAmplitude) * longest_hold / (kMu * (1.0 - kR0)));
}
