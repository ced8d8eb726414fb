// The integrator interface: one per backend, all driving a DiskSystem.
//
// A backend advances the system one internal step at a time. When a step
// crosses a mode boundary it stops at the root, lets the DiskSystem apply the
// discrete change (handle_events) and restarts itself (Reset when the state
// size is unchanged, Resize or re-creation when contacts appeared or
// vanished). After every call the system's Packing holds the current state.
// Statistics are cumulative over restarts.
//
// No exception crosses a SUNDIALS callback: callbacks catch, remember the
// exception and return an error code; the backend rethrows it, or throws an
// IntegrationError carrying the solver's flag name, the time and message.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "jamode/system/disk_system.hpp"

namespace jamode {

struct SolverStats {
  std::int64_t steps = 0;         ///< accepted internal steps
  std::int64_t failed_steps = 0;  ///< error-test and convergence failures
  std::int64_t rhs_evals = 0;     ///< right-hand-side evaluations (counted in DiskSystem)
  std::int64_t root_evals = 0;    ///< root-function evaluations (counted in DiskSystem)
  std::int64_t jac_evals = 0;
  std::int64_t lin_setups = 0;
  std::int64_t lin_solves = 0;    ///< Newton iterations (one linear solve each)
  std::int64_t restarts = 0;      ///< Reset calls after events
  std::int64_t resizes = 0;       ///< Resize / re-creation after contact changes
  EventCounts events;
  double wall_seconds = 0.0;
  SolverStats& operator+=(const SolverStats& o);
};

enum class AdvanceStatus {
  step,     ///< one internal step taken
  event,    ///< stopped at a mode change, which was applied
  limit,    ///< reached t_limit
};

struct AdvanceResult {
  AdvanceStatus status = AdvanceStatus::step;
  double t = 0.0;
};

/// Adds the wall time of its scope to `total` (each backend's own clock).
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total) {}
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;
  ~ScopedTimer() {
    total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double& total_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// A fixed-step backend's next step: dt, or the remainder that lands exactly
/// on t_limit (instead of leaving a sliver of a step after it).
struct FixedStep {
  double h;
  bool last;
};
inline FixedStep fixed_step(double t, double t_limit, double dt) {
  const double remaining = t_limit - t;
  const bool last = remaining <= dt * (1.0 + 1e-9);
  return {last ? remaining : dt, last};
}

/// The contact sums of the state a backend last published, when its own step
/// formed them there (the fixed-step backends evaluate the forces at the new
/// state as part of the step): the same numbers, bit for bit and summed in the
/// same order, as a fresh pass over the published Packing gives, so the
/// minimizer's residual check need not make that pass again.
struct ContactSums {
  const std::vector<Vec2>* force = nullptr;   ///< net force on each disk
  const std::vector<double>* torque = nullptr;
  const std::vector<double>* fn = nullptr;    ///< per contact, in Packing::contacts order
  double energy = 0.0;                        ///< U_n + U_t, summed in contact order
  double max_coulomb_excess = 0.0;            ///< max(0, max_c Kt|xi_c| - mu f_n,c)
};

/// What a fixed-step backend keeps of each state's force pass for ContactSums.
struct ContactTotals {
  std::vector<double> fn;
  double energy = 0.0;
  double max_coulomb_excess = 0.0;
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Backend name as the command line spells it ("arkode-erk", "verlet", ...).
  virtual std::string name() const = 0;
  /// Binds to `system` (which must outlive the integrator) at time t0.
  virtual void initialize(DiskSystem& system, double t0) = 0;
  /// One internal step, or less if an event or t_limit comes first.
  virtual AdvanceResult advance(double t_limit) = 0;
  virtual double time() const = 0;
  virtual SolverStats stats() const = 0;
  /// The sums at the published state, if the backend has them (else null).
  virtual const ContactSums* published_sums() const { return nullptr; }
};

}  // namespace jamode
