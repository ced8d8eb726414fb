// jamode's EventLocator against SUNDIALS' own root finder: the same
// relaxations, event by event. Both stop at a root to 100 eps (|t| + |h|)
// on the far side of it, so the same events must come out in the same
// order at the same times (to a few of those tolerances, the locators'
// brackets differ), and the endpoints must agree to the integration
// tolerance.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "support.hpp"
#include "test_engine_support.hpp"

using namespace jamode;

namespace {

struct EventTrace {
  std::vector<double> times;
  std::vector<EventCounts> counts;
  Packing end;
  std::int64_t root_evals = 0;
};

EventTrace relax(const Packing& start, const std::string& backend, bool sundials_roots,
                 double t_end) {
  DiskSystem system(start, ModelParams{}, DiskSystemOptions{});
  std::unique_ptr<Integrator> integrator;
  if (backend == "arkode-erk") {
    ArkodeOptions o;
    o.atol = 1e-10;
    o.sundials_roots = sundials_roots;
    integrator = std::make_unique<ArkodeIntegrator>(o);
  } else {
    CvodeOptions o;
    o.atol = 1e-10;
    o.sundials_roots = sundials_roots;
    integrator = std::make_unique<CvodeIntegrator>(o);
  }
  integrator->initialize(system, 0.0);
  EventTrace trace;
  test::run_until(*integrator, t_end, [&](const AdvanceResult& a) {
    if (a.status != AdvanceStatus::event) return;
    trace.times.push_back(a.t);
    trace.counts.push_back(system.event_counts());
  });
  trace.end = system.packing();
  trace.root_evals = integrator->stats().root_evals;
  return trace;
}

}  // namespace

TEST_CASE("jamode's event locator finds the events SUNDIALS' root finder finds",
          "[engine][events][locator]") {
  const std::string backend = GENERATE(as<std::string>{}, "arkode-erk", "cvode-bdf");
  const double mu = GENERATE(0.0, 0.5);
  CAPTURE(backend, mu);
  const Packing start = test::random_packing(16, 0.84, 7, mu);
  const double t_end = 30.0;
  const EventTrace ours = relax(start, backend, false, t_end);
  const EventTrace theirs = relax(start, backend, true, t_end);
  INFO(ours.times.size() << " and " << theirs.times.size() << " events; root evaluations "
                         << ours.root_evals << " and " << theirs.root_evals);
  REQUIRE(ours.times.size() > 10);  // the scene must exercise the locator
  REQUIRE(ours.times.size() == theirs.times.size());
  // An event time carries the integration error of the root function over
  // its rate as well as the root tolerance, and two runs that restart at
  // times 1e-14 apart integrate different steps afterwards. Dormand-Prince
  // at atol 1e-10 keeps them within 1e-6 (measured: at most 1.3e-8 here); BDF
  // of order <= 5 has global errors of 1e-9 to 1e-8 at that atol, and a
  // slip-to-stick rate crossing zero slowly turns that into an event time
  // 3.7e-6 apart at t = 17 (measured, mu = 0.5), so 1e-5 for cvode-bdf.
  const double t_tol = backend == "cvode-bdf" ? 1e-5 : 1e-6;
  double worst_t = 0.0;
  for (std::size_t k = 0; k < ours.times.size(); ++k) {
    CAPTURE(k);
    worst_t = std::max(worst_t, std::fabs(ours.times[k] - theirs.times[k]));
    CHECK_THAT(ours.times[k], Catch::Matchers::WithinAbs(theirs.times[k], t_tol));
    CHECK(ours.counts[k].total() == theirs.counts[k].total());
    CHECK(ours.counts[k].stick_to_slip == theirs.counts[k].stick_to_slip);
    CHECK(ours.counts[k].creation == theirs.counts[k].creation);
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < start.size(); ++i)
    worst = std::max(worst, norm(ours.end.box.separation(ours.end.positions[i],
                                                         theirs.end.positions[i])));
  UNSCOPED_INFO("largest event-time difference " << worst_t << ", endpoint " << worst);
  CHECK(worst < 1e-7);
  // The point of it: far fewer evaluations of every root function.
  CHECK(ours.root_evals < theirs.root_evals);
}
