#include "condensed_solver.hpp"

#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>

#include "jamode/core/error.hpp"

namespace jamode {

CondensedSolver::CondensedSolver(SUNContext context, int klu_ordering)
    : context_(context), ordering_(klu_ordering) {}

CondensedSolver::~CondensedSolver() { clear(); }

void CondensedSolver::clear() {
  if (shell_) SUNLinSolFreeEmpty(shell_);
  if (klu_) SUNLinSolFree(klu_);
  if (A_) SUNMatDestroy(A_);
  if (bq_) N_VDestroy(bq_);
  if (xq_) N_VDestroy(xq_);
  shell_ = klu_ = nullptr;
  A_ = nullptr;
  bq_ = xq_ = nullptr;
}

bool CondensedSolver::pattern_differs(const DiskSystem& system) const {
  return !newton_ || CondensedNewton(system).pattern() != newton_->pattern();
}

bool CondensedSolver::update(const DiskSystem& system) {
  auto next = std::make_unique<CondensedNewton>(system);
  const bool changed = !newton_ || !A_ || next->pattern() != newton_->pattern();
  newton_ = std::move(next);
  if (!changed) return false;
  clear();
  const SparsePattern& p = newton_->pattern();
  const auto nq = static_cast<sunindextype>(p.n_rows());
  A_ = SUNSparseMatrix(nq, nq, static_cast<sunindextype>(p.nnz()), CSR_MAT, context_);
  bq_ = N_VNew_Serial(nq, context_);
  xq_ = N_VNew_Serial(nq, context_);
  if (!A_ || !bq_ || !xq_) throw IntegrationError("cannot allocate the condensed Newton matrix");
  std::copy(p.row_ptr.begin(), p.row_ptr.end(), SUNSparseMatrix_IndexPointers(A_));
  std::copy(p.col_index.begin(), p.col_index.end(), SUNSparseMatrix_IndexValues(A_));
  klu_ = SUNLinSol_KLU(xq_, A_, context_);
  shell_ = SUNLinSolNewEmpty(context_);
  if (!klu_ || !shell_) throw IntegrationError("cannot create the KLU solver");
  if (SUNLinSol_KLUSetOrdering(klu_, ordering_) != SUNLS_SUCCESS ||
      SUNLinSolInitialize(klu_) != SUNLS_SUCCESS)
    throw IntegrationError("cannot set up the KLU solver");
  shell_->content = this;
  shell_->ops->gettype = &shell_type;
  shell_->ops->getid = &shell_id;
  shell_->ops->initialize = &shell_initialize;
  shell_->ops->setup = &shell_setup;
  shell_->ops->solve = &shell_solve;
  shell_->ops->lastflag = &shell_last_flag;
  return true;
}

bool CondensedSolver::linsys(double t, const double* y, SUNMatrix A, bool jok, double gamma) {
  if (!jok) newton_->evaluate(t, y);
  newton_->form(gamma, SUNSparseMatrix_Data(A));
  gamma_ = gamma;
  return !jok;
}

SUNLinearSolver_Type CondensedSolver::shell_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID CondensedSolver::shell_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
// KLU was initialised when created; SUNDIALS calls this again after every
// (re)initialisation of the integrator, and re-initialising KLU would throw
// its symbolic analysis away.
int CondensedSolver::shell_initialize(SUNLinearSolver) { return SUNLS_SUCCESS; }

int CondensedSolver::shell_setup(SUNLinearSolver S, SUNMatrix A) {
  return SUNLinSolSetup(static_cast<CondensedSolver*>(S->content)->klu_, A);
}

int CondensedSolver::shell_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b,
                                 sunrealtype) {
  auto* self = static_cast<CondensedSolver*>(S->content);
  const double* bp = N_VGetArrayPointer(b);
  self->newton_->condense(self->gamma_, bp, N_VGetArrayPointer(self->bq_));
  const int flag = SUNLinSolSolve(self->klu_, A, self->xq_, self->bq_, 0.0);
  if (flag != SUNLS_SUCCESS) return flag;
  self->newton_->expand(self->gamma_, bp, N_VGetArrayPointer(self->xq_), N_VGetArrayPointer(x));
  return SUNLS_SUCCESS;
}

sunindextype CondensedSolver::shell_last_flag(SUNLinearSolver S) {
  return SUNLinSolLastFlag(static_cast<CondensedSolver*>(S->content)->klu_);
}

}  // namespace jamode
