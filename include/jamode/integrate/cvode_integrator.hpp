// CVODE BDF backend ("cvode-bdf"): variable-order BDF with Newton iteration
// and the KLU sparse direct solver on the analytic Jacobian (system/jacobian).
//
// The overdamped flow near jamming is stiff (lambda_max / lambda_min ~ 1e4
// and growing): an implicit method takes steps far beyond the explicit
// stability limit 2/lambda_max once the fast modes have relaxed.
//
// Events: CVODE has no Resize. When the state size changes (contacts made or
// broken) the solver is re-created; when only modes flip it is re-initialised
// (CVodeReInit). Both zero CVODE's counters, so the wrapper accumulates them
// first; both drop to order 1, so the last step size is handed over as the
// initial step. The Jacobian is rebuilt for every new mode; the KLU matrix and
// its symbolic analysis are kept while the sparsity pattern is unchanged.
// The maximum order is an option, 5 by default (measured, docs/ENGINE.md
// "BDF order"): on N = 16 compressions order 5 took 1.2-2.3x less time than
// order 2 for the same phi_J to 10 digits, order 1 took 23x more; on the
// N = 32 and 128 relaxation scenes order 5 took 2.5-9x fewer steps than 2.
// The prototype saw an order-3 limit cycle on a near-jamming relaxation that
// an order cap of 2 removed (RELAXATION-NOTES); with events instead of
// kinks it has not recurred here, and --max-order 2 remains available.
// Tolerances as for ARKODE: absolute on positions, stretches (atol) and
// angles (2 atol).
#pragma once

#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "jamode/integrate/event_locator.hpp"
#include "jamode/integrate/integrator.hpp"

namespace jamode {

namespace detail {
template <class Integrator>
struct SundialsCallbacks;  // the C callbacks given to SUNDIALS (src/integrate)
}  // namespace detail

enum class KluOrdering { amd = 0, colamd = 1, natural = 2 };

struct CvodeOptions {
  int max_order = 5;
  double rtol = 0.0;
  double atol = 1e-12;
  double initial_step = 1e-2;
  double max_step = 0.0;  ///< 0: no limit
  KluOrdering ordering = KluOrdering::amd;
  /// Locate events with CVODE's root finder instead of jamode's EventLocator.
  bool sundials_roots = false;
  /// Solve the Newton systems condensed onto the disk unknowns
  /// (system/condensed_newton.hpp) instead of factoring the full I - gamma J.
  bool condensed_newton = true;
  void validate() const;
};

class CvodeIntegrator final : public Integrator {
 public:
  explicit CvodeIntegrator(const CvodeOptions& options);
  ~CvodeIntegrator() override;
  std::string name() const override { return "cvode-bdf"; }
  void initialize(DiskSystem& system, double t0) override;
  AdvanceResult advance(double t_limit) override;
  double time() const override { return t_; }
  SolverStats stats() const override;
  /// The step size the solver would try next (0 before initialize()).
  double current_step() const;
  /// The BDF order (CVodeGetLastOrder) and the length (CVodeGetLastStep) of
  /// the last internal step, read right after it: after an event, those of
  /// the step that crossed it (the restart that follows takes no step). For
  /// step-by-step diagnostics such as validate/failure_atlas's order-cycling
  /// study. Both are 0 before the first step.
  int last_order() const { return last_order_; }
  double last_step() const { return last_step_; }

 private:
  void create();
  void reinitialize();
  void attach_linear_solver(bool pattern_changed);
  void set_roots();
  void harvest_counters();
  AdvanceResult restart_after_event(const EventOutcome& outcome);
  void check(int flag, const char* call);
  [[noreturn]] void fail(int flag, const char* call);

  CvodeOptions options_;
  DiskSystem* system_ = nullptr;
  struct Handles;
  std::unique_ptr<Handles> h_;
  double t_ = 0.0;
  int last_order_ = 0;
  double last_step_ = 0.0;
  std::vector<int> rootsfound_;
  EventLocator locator_;
  std::exception_ptr pending_;
  std::string last_message_;
  SolverStats accumulated_;  // counters of solver instances already re-initialised
  double wall_ = 0.0;
  std::int64_t jac_evals_ = 0;

  friend struct detail::SundialsCallbacks<CvodeIntegrator>;  // the C callbacks
};

}  // namespace jamode
