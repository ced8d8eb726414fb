// KLU on the condensed Newton matrix R (system/condensed_newton.hpp), behind
// SUNDIALS' matrix-based linear-solver interface, for CVODE and ARKStep.
//
// The integrator attaches matrix() and solver() and installs a linear-system
// function (CVodeSetLinSysFn / ARKStepSetLinSysFn) that calls linsys(): the
// SUNMatrix SUNDIALS holds is R(gamma), of the disk unknowns only, and the
// solver is a shell that condenses the right-hand side, solves with KLU on R
// and expands the solution to the full state (disks, then stretches).
// SUNDIALS never reads A itself when a linear-system function is supplied.
// Private to the integrate module (SUNDIALS types).
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

#include <memory>

#include "jamode/system/condensed_newton.hpp"

namespace jamode {

class CondensedSolver {
 public:
  CondensedSolver(SUNContext context, int klu_ordering);
  ~CondensedSolver();
  CondensedSolver(const CondensedSolver&) = delete;
  CondensedSolver& operator=(const CondensedSolver&) = delete;

  /// Takes a snapshot of `system`'s mode. Returns true when the pattern of R
  /// changed and matrix() and solver() were replaced: attach them again.
  /// KLU keeps its symbolic analysis while the pattern holds.
  bool update(const DiskSystem& system);
  /// Whether update(system) would replace the objects.
  bool pattern_differs(const DiskSystem& system) const;

  SUNMatrix matrix() const { return A_; }
  SUNLinearSolver solver() const { return shell_; }

  /// The linear-system function: R(gamma) into A, J re-evaluated at (t, y)
  /// unless `jok`. Returns whether J was evaluated.
  bool linsys(double t, const double* y, SUNMatrix A, bool jok, double gamma);

 private:
  static SUNLinearSolver_Type shell_type(SUNLinearSolver);
  static SUNLinearSolver_ID shell_id(SUNLinearSolver);
  static int shell_initialize(SUNLinearSolver);
  static int shell_setup(SUNLinearSolver S, SUNMatrix A);
  static int shell_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype);
  static sunindextype shell_last_flag(SUNLinearSolver S);
  void clear();

  SUNContext context_;
  int ordering_;
  std::unique_ptr<CondensedNewton> newton_;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver klu_ = nullptr;    // KLU on R
  SUNLinearSolver shell_ = nullptr;  // what SUNDIALS sees; owns nothing
  N_Vector bq_ = nullptr, xq_ = nullptr;
  double gamma_ = 0.0;  // the gamma R was formed with
};

}  // namespace jamode
