// The faithful default for protocols ("erk-bdf"): ARKODE's explicit
// Runge-Kutta while the flow is eventful, CVODE's BDF once it has slowed.
//
// Both integrate the same overdamped ODE to the same absolute tolerance, with
// the same event detection, so the switch does not change which trajectory
// is followed (beyond the tolerance); it changes only what it costs.
// - ERK restarts for free after an event (a one-step method keeps its step
//   size), where BDF falls back to order 1 and needs ~20-40 steps to climb
//   back: an unjammed trial of a compression has ~20 stick/slip and breakage
//   events, and there ERK took ~200 steps where BDF took ~700-800
//   (docs/ENGINE.md, "Protocol cost").
// - Near a jammed endpoint the flow is stiff and slow: ERK's step is held at
//   its stability limit and its force residual floors at the tolerance (it
//   hit a 2e7-step cap at relative residual 5e-6), where BDF converges in a
//   few dozen steps.
// Two switch rules, either of which hands the rest of the run to BDF, once,
// at the current state and time, with ERK's last step as BDF's first:
// - Stiffness: every `stiff_window` ERK steps, the mean step of the window
//   times an estimate of the Jacobian's spectral radius rho (power iteration,
//   jacobian.hpp) is compared with the explicit table's real stability
//   interval (3.31 for Dormand-Prince). At `stiff_fraction` of it or more,
//   ERK's step is set by stability, not accuracy: an unjammed trial at
//   phi = 0.78 decays along a mode of rate ~0.03 while rho ~ 4.4 holds ERK
//   at h ~ 0.7 (h rho = 3.1) for 1100 of its 1460 steps, where BDF's step
//   grows to 15 (docs/ENGINE.md, "Stiffness switch").
// - Stall: every `window` accepted ERK steps the potential energy U and the
//   force balance max_i |F_i| / <f_n> are compared with their values one
//   window earlier. While either fell by the factor `decay`, ERK is making
//   progress: an unjammed trial relaxing to U = 0 (U falls, the relative
//   balance stays ~0.3-1 as the decay is self-similar), or a dense packing
//   relaxing at U/N ~ 1e-4 (U levels off, the balance improves). When
//   neither did, the flow has slowed to a creep or ERK has reached its floor.
// Neither rule fires in a window with more than `max_events` events: BDF
// restarts at order 1 after each (an energy-and-balance rule alone handed the
// dense relaxation scenes to BDF in their eventful transient and cost 25x
// there). For the same reason a BDF phase that meets more than
// `return_events` events within `return_window` of its steps can hand the run back to ERK, at
// the current state and time with BDF's step as ERK's first; the rules above
// then apply again. (A contact change re-creates CVODE and refactors KLU
// from scratch, and BDF climbs back from order 1.)
#pragma once

#include <memory>
#include <string>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"

namespace jamode {

struct HybridOptions {
  std::int64_t window = 200;  ///< accepted ERK steps between energy checks
  double decay = 0.1;         ///< switch if U fell by less than this factor
  std::int64_t max_events = 2;  ///< ... and the window had at most this many events
  std::int64_t stiff_window = 50;  ///< ERK steps between stiffness checks (0: never)
  double stiff_fraction = 0.6;     ///< switch at mean h * rho >= this * stability interval
  /// BDF steps per event count (0: never return to ERK). Off by default: on
  /// the N = 32 compression (seed 1) and the N = 128 relaxation scene it
  /// changed neither phi_J nor the cost beyond noise (docs/ENGINE.md).
  std::int64_t return_window = 0;
  std::int64_t return_events = 2;  ///< ... when a window has more events than this
  void validate() const;
};

class HybridIntegrator final : public Integrator {
 public:
  /// `stability_interval`: the ERK table's real_stability_boundary(), or 0
  /// to compute it here.
  HybridIntegrator(const ArkodeOptions& erk, const CvodeOptions& bdf,
                   const HybridOptions& options, double stability_interval = 0.0);
  ~HybridIntegrator() override;
  std::string name() const override { return "erk-bdf"; }
  void initialize(DiskSystem& system, double t0) override;
  AdvanceResult advance(double t_limit) override;
  double time() const override;
  SolverStats stats() const override;
  /// Whether the run has been handed to BDF at least once (and first when, and why:
  /// "stiff" or "stalled").
  bool switched() const { return switches_to_bdf_ > 0; }
  double switch_time() const { return switch_time_; }
  const std::string& switch_reason() const { return switch_reason_; }
  /// Whether BDF is integrating now.
  bool on_bdf() const { return static_cast<bool>(bdf_); }
  /// Hand-overs so far, each way.
  std::int64_t switches_to_bdf() const { return switches_to_bdf_; }
  std::int64_t returns_to_erk() const { return returns_to_erk_; }

  /// What the switch rule watches.
  struct Progress {
    double energy = 0.0;     ///< U
    double rel_force = 0.0;  ///< max_i |F_i| / <f_n>
    std::int64_t events = 0; ///< events so far
  };

 private:
  void switch_to_bdf(const char* reason);
  void return_to_erk();
  void start_erk(double t0, double initial_step);
  bool stiff_now();

  ArkodeOptions erk_options_;
  CvodeOptions bdf_options_;
  HybridOptions options_;
  DiskSystem* system_ = nullptr;
  std::unique_ptr<ArkodeIntegrator> erk_;
  std::unique_ptr<CvodeIntegrator> bdf_;
  std::int64_t steps_since_check_ = 0;
  Progress at_check_;
  double switch_time_ = 0.0;
  std::string switch_reason_;
  double stability_interval_ = 0.0;  // of the ERK table
  std::int64_t calls_since_stiff_check_ = 0;
  double stiff_check_time_ = 0.0;
  std::int64_t stiff_check_events_ = 0;
  std::int64_t bdf_calls_ = 0;          // in the current window of the BDF phase
  std::int64_t bdf_window_events_ = 0;  // event count at the window's start
  std::int64_t switches_to_bdf_ = 0;
  std::int64_t returns_to_erk_ = 0;
  SolverStats finished_;  // integrator-own counters of the phases that ended
};

}  // namespace jamode
