// The overdamped model is the m -> 0 limit of the inertial one (SPEC 4).
//
// Inertial: m dv/dt = F - b_n v, I domega/dt = tau - b_t omega, with
// I = m sigma^2 / 8 and b_t = b_n sigma^2 / 8, so translation and rotation
// relax on the same time m / b_n. Expanding in m (a regular perturbation once
// the initial layer of width m / b_n has passed), v = F / b_n + O(m), and
// the positions at a fixed time T differ from the overdamped ones by O(m):
// the initial layer alone (the inertial disks start at rest) lags each disk
// by about (F / b_n)(m / b_n). Events are continuous maps (a contact is
// created with xi = 0 at zero overlap, stick/slip flips do not move xi), so
// they do not spoil the estimate. The test integrates both models from the
// same random start with tight tolerances and fits the slope of
// log |r_inertial - r_overdamped| against log m: it should be 1.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "support.hpp"
#include "test_engine_support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;

namespace {

/// Positions and event counts of a packing integrated to t_end.
struct Snapshot {
  Packing packing;
  EventCounts events;
};

Snapshot integrate_to(const Packing& start, double mass, Dynamics dynamics, double t_end,
                      const std::string& backend) {
  ModelParams model;
  model.mass = mass;
  DiskSystemOptions options;
  options.dynamics = dynamics;
  DiskSystem system(start, model, options);
  test::BackendTolerances tol;
  // Tight: the O(m) differences measured (down to ~1e-6) must stand far above
  // the integration error of either run (~1e-12 per step).
  tol.atol = 1e-12;
  auto integrator = test::make_backend(backend, tol);
  integrator->initialize(system, 0.0);
  test::run_until(*integrator, t_end);
  return {system.packing(), system.event_counts()};
}

}  // namespace

TEST_CASE("the overdamped model is the m -> 0 limit of the inertial model", "[engine]") {
  const std::string backend = GENERATE(from_range(test::engine_backends()));
  // Needs a backend that runs both models.
  if (!test::backend_traits(backend).overdamped || !test::backend_traits(backend).inertial) return;
  const double mu = GENERATE(0.5, 0.0);
  CAPTURE(backend, mu);
  const Packing start = test::random_packing(32, 0.86, 11, mu);
  const double t_end = 1.0;
  const Snapshot overdamped = integrate_to(start, 1.0, Dynamics::overdamped, t_end, backend);
  REQUIRE(overdamped.events.total() > 0);

  const std::vector<double> masses = {1e-2, 1e-3, 1e-4};
  std::vector<double> log_m, log_d;
  for (double m : masses) {
    const Snapshot inertial = integrate_to(start, m, Dynamics::inertial, t_end, backend);
    const double d = test::max_displacement(inertial.packing, overdamped.packing);
    UNSCOPED_INFO("m = " << m << ": max |dr| = " << d << ", events " << inertial.events.total()
                         << " (overdamped " << overdamped.events.total() << ")");
    log_m.push_back(std::log(m));
    log_d.push_back(std::log(d));
  }
  // Least-squares slope of log d against log m.
  double mean_x = 0, mean_y = 0;
  for (std::size_t k = 0; k < masses.size(); ++k) {
    mean_x += log_m[k] / static_cast<double>(masses.size());
    mean_y += log_d[k] / static_cast<double>(masses.size());
  }
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < masses.size(); ++k) {
    sxy += (log_m[k] - mean_x) * (log_d[k] - mean_y);
    sxx += (log_m[k] - mean_x) * (log_m[k] - mean_x);
  }
  const double slope = sxy / sxx;
  UNSCOPED_INFO("fitted slope " << slope);
  // First order in m; +-0.15 leaves room for the O(m^2) term at m = 1e-2.
  CHECK_THAT(slope, WithinAbs(1.0, 0.15));
  // Each step down in m shrinks the difference by about 10.
  for (std::size_t k = 1; k < masses.size(); ++k) CHECK(std::exp(log_d[k - 1] - log_d[k]) > 5.0);
}
