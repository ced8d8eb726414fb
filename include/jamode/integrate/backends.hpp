// Backends by name: the one place that maps a command-line name to an
// Integrator, the model it integrates and its options.
#pragma once

#include <string>
#include <vector>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"
#include "jamode/integrate/euler_integrator.hpp"
#include "jamode/integrate/fire_integrator.hpp"
#include "jamode/integrate/hybrid_integrator.hpp"
#include "jamode/integrate/verlet_integrator.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode {

struct BackendOptions {
  std::string name = "erk-bdf";  ///< see backend_names()
  ArkodeOptions arkode;
  CvodeOptions cvode;
  VerletOptions verlet;
  EulerOptions euler;  ///< fixed-step overdamped baseline
  FireOptions fire;  ///< a minimizer, not the dynamics: callers label its packings
  HybridOptions hybrid;  ///< erk-bdf: when ERK hands over to BDF
  /// Sets the absolute and relative tolerances of every adaptive backend.
  void set_tolerances(double atol, double rtol) {
    arkode.atol = cvode.atol = atol;
    arkode.rtol = cvode.rtol = rtol;
  }
  /// Event location of every SUNDIALS backend: SUNDIALS' root finder (true)
  /// or jamode's EventLocator (false, the default).
  void set_sundials_roots(bool on) { arkode.sundials_roots = cvode.sundials_roots = on; }
  /// Sets the step of every fixed-step backend (verlet, euler).
  void set_time_step(double dt) { verlet.dt = euler.dt = dt; }
  /// Kahan-compensated drift in every fixed-step backend (verlet, euler).
  void set_compensated_drift(bool on) { verlet.compensated = euler.compensated = on; }
  /// KLU fill-reducing ordering of the implicit backends: "amd", "colamd", "natural".
  void set_klu_ordering(const std::string& ordering);
  /// Newton systems of the implicit backends: "condensed" onto the disk
  /// unknowns (the default; system/condensed_newton.hpp) or "full".
  void set_newton_matrix(const std::string& matrix);
  /// The absolute tolerance of the selected backend (0 for fixed-step ones).
  double atol() const;
  void validate() const;
};

/// Names accepted by --integrator.
std::vector<std::string> backend_names();

/// The model a backend integrates (verlet and fire run the inertial model).
Dynamics dynamics_of(const BackendOptions& options);

/// DiskSystem options that suit a backend: its model, and for ARKODE a
/// re-stick margin of 10 atol on the stretches.
DiskSystemOptions system_options_for(const BackendOptions& options,
                                     DiskSystemOptions base = {});

/// A factory of fresh integrators for `options`.
IntegratorFactory make_integrator_factory(const BackendOptions& options);

}  // namespace jamode
