// ARKODE against velocity Verlet on the same inertial scene: the trajectory
// difference falls as dt^2 (the order of velocity Verlet), with ARKODE at a
// tight tolerance standing in for the exact solution.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/verlet_integrator.hpp"
#include "test_engine_support.hpp"

using namespace jamode;

namespace {

// Positions of both disks at time T after release from rest.
std::vector<Vec2> run_to(Integrator& integrator, const Packing& start, double T) {
  DiskSystemOptions o;
  o.dynamics = Dynamics::inertial;
  DiskSystem system(start, ModelParams{}, o);
  integrator.initialize(system, 0.0);
  while (integrator.advance(T).status != AdvanceStatus::limit) {
  }
  return system.packing().positions;
}

}  // namespace

TEST_CASE("velocity Verlet converges to ARKODE at second order on the inertial model",
          "[integrate][engine]") {
  const double mu = GENERATE(0.0, 0.5);
  CAPTURE(mu);
  // A large and a small disk overlapping by 0.15 of sigma_ij, released at
  // rest: they push apart with inertia and drag; T = 1 is before they part
  // (no contact event, so only the integrators differ).
  const Packing start = test::pair_packing(1.4, 1.0, {5.0, 5.0}, {5.0 + 1.02, 5.0 + 0.0}, mu);
  ArkodeOptions tight;
  tight.atol = 1e-14;
  ArkodeIntegrator reference_integrator(tight);
  const auto reference = run_to(reference_integrator, start, 1.0);
  std::vector<double> dts{0.04, 0.02, 0.01, 0.005};
  std::vector<double> errors;
  for (double dt : dts) {
    VerletOptions v;
    v.dt = dt;
    VerletIntegrator verlet(v);
    const auto x = run_to(verlet, start, 1.0);
    double e = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) e = std::max(e, norm(x[i] - reference[i]));
    errors.push_back(e);
  }
  // Least-squares slope of log error against log dt.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < dts.size(); ++k) {
    const double lx = std::log(dts[k]), ly = std::log(errors[k]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
  }
  const double n = static_cast<double>(dts.size());
  const double order = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  INFO("errors " << errors[0] << " " << errors[1] << " " << errors[2] << " " << errors[3]
                 << ", fitted order " << order);
  // Nominal order 2; the reference error (~1e-13) is far below the smallest
  // Verlet error (~1e-6), so the fit is clean: allow +-0.2.
  CHECK(order == Approx(2.0).margin(0.2));
  CHECK(errors.back() < 1e-4);
}
