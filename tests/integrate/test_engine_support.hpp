// Shared helpers of the engine tests (tests/integrate/test_engine_*.cpp,
// test_events_*.cpp): the backend factory every test body is run over, small
// analytic scenes, and a driver loop that advances an Integrator while
// reporting every internal step and event.
//
// Backends are a test parameter. A test body is written once and runs over
//     const std::string backend = GENERATE(from_range(test::engine_backends()));
// Today: arkode-erk, arkode-dirk, cvode-bdf. To add a backend, list its name in
// engine_backends() and construct it in make_backend(); nothing else changes.
// (A fixed-step backend such as "verlet" runs the inertial model only and has
// no event location to root-finding accuracy: give it its own entry in
// `BackendTraits` so the analytic event-time tests can skip or widen for it.)
#pragma once

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"
#include "jamode/integrate/hybrid_integrator.hpp"
#include "jamode/integrate/integrator.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode::test {

/// The backends the trajectory tests run on: their analytic scenes check the
/// trajectory to 10 atol, a global-error bound that Dormand-Prince 5(4)
/// meets. The implicit backends (DIRK 3(2), BDF order <= 2) do not at the
/// same atol (measured: errors of 1e-9 to 1e-8 at atol = 1e-10 on the pair
/// scenes) and CVODE steps over the 1e7-Hz chatter drive, so they run the
/// relaxation bodies below instead; see the engine issue's notes.
inline std::vector<std::string> engine_backends() { return {"arkode-erk", "erk-bdf"}; }

/// Every overdamped backend: the relaxation and statistics bodies run on all.
/// ("verlet" runs the inertial model with discrete contact updates and has
/// its own tests in test_verlet.cpp.)
/// "cvode-bdf-full" and "arkode-dirk-full" factor the full Newton matrix
/// I - gamma J instead of the condensed one (the default; condensed_newton.hpp).
inline std::vector<std::string> relaxation_backends() {
  return {"arkode-erk", "arkode-dirk", "arkode-dirk-full", "cvode-bdf", "cvode-bdf-full", "erk-bdf"};
}

/// Accuracy knobs common to every backend. Adaptive backends read atol/rtol;
/// a fixed-step backend would derive its step from them.
struct BackendTolerances {
  double atol = 1e-10;
  double rtol = 0.0;
  double max_step = 0.0;  ///< 0: no limit
};

/// What a test may expect of a backend.
struct BackendTraits {
  bool locates_events = true;  ///< stops at roots to root-finding accuracy
  bool overdamped = true;      ///< integrates the overdamped model
  bool inertial = true;        ///< integrates the inertial model
};

inline BackendTraits backend_traits(const std::string& name) {
  if (name == "verlet") return BackendTraits{false, false, true};
  if (name == "erk-bdf") return BackendTraits{true, true, false};
  return BackendTraits{};
}

/// A fresh, uninitialised integrator of the named backend.
inline std::unique_ptr<Integrator> make_backend(const std::string& name,
                                                const BackendTolerances& tol = {}) {
  if (name == "arkode-erk") {
    ArkodeOptions o;  // Dormand-Prince 5(4)
    o.atol = tol.atol;
    o.rtol = tol.rtol;
    o.max_step = tol.max_step;
    return std::make_unique<ArkodeIntegrator>(o);
  }
  if (name == "arkode-dirk" || name == "arkode-dirk-full") {
    ArkodeOptions o;  // ARK324L2SA DIRK 3(2)
    o.implicit = true;
    o.condensed_newton = name == "arkode-dirk";
    o.atol = tol.atol;
    o.rtol = tol.rtol;
    o.max_step = tol.max_step;
    return std::make_unique<ArkodeIntegrator>(o);
  }
  if (name == "cvode-bdf" || name == "cvode-bdf-full") {
    CvodeOptions o;
    o.condensed_newton = name == "cvode-bdf";
    o.atol = tol.atol;
    o.rtol = tol.rtol;
    o.max_step = tol.max_step;
    return std::make_unique<CvodeIntegrator>(o);
  }
  if (name == "erk-bdf") {
    ArkodeOptions erk;
    erk.atol = tol.atol;
    erk.rtol = tol.rtol;
    erk.max_step = tol.max_step;
    CvodeOptions bdf;
    bdf.atol = tol.atol;
    bdf.rtol = tol.rtol;
    bdf.max_step = tol.max_step;
    return std::make_unique<HybridIntegrator>(erk, bdf, HybridOptions{});
  }
  throw std::invalid_argument("engine tests: unknown backend '" + name + "'");
}

/// Two disks in a 10 x 10 periodic box (far from the box edges, so the
/// minimum image is the plain difference). Contacts follow from the overlaps
/// when a DiskSystem is built on it.
inline Packing pair_packing(double sigma_i, double sigma_j, Vec2 r_i, Vec2 r_j, double mu) {
  Packing p;
  p.diameters = {sigma_i, sigma_j};
  p.positions = {r_i, r_j};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = mu;
  return p;
}

/// Centre distance of disks i and j of a packing (minimum image).
inline double distance(const Packing& p, int i, int j) {
  return norm(p.box.separation(p.positions[i], p.positions[j]));
}

/// Advances until `t_end` (reached exactly: the backend stops there), calling
/// `observe(const AdvanceResult&)` after every call to advance(). Returns the
/// number of advance() calls. Throws if more than `max_calls` are needed.
template <class Observer>
long run_until(Integrator& integrator, double t_end, Observer&& observe,
               long max_calls = 10'000'000) {
  long calls = 0;
  while (integrator.time() < t_end) {
    const AdvanceResult a = integrator.advance(t_end);
    ++calls;
    observe(a);
    if (a.status == AdvanceStatus::limit) break;
    if (calls >= max_calls)
      throw std::runtime_error("run_until: more than max_calls advance() calls");
  }
  return calls;
}

inline long run_until(Integrator& integrator, double t_end) {
  return run_until(integrator, t_end, [](const AdvanceResult&) {});
}

/// Advances until the first event or t_end; returns the last AdvanceResult
/// and adds the number of advance() calls to `*calls` if given.
inline AdvanceResult run_to_event(Integrator& integrator, double t_end, long* calls = nullptr) {
  AdvanceResult a{AdvanceStatus::limit, integrator.time()};
  while (integrator.time() < t_end) {
    a = integrator.advance(t_end);
    if (calls) ++*calls;
    if (a.status != AdvanceStatus::step) break;
  }
  return a;
}

}  // namespace jamode::test
