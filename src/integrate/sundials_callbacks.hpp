// The C callbacks that ArkodeIntegrator and CvodeIntegrator hand to SUNDIALS,
// written once for both. An exception never escapes into SUNDIALS: it is kept
// in the integrator's pending_ and the callback returns -1 (unrecoverable), so
// the integrator rethrows it after the failed SUNDIALS call (its fail()).
// Private to the integrate module (SUNDIALS types).
#pragma once

#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <exception>
#include <string>

namespace jamode::detail {

/// Integrator: ArkodeIntegrator or CvodeIntegrator, which befriend this and
/// have system_, h_ (with jacobian and condensed), jac_evals_, pending_ and
/// last_message_. `data` is always the integrator (the user data SUNDIALS is
/// given).
template <class Integrator>
struct SundialsCallbacks {
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<Integrator*>(data);
    return guarded(self, [&] {
      self->system_->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
    });
  }

  static int roots(sunrealtype t, N_Vector y, sunrealtype* g, void* data) {
    auto* self = static_cast<Integrator*>(data);
    return guarded(self, [&] { self->system_->roots(t, N_VGetArrayPointer(y), g); });
  }

  static int jacobian(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix J, void* data,
                      N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Integrator*>(data);
    return guarded(self, [&] {
      ++self->jac_evals_;
      self->h_->jacobian->write_csr(SUNSparseMatrix_IndexPointers(J),
                                    SUNSparseMatrix_IndexValues(J), SUNSparseMatrix_Data(J), t,
                                    N_VGetArrayPointer(y));
    });
  }

  /// ARKStepSetLinSysFn's signature (with a mass matrix M, unused).
  static int arkode_linsys(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix A,
                           SUNMatrix /*M*/, sunbooleantype jok, sunbooleantype* jcur,
                           sunrealtype gamma, void* data, N_Vector, N_Vector, N_Vector) {
    return linsys(t, y, A, jok, jcur, gamma, data);
  }

  /// CVodeSetLinSysFn's signature.
  static int cvode_linsys(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix A,
                          sunbooleantype jok, sunbooleantype* jcur, sunrealtype gamma,
                          void* data, N_Vector, N_Vector, N_Vector) {
    return linsys(t, y, A, jok, jcur, gamma, data);
  }

  static void error(int /*code*/, const char* module, const char* function, char* msg,
                    void* data) {
    auto* self = static_cast<Integrator*>(data);
    self->last_message_ = std::string(module) + "::" + function + ": " + msg;
  }

 private:
  template <class Body>
  static int guarded(Integrator* self, Body&& body) {
    try {
      body();
      return 0;
    } catch (...) {
      self->pending_ = std::current_exception();
      return -1;
    }
  }

  // The condensed Newton matrix R(gamma) (condensed_solver.hpp); *jcur says
  // whether the Jacobian was evaluated afresh.
  static int linsys(sunrealtype t, N_Vector y, SUNMatrix A, sunbooleantype jok,
                    sunbooleantype* jcur, sunrealtype gamma, void* data) {
    auto* self = static_cast<Integrator*>(data);
    return guarded(self, [&] {
      const bool evaluated = self->h_->condensed->linsys(t, N_VGetArrayPointer(y), A, jok, gamma);
      if (evaluated) ++self->jac_evals_;
      *jcur = evaluated ? SUNTRUE : SUNFALSE;
    });
  }
};

}  // namespace jamode::detail
