// Minimization to mechanical stability by following the dynamics (SPEC 5).
//
// The packing is relaxed by integrating its equations of motion with a
// backend until the stopping rule holds:
//   strict (default): relative force and torque balance over non-rattlers,
//       max_i |F_i| / <f_n> < force_tol and max_i |tau_i| / <f_n> < force_tol,
//       reached by the dynamics itself;
//   paper: K_max < kinetic_tol (1e-20), the paper's rule. Near jamming onset
//       it can stop a packing still creeping along a soft mode ("false jam").
// Either rule also stops once U/N has fallen below energy_floor (an unjammed
// state whose last overlaps decay exponentially never reaches r = sigma_ij
// in finite time, so no breakage event would end it).
// Caps on steps, integration time, events and wall time end the run with a
// recorded failure and its reason, never a silent stop. Coulomb holds on
// every contact of the result (the DiskSystem keeps it by construction).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "jamode/integrate/integrator.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/disk_system.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

enum class StopRule { strict, paper };

const char* to_string(StopRule rule);

struct MinimizerOptions {
  StopRule rule = StopRule::strict;
  double force_tol = 1e-6;      ///< strict rule: relative force and torque residual
  /// Strict rule: the force and torque tolerances never go below
  /// roundoff_factor * eps * L * K, the rounding error of a contact force
  /// (reached near U_tol, where <f_n> ~ 1e-8; see Residuals::roundoff_force).
  double roundoff_factor = 4.0;
  double kinetic_tol = 1e-20;   ///< paper rule: K_max
  double energy_floor = 1e-20;  ///< stop when U/N falls below this (unjammed)
  std::int64_t max_steps = 20'000'000;
  double max_time = 1e8;         ///< integration time cap (see docs/ENGINE.md, "Caps")
  double max_wall_seconds = 0;   ///< 0: no cap
  void validate() const;
};

enum class MinimizeStatus {
  converged,     ///< the stopping rule held
  unjammed,      ///< U/N fell below energy_floor
  step_cap,      ///< max_steps reached
  time_cap,      ///< max_time reached
  wall_cap,      ///< max_wall_seconds reached
  solver_error,  ///< the integrator failed (flag and message in `reason`)
};

const char* to_string(MinimizeStatus status);

/// Residuals of a state, as the stopping rules see them.
struct Residuals {
  double max_force = 0;        ///< max |F_i| over non-rattlers
  double max_torque = 0;       ///< max |tau_i| over non-rattlers
  double mean_normal_force = 0;
  double rel_force = 0;        ///< max_force / <f_n>
  double rel_torque = 0;       ///< max_torque / <f_n>
  double max_kinetic = 0;      ///< K_max (overdamped velocities, or the state's own)
  double energy_per_disk = 0;  ///< U / N
  double max_coulomb_excess = 0;
  double roundoff_force = 0;   ///< eps L K: rounding error of one contact force
};

struct MinimizeResult {
  Packing packing;
  MinimizeStatus status = MinimizeStatus::converged;
  std::string reason;
  StopRule rule = StopRule::strict;
  double t_end = 0;
  Residuals residuals;
  SolverStats stats;
  bool ok() const {
    return status == MinimizeStatus::converged || status == MinimizeStatus::unjammed;
  }
};

/// Residuals of the system's current packing (and velocities, inertial model),
/// as measure() defines them, computed without allocation once its buffers
/// are sized: the minimizer calls it after every step. With `known` (the
/// integrator's ContactSums of this very state) the pass over the contacts
/// is not made again; the result is the same to the bit.
class ResidualMonitor {
 public:
  Residuals operator()(const DiskSystem& system, const ContactSums* known = nullptr);

 private:
  std::vector<Vec2> force_;
  std::vector<double> torque_;
  std::vector<double> fn_;
  std::vector<int> degree_, offset_, fill_, neighbour_, queue_;
  std::vector<char> rattler_;
};

/// One-off residuals of a system (allocates; see ResidualMonitor).
Residuals residuals_of(const DiskSystem& system);

using IntegratorFactory = std::function<std::unique_ptr<Integrator>()>;

/// Relaxes `packing` with a fresh integrator from `make_integrator`.
MinimizeResult minimize(const Packing& packing, const ModelParams& model,
                        const DiskSystemOptions& system_options,
                        const IntegratorFactory& make_integrator,
                        const MinimizerOptions& options);

}  // namespace jamode
