// ARKODE (ARKStep) backends: explicit Runge-Kutta ("arkode-erk") and
// diagonally implicit Runge-Kutta with Newton iteration and KLU on the
// analytic sparse Jacobian ("arkode-dirk").
//
// A one-step method restarts for free after an event (ARKStepReset keeps the
// step size; Resize keeps the step heuristics), where BDF must rebuild its
// history from order 1: with hundreds of contact events per relaxation that
// is the DIRK's advantage over CVODE. After Resize the KLU matrix and solver
// are rebuilt at the new size and re-attached; after a mode change of the
// same size the Jacobian is rebuilt and the KLU objects are kept while the
// sparsity pattern is unchanged.
//
// Every explicit table runs through ARKStepCreate(f, NULL, ...). SUNDIALS
// 6.4.1's ERKStep wrongly treats every table with c_s = 1 as FSAL and loses
// order with Heun-Euler, ARK324, ARK436, Sayfy-Aburub, ARK548, Verner and
// Fehlberg 13-7-8 (fixed upstream in 6.7.0); ARKStep with fi = NULL keeps
// every table's order, and one wrapper then serves the explicit and the
// implicit methods alike.
//
// Tolerances are absolute by default: positions are of order L, so a
// relative tolerance on them would allow errors far above the overlaps near
// jamming (~1e-8). atol applies to positions and tangential stretches (both
// lengths) and atol * 2 / sigma_s to angles (an angle times the lever arm
// sigma/2 is a length); velocities in the inertial model get atol too.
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

struct ArkodeOptions {
  bool implicit = false;                               ///< DIRK (true) or ERK
  std::string table = "ARKODE_DORMAND_PRINCE_7_4_5";  ///< ERK table name
  std::string implicit_table = "ARKODE_ARK324L2SA_DIRK_4_2_3";  ///< DIRK table name
  int klu_ordering = 0;                                ///< 0 AMD, 1 COLAMD, 2 natural
  /// DIRK: solve the Newton systems condensed onto the disk unknowns
  /// (system/condensed_newton.hpp) instead of factoring the full I - gamma J.
  bool condensed_newton = true;
  double rtol = 0.0;
  double atol = 1e-12;
  double initial_step = 1e-2;  ///< avoids h0 collapse at zero components (xi = 0)
  double max_step = 0.0;       ///< 0: no limit
  /// Locate events with SUNDIALS' root finder instead of jamode's
  /// EventLocator (the same roots to 100 eps t; kept for cross-checks).
  bool sundials_roots = false;
  void validate() const;
};

class ArkodeIntegrator final : public Integrator {
 public:
  explicit ArkodeIntegrator(const ArkodeOptions& options);
  ~ArkodeIntegrator() override;
  std::string name() const override {
    return options_.implicit ? "arkode-dirk" : "arkode-erk";
  }
  void initialize(DiskSystem& system, double t0) override;
  AdvanceResult advance(double t_limit) override;
  double time() const override { return t_; }
  SolverStats stats() const override;
  /// The step size the solver would try next (0 before initialize()).
  double current_step() const;
  /// The length of the last internal step (ARKStepGetLastStep), also when an
  /// event or t_limit cut the step that advance() returned; 0 before the
  /// first step. For diagnostics such as validate/failure_atlas's grazing
  /// contacts, which a step longer than the contact misses.
  double last_step() const;

 private:
  void create(double t0);
  void restart(bool size_changed);
  void set_tolerances();
  void set_roots();
  void attach_linear_solver(bool rebuild);
  void check(int flag, const char* call);
  [[noreturn]] void fail(int flag, const char* call);

  ArkodeOptions options_;
  DiskSystem* system_ = nullptr;
  struct Handles;
  std::unique_ptr<Handles> h_;
  double t_ = 0.0;
  double t_stop_ = 0.0;
  bool stop_set_ = false;
  std::vector<int> rootsfound_;
  EventLocator locator_;
  std::exception_ptr pending_;
  std::string last_message_;
  SolverStats accumulated_;
  double wall_ = 0.0;
  std::int64_t jac_evals_ = 0;

  friend struct detail::SundialsCallbacks<ArkodeIntegrator>;  // the C callbacks
};

/// The explicit tables selectable by name (ARKODE_* enum spelling).
std::vector<std::string> arkode_erk_tables();
/// The implicit (DIRK) tables selectable by name.
std::vector<std::string> arkode_dirk_tables();
/// The length of the real stability interval [-b, 0] of an explicit table:
/// the largest b with |R(z)| <= 1 on all of [-b, 0], R the stability
/// polynomial of the table's solution weights (3.31 for Dormand-Prince 5).
/// Throws ConfigError for an unknown name.
double real_stability_boundary(const std::string& erk_table);

}  // namespace jamode
