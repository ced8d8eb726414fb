#include "jamode/integrate/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.hpp>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "jamode/core/error.hpp"
#include "jamode/system/jacobian.hpp"
#include "condensed_solver.hpp"
#include "sundials_callbacks.hpp"

namespace jamode {

void CvodeOptions::validate() const {
  std::ostringstream msg;
  if (max_order < 1 || max_order > 5) msg << "cvode max_order must lie in 1..5 (got " << max_order << ")";
  else if (!(rtol >= 0 && rtol < 1)) msg << "rtol must lie in [0, 1) (got " << rtol << ")";
  else if (!(atol > 0 && std::isfinite(atol))) msg << "atol must be > 0 (got " << atol << ")";
  else if (!(initial_step >= 0)) msg << "initial_step must be >= 0 (got " << initial_step << ")";
  else if (!(max_step >= 0)) msg << "max_step must be >= 0 (got " << max_step << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

struct CvodeIntegrator::Handles {
  sundials::Context context;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  N_Vector dense = nullptr;  // the dense output at a trial root time
  void* mem = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  std::unique_ptr<Jacobian> jacobian;
  std::unique_ptr<CondensedSolver> condensed;  // instead of A, LS, jacobian
  ~Handles() { clear(); }
  void clear_linear_solver() {
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    LS = nullptr;
    A = nullptr;
    condensed.reset();
  }
  void clear() {
    if (mem) CVodeFree(&mem);
    clear_linear_solver();
    if (y) N_VDestroy(y);
    if (abstol) N_VDestroy(abstol);
    if (dense) N_VDestroy(dense);
    mem = nullptr;
    y = abstol = dense = nullptr;
  }
};

using Callbacks = detail::SundialsCallbacks<CvodeIntegrator>;

CvodeIntegrator::CvodeIntegrator(const CvodeOptions& options)
    : options_(options), h_(std::make_unique<Handles>()) {
  options_.validate();
}

CvodeIntegrator::~CvodeIntegrator() = default;

[[noreturn]] void CvodeIntegrator::fail(int flag, const char* call) {
  if (pending_) {
    auto e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  std::ostringstream msg;
  msg << name() << ": " << call << " failed with " << CVodeGetReturnFlagName(flag) << " at t = "
      << t_;
  if (!last_message_.empty()) msg << " (" << last_message_ << ")";
  throw IntegrationError(msg.str());
}

void CvodeIntegrator::check(int flag, const char* call) {
  if (flag < 0) fail(flag, call);
}

namespace {

// CVODE's own counters of the current solver instance, added to `s`.
void add_cvode_counters(void* mem, SolverStats& s) {
  long steps = 0, etf = 0, ncf = 0, setups = 0, iters = 0;
  CVodeGetNumSteps(mem, &steps);
  CVodeGetNumErrTestFails(mem, &etf);
  CVodeGetNumNonlinSolvConvFails(mem, &ncf);
  CVodeGetNumLinSolvSetups(mem, &setups);
  CVodeGetNumNonlinSolvIters(mem, &iters);
  s.steps += steps;
  s.failed_steps += etf + ncf;
  s.lin_setups += setups;
  s.lin_solves += iters;
}

}  // namespace

void CvodeIntegrator::harvest_counters() {
  // ReInit and re-creation zero CVODE's counters: keep them first.
  if (h_->mem) add_cvode_counters(h_->mem, accumulated_);
}

void CvodeIntegrator::set_roots() {
  if (!options_.sundials_roots) {
    if (h_->dense && N_VGetLength(h_->dense) != N_VGetLength(h_->y)) {
      N_VDestroy(h_->dense);
      h_->dense = nullptr;
    }
    if (!h_->dense) h_->dense = N_VClone(h_->y);
    if (!h_->dense) throw IntegrationError(name() + ": cannot allocate the dense-output vector");
    locator_.arm(*system_, t_, N_VGetArrayPointer(h_->y));
    return;
  }
  rootsfound_.assign(system_->n_roots(), 0);
  check(CVodeRootInit(h_->mem, static_cast<int>(system_->n_roots()), &Callbacks::roots),
        "CVodeRootInit");
  std::vector<int> dir = system_->root_directions();
  check(CVodeSetRootDirection(h_->mem, dir.data()), "CVodeSetRootDirection");
  check(CVodeSetNoInactiveRootWarn(h_->mem), "CVodeSetNoInactiveRootWarn");
}

void CvodeIntegrator::attach_linear_solver(bool pattern_changed) {
  const auto n = static_cast<sunindextype>(system_->size());
  if (options_.condensed_newton) {
    if (!h_->condensed)
      h_->condensed =
          std::make_unique<CondensedSolver>(h_->context, static_cast<int>(options_.ordering));
    if (h_->condensed->update(*system_) || pattern_changed) {
      check(CVodeSetLinearSolver(h_->mem, h_->condensed->solver(), h_->condensed->matrix()),
            "CVodeSetLinearSolver");
      check(CVodeSetLinSysFn(h_->mem, &Callbacks::cvode_linsys), "CVodeSetLinSysFn");
    }
    return;
  }
  if (pattern_changed || !h_->A) {
    h_->clear_linear_solver();
    h_->A = SUNSparseMatrix(n, n, static_cast<sunindextype>(h_->jacobian->nnz()), CSR_MAT,
                            h_->context);
    h_->LS = SUNLinSol_KLU(h_->y, h_->A, h_->context);
    if (!h_->A || !h_->LS) throw IntegrationError(name() + ": cannot create the KLU solver");
    check(SUNLinSol_KLUSetOrdering(h_->LS, static_cast<int>(options_.ordering)),
          "SUNLinSol_KLUSetOrdering");
    check(CVodeSetLinearSolver(h_->mem, h_->LS, h_->A), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(h_->mem, &Callbacks::jacobian), "CVodeSetJacFn");
  }
}

void CvodeIntegrator::create() {
  harvest_counters();
  h_->clear();
  const auto n = static_cast<sunindextype>(system_->size());
  h_->y = N_VNew_Serial(n, h_->context);
  system_->pack_state(N_VGetArrayPointer(h_->y));
  h_->mem = CVodeCreate(CV_BDF, h_->context);
  if (!h_->mem) throw IntegrationError(name() + ": CVodeCreate failed");
  check(CVodeInit(h_->mem, &Callbacks::rhs, t_, h_->y), "CVodeInit");
  check(CVodeSetUserData(h_->mem, this), "CVodeSetUserData");
  check(CVodeSetErrHandlerFn(h_->mem, &Callbacks::error, this), "CVodeSetErrHandlerFn");
  h_->abstol = N_VNew_Serial(n, h_->context);
  double* a = N_VGetArrayPointer(h_->abstol);
  const std::size_t dof = system_->dof_per_disk();
  for (std::size_t k = 0; k < system_->size(); ++k)
    a[k] = (k < system_->n_disks() * dof && system_->frictional() && k % dof == 2)
               ? 2.0 * options_.atol
               : options_.atol;
  check(CVodeSVtolerances(h_->mem, options_.rtol, h_->abstol), "CVodeSVtolerances");
  check(CVodeSetMaxOrd(h_->mem, options_.max_order), "CVodeSetMaxOrd");
  if (options_.max_step > 0) check(CVodeSetMaxStep(h_->mem, options_.max_step), "CVodeSetMaxStep");
  if (!options_.condensed_newton) h_->jacobian = std::make_unique<Jacobian>(*system_);
  attach_linear_solver(true);
  set_roots();
}

void CvodeIntegrator::reinitialize() {
  // Same size: keep the solver, hand over the step size, refresh the mode.
  sunrealtype h = 0;
  CVodeGetCurrentStep(h_->mem, &h);
  harvest_counters();
  system_->pack_state(N_VGetArrayPointer(h_->y));
  check(CVodeReInit(h_->mem, t_, h_->y), "CVodeReInit");
  if (h > 0) check(CVodeSetInitStep(h_->mem, h), "CVodeSetInitStep");
  bool changed = false;  // the condensed solver finds out itself
  if (!options_.condensed_newton) {
    auto jacobian = std::make_unique<Jacobian>(*system_);
    changed = jacobian->pattern() != h_->jacobian->pattern();
    h_->jacobian = std::move(jacobian);
  }
  attach_linear_solver(changed);
  set_roots();
}

void CvodeIntegrator::initialize(DiskSystem& system, double t0) {
  if (system.inertial())
    throw ConfigError("cvode-bdf integrates the overdamped model only");
  accumulated_ = SolverStats{};
  jac_evals_ = 0;
  wall_ = 0.0;
  system_ = &system;
  t_ = t0;
  last_order_ = 0;
  last_step_ = 0.0;
  h_->clear();
  create();
  if (options_.initial_step > 0)
    check(CVodeSetInitStep(h_->mem, options_.initial_step), "CVodeSetInitStep");
}

AdvanceResult CvodeIntegrator::advance(double t_limit) {
  const ScopedTimer timer(wall_);
  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (!(t_limit > t_)) return {AdvanceStatus::limit, t_};
  if (std::isfinite(t_limit)) check(CVodeSetStopTime(h_->mem, t_limit), "CVodeSetStopTime");
  sunrealtype tret = t_;
  const int flag = CVode(h_->mem, t_limit, h_->y, &tret, CV_ONE_STEP);
  if (flag < 0) fail(flag, "CVode");
  t_ = tret;
  // Read now: a restart after an event below re-initialises CVODE.
  CVodeGetLastOrder(h_->mem, &last_order_);
  CVodeGetLastStep(h_->mem, &last_step_);
  if (!options_.sundials_roots) {
    const auto dense = [this](double t) {
      check(CVodeGetDky(h_->mem, t, 0, h_->dense), "CVodeGetDky");
      return static_cast<const double*>(N_VGetArrayPointer(h_->dense));
    };
    EventOutcome outcome;
    if (locator_.apply_next_event(*system_, t_, N_VGetArrayPointer(h_->y), dense, outcome)) {
      return restart_after_event(outcome);
    }
  }
  if (flag == CV_ROOT_RETURN) {
    check(CVodeGetRootInfo(h_->mem, rootsfound_.data()), "CVodeGetRootInfo");
    const EventOutcome outcome =
        system_->handle_events(t_, N_VGetArrayPointer(h_->y), rootsfound_.data());
    return restart_after_event(outcome);
  }
  system_->unpack_state(N_VGetArrayPointer(h_->y));
  return {flag == CV_TSTOP_RETURN ? AdvanceStatus::limit : AdvanceStatus::step, t_};
}

AdvanceResult CvodeIntegrator::restart_after_event(const EventOutcome& outcome) {
  if (outcome.size_changed) {
    sunrealtype h = 0;
    CVodeGetCurrentStep(h_->mem, &h);
    create();
    if (h > 0) check(CVodeSetInitStep(h_->mem, h), "CVodeSetInitStep");
    ++accumulated_.resizes;
  } else {
    reinitialize();
    ++accumulated_.restarts;
  }
  return {AdvanceStatus::event, t_};
}

double CvodeIntegrator::current_step() const {
  sunrealtype h = 0;
  if (h_->mem) CVodeGetCurrentStep(h_->mem, &h);
  return h;
}


SolverStats CvodeIntegrator::stats() const {
  SolverStats s = accumulated_;
  if (h_->mem) add_cvode_counters(h_->mem, s);
  s.jac_evals = jac_evals_;
  if (system_) {
    s.rhs_evals = system_->rhs_evaluations();
    s.root_evals = system_->root_evaluations();
    s.events = system_->event_counts();
  }
  s.wall_seconds = wall_;
  return s;
}

}  // namespace jamode
