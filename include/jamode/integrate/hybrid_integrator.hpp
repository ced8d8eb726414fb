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
// The switch rule: every `window` accepted ERK steps the potential energy U
// and the force balance max_i |F_i| / <f_n> are compared with their values
// one window earlier. While either fell by the factor `decay`, ERK is making
// progress: an unjammed trial relaxing to U = 0 (U falls, the relative
// balance stays ~0.3-1 as the decay is self-similar), or a dense packing
// relaxing at U/N ~ 1e-4 (U levels off, the balance improves). A window with
// more than `max_events` events also stays on ERK: BDF restarts at order 1
// after each (an energy-and-balance rule alone handed the dense relaxation
// scenes to BDF in their eventful transient and cost 25x there). When none
// of the three holds, the flow has slowed to a creep or ERK has reached its
// floor, and the rest of the run is handed to BDF, once, at the current
// state and time, with ERK's last step as BDF's first.
#pragma once

#include <memory>

#include "jamode/integrate/arkode_integrator.hpp"
#include "jamode/integrate/cvode_integrator.hpp"

namespace jamode {

struct HybridOptions {
  std::int64_t window = 200;  ///< accepted ERK steps between energy checks
  double decay = 0.1;         ///< switch if U fell by less than this factor
  std::int64_t max_events = 2;  ///< ... and the window had at most this many events
  void validate() const;
};

class HybridIntegrator final : public Integrator {
 public:
  HybridIntegrator(const ArkodeOptions& erk, const CvodeOptions& bdf,
                   const HybridOptions& options);
  ~HybridIntegrator() override;
  std::string name() const override { return "erk-bdf"; }
  void initialize(DiskSystem& system, double t0) override;
  AdvanceResult advance(double t_limit) override;
  double time() const override;
  SolverStats stats() const override;
  /// Whether the run has been handed to BDF (and at what time).
  bool switched() const { return static_cast<bool>(bdf_); }
  double switch_time() const { return switch_time_; }

  /// What the switch rule watches.
  struct Progress {
    double energy = 0.0;     ///< U
    double rel_force = 0.0;  ///< max_i |F_i| / <f_n>
    std::int64_t events = 0; ///< events so far
  };

 private:
  void switch_to_bdf();

  ArkodeOptions erk_options_;
  CvodeOptions bdf_options_;
  HybridOptions options_;
  DiskSystem* system_ = nullptr;
  std::unique_ptr<ArkodeIntegrator> erk_;
  std::unique_ptr<CvodeIntegrator> bdf_;
  std::int64_t steps_since_check_ = 0;
  Progress at_check_;
  double switch_time_ = 0.0;
};

}  // namespace jamode
