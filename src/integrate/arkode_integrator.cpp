#include "jamode/integrate/arkode_integrator.hpp"

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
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

// ERKStep integrates an explicit table with less work per step than ARKStep
// (one RHS fewer for a first-same-as-last table, fewer vector operations),
// but 6.4.1's ERKStep treats every table with c_s = 1 as first-same-as-last
// (SUNDIALS.md 1.1): it is used only for the tables it integrates correctly,
// and ARKStep with fi = NULL for the others. STEP(Name, ...) calls
// ERKStepName or ARKStepName on the current memory.
#define STEP(name, ...) (h_->erk ? ERKStep##name(__VA_ARGS__) : ARKStep##name(__VA_ARGS__))

namespace {
bool erkstep_integrates(const std::string& table) {
  return table == "ARKODE_DORMAND_PRINCE_7_4_5" || table == "ARKODE_BOGACKI_SHAMPINE_4_2_3" ||
         table == "ARKODE_ZONNEVELD_5_3_4" || table == "ARKODE_CASH_KARP_6_4_5" ||
         table == "ARKODE_FEHLBERG_6_4_5";
}
}  // namespace

SolverStats& SolverStats::operator+=(const SolverStats& o) {
  steps += o.steps;
  failed_steps += o.failed_steps;
  rhs_evals += o.rhs_evals;
  root_evals += o.root_evals;
  jac_evals += o.jac_evals;
  lin_setups += o.lin_setups;
  lin_solves += o.lin_solves;
  restarts += o.restarts;
  resizes += o.resizes;
  events += o.events;
  wall_seconds += o.wall_seconds;
  return *this;
}

std::vector<std::string> arkode_erk_tables() {
  return {"ARKODE_HEUN_EULER_2_1_2",     "ARKODE_BOGACKI_SHAMPINE_4_2_3",
          "ARKODE_ARK324L2SA_ERK_4_2_3", "ARKODE_ZONNEVELD_5_3_4",
          "ARKODE_ARK436L2SA_ERK_6_3_4", "ARKODE_SAYFY_ABURUB_6_3_4",
          "ARKODE_CASH_KARP_6_4_5",      "ARKODE_FEHLBERG_6_4_5",
          "ARKODE_DORMAND_PRINCE_7_4_5", "ARKODE_ARK548L2SA_ERK_8_4_5",
          "ARKODE_VERNER_8_5_6",         "ARKODE_FEHLBERG_13_7_8",
          "ARKODE_ARK437L2SA_ERK_7_3_4", "ARKODE_ARK548L2SAb_ERK_8_4_5"};
}

std::vector<std::string> arkode_dirk_tables() {
  return {"ARKODE_SDIRK_2_1_2",           "ARKODE_BILLINGTON_3_3_2",
          "ARKODE_TRBDF2_3_3_2",          "ARKODE_KVAERNO_4_2_3",
          "ARKODE_ARK324L2SA_DIRK_4_2_3", "ARKODE_CASH_5_2_4",
          "ARKODE_CASH_5_3_4",            "ARKODE_SDIRK_5_3_4",
          "ARKODE_KVAERNO_5_3_4",         "ARKODE_ARK436L2SA_DIRK_6_3_4",
          "ARKODE_KVAERNO_7_4_5",         "ARKODE_ARK548L2SA_DIRK_8_4_5",
          "ARKODE_ARK437L2SA_DIRK_7_3_4", "ARKODE_ARK548L2SAb_DIRK_8_4_5",
          "ARKODE_ESDIRK324L2SA_4_2_3",   "ARKODE_ESDIRK325L2SA_5_2_3",
          "ARKODE_ESDIRK32I5L2SA_5_2_3",  "ARKODE_ESDIRK436L2SA_6_3_4",
          "ARKODE_ESDIRK43I6L2SA_6_3_4",  "ARKODE_QESDIRK436L2SA_6_3_4",
          "ARKODE_ESDIRK437L2SA_7_3_4",   "ARKODE_ESDIRK547L2SA_7_4_5",
          "ARKODE_ESDIRK547L2SA2_7_4_5"};
}

void ArkodeOptions::validate() const {
  std::ostringstream msg;
  bool known = false;
  for (const auto& t : arkode_erk_tables()) known = known || t == table;
  bool known_implicit = false;
  for (const auto& t : arkode_dirk_tables()) known_implicit = known_implicit || t == implicit_table;
  if (!known) msg << "table '" << table << "' is not an embedded ARKODE ERK table";
  else if (!known_implicit)
    msg << "implicit table '" << implicit_table << "' is not an embedded ARKODE DIRK table";
  else if (klu_ordering < 0 || klu_ordering > 2)
    msg << "klu_ordering must be 0 (AMD), 1 (COLAMD) or 2 (natural) (got " << klu_ordering << ")";
  else if (!(rtol >= 0 && rtol < 1)) msg << "rtol must lie in [0, 1) (got " << rtol << ")";
  else if (!(atol > 0 && std::isfinite(atol))) msg << "atol must be > 0 (got " << atol << ")";
  else if (!(initial_step >= 0)) msg << "initial_step must be >= 0 (got " << initial_step << ")";
  else if (!(max_step >= 0)) msg << "max_step must be >= 0 (got " << max_step << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

struct ArkodeIntegrator::Handles {
  sundials::Context context;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  N_Vector dense = nullptr;  // the dense output at a trial root time
  void* mem = nullptr;
  bool erk = false;  // mem is an ERKStep (else ARKStep) memory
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
    if (mem) erk ? ERKStepFree(&mem) : ARKStepFree(&mem);
    clear_linear_solver();
    if (y) N_VDestroy(y);
    if (abstol) N_VDestroy(abstol);
    if (dense) N_VDestroy(dense);
    mem = nullptr;
    y = abstol = dense = nullptr;
  }
};

using Callbacks = detail::SundialsCallbacks<ArkodeIntegrator>;

ArkodeIntegrator::ArkodeIntegrator(const ArkodeOptions& options)
    : options_(options), h_(std::make_unique<Handles>()) {
  options_.validate();
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

[[noreturn]] void ArkodeIntegrator::fail(int flag, const char* call) {
  if (pending_) {
    auto e = pending_;
    pending_ = nullptr;
    std::rethrow_exception(e);
  }
  std::ostringstream msg;
  msg << name() << ": " << call << " failed with " << (h_->erk ? ERKStepGetReturnFlagName(flag) : ARKStepGetReturnFlagName(flag))
      << " at t = "
      << t_;
  if (!last_message_.empty()) msg << " (" << last_message_ << ")";
  throw IntegrationError(msg.str());
}

void ArkodeIntegrator::check(int flag, const char* call) {
  if (flag < 0) fail(flag, call);
}

void ArkodeIntegrator::set_tolerances() {
  const std::size_t n = system_->size();
  if (h_->abstol) N_VDestroy(h_->abstol);
  h_->abstol = N_VNew_Serial(static_cast<sunindextype>(n), h_->context);
  double* a = N_VGetArrayPointer(h_->abstol);
  const std::size_t dof = system_->dof_per_disk();
  const bool frictional = system_->frictional();
  for (std::size_t i = 0; i < system_->n_disks(); ++i)
    for (std::size_t k = 0; k < dof; ++k) {
      // angle (and spin) components: atol * 2 / sigma_s, lengths: atol
      const bool angular = frictional && (k == 2 || k == 5);
      a[i * dof + k] = angular ? 2.0 * options_.atol : options_.atol;
    }
  for (std::size_t k = system_->n_disks() * dof; k < n; ++k) a[k] = options_.atol;
  check(STEP(SVtolerances, h_->mem, options_.rtol, h_->abstol), "ARKStepSVtolerances");
}

void ArkodeIntegrator::set_roots() {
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
  check(STEP(RootInit, h_->mem, static_cast<int>(system_->n_roots()), &Callbacks::roots),
        "ARKStepRootInit");
  std::vector<int> dir = system_->root_directions();
  check(STEP(SetRootDirection, h_->mem, dir.data()), "ARKStepSetRootDirection");
  check(STEP(SetNoInactiveRootWarn, h_->mem), "ARKStepSetNoInactiveRootWarn");
}

void ArkodeIntegrator::create(double t0) {
  h_->clear();
  const std::size_t n = system_->size();
  h_->y = N_VNew_Serial(static_cast<sunindextype>(n), h_->context);
  system_->pack_state(N_VGetArrayPointer(h_->y));
  h_->erk = !options_.implicit && erkstep_integrates(options_.table);
  if (h_->erk)
    h_->mem = ERKStepCreate(&Callbacks::rhs, t0, h_->y, h_->context);
  else if (options_.implicit)
    h_->mem = ARKStepCreate(nullptr, &Callbacks::rhs, t0, h_->y, h_->context);
  else
    h_->mem = ARKStepCreate(&Callbacks::rhs, nullptr, t0, h_->y, h_->context);
  if (!h_->mem) throw IntegrationError(name() + ": ARKStepCreate failed");
  check(STEP(SetUserData, h_->mem, this), "ARKStepSetUserData");
  check(STEP(SetErrHandlerFn, h_->mem, &Callbacks::error, this), "ARKStepSetErrHandlerFn");
  if (h_->erk) {
    check(ERKStepSetTableName(h_->mem, options_.table.c_str()), "ERKStepSetTableName");
    // ARKODE's dense output for a 5th-order table is its degree-4 Hermite
    // interpolant, which the event locator evaluates itself at a third of the
    // cost in right-hand sides (event_locator.hpp); it agrees with
    // ERKStepGetDky to 4.4e-15 (measured over 1.4e8 entries of an N = 16
    // compression, positions up to L ~ 5: rounding).
    ARKodeButcherTable table = ARKodeButcherTable_LoadERKByName(options_.table.c_str());
    const bool fifth_order = table && table->q == 5;
    if (table) ARKodeButcherTable_Free(table);
    locator_.set_interpolant(fifth_order ? EventLocator::Interpolant::hermite4
                                         : EventLocator::Interpolant::solver);
  } else {
    locator_.set_interpolant(EventLocator::Interpolant::solver);
    if (options_.implicit)
      check(ARKStepSetTableName(h_->mem, options_.implicit_table.c_str(), "ARKODE_ERK_NONE"),
            "ARKStepSetTableName");
    else
      check(ARKStepSetTableName(h_->mem, "ARKODE_DIRK_NONE", options_.table.c_str()),
            "ARKStepSetTableName");
  }
  attach_linear_solver(true);
  set_tolerances();
  if (options_.initial_step > 0)
    check(STEP(SetInitStep, h_->mem, options_.initial_step), "ARKStepSetInitStep");
  if (options_.max_step > 0)
    check(STEP(SetMaxStep, h_->mem, options_.max_step), "ARKStepSetMaxStep");
  set_roots();
}

void ArkodeIntegrator::initialize(DiskSystem& system, double t0) {
  // One integration per initialize(): counters start from zero and stay
  // cumulative over the restarts that events cause.
  accumulated_ = SolverStats{};
  wall_ = 0.0;
  jac_evals_ = 0;
  if (options_.implicit && system.inertial())
    throw ConfigError("arkode-dirk integrates the overdamped model only");
  system_ = &system;
  t_ = t0;
  create(t0);
}

void ArkodeIntegrator::attach_linear_solver(bool rebuild) {
  if (!options_.implicit) return;
  if (options_.condensed_newton) {
    if (rebuild) h_->clear_linear_solver();
    if (!h_->condensed)
      h_->condensed = std::make_unique<CondensedSolver>(h_->context, options_.klu_ordering);
    if (h_->condensed->update(*system_) || rebuild) {
      check(ARKStepSetLinearSolver(h_->mem, h_->condensed->solver(), h_->condensed->matrix()),
            "ARKStepSetLinearSolver");
      check(ARKStepSetLinSysFn(h_->mem, &Callbacks::arkode_linsys), "ARKStepSetLinSysFn");
    }
    return;
  }
  auto jacobian = std::make_unique<Jacobian>(*system_);
  // Keep the KLU objects (and KLU's symbolic analysis) while the pattern holds.
  rebuild = rebuild || !h_->jacobian || jacobian->pattern() != h_->jacobian->pattern();
  h_->jacobian = std::move(jacobian);
  if (!rebuild) return;
  h_->clear_linear_solver();
  const auto n = static_cast<sunindextype>(system_->size());
  h_->A = SUNSparseMatrix(n, n, static_cast<sunindextype>(h_->jacobian->nnz()), CSR_MAT,
                          h_->context);
  h_->LS = SUNLinSol_KLU(h_->y, h_->A, h_->context);
  if (!h_->A || !h_->LS) throw IntegrationError(name() + ": cannot create the KLU solver");
  check(SUNLinSol_KLUSetOrdering(h_->LS, options_.klu_ordering), "SUNLinSol_KLUSetOrdering");
  check(ARKStepSetLinearSolver(h_->mem, h_->LS, h_->A), "ARKStepSetLinearSolver");
  check(ARKStepSetJacFn(h_->mem, &Callbacks::jacobian), "ARKStepSetJacFn");
}

void ArkodeIntegrator::restart(bool size_changed) {
  // ARKStepReset does not initialise a newly attached linear solver (its
  // RESET_INIT path skips it), so an implicit method whose Jacobian pattern
  // changed goes through Resize even at the same size.
  if (!size_changed && options_.implicit &&
      (options_.condensed_newton
           ? h_->condensed && h_->condensed->pattern_differs(*system_)
           : h_->jacobian && Jacobian(*system_).pattern() != h_->jacobian->pattern()))
    size_changed = true;
  if (size_changed) {
    N_Vector y = N_VNew_Serial(static_cast<sunindextype>(system_->size()), h_->context);
    system_->pack_state(N_VGetArrayPointer(y));
    check(STEP(Resize, h_->mem, y, 1.0, t_, nullptr, nullptr), "ARKStepResize");
    N_VDestroy(h_->y);
    h_->y = y;
    set_tolerances();
    // Resize recreated the Newton solver; the matrix and KLU must follow.
    attach_linear_solver(true);
    ++accumulated_.resizes;
  } else {
    system_->pack_state(N_VGetArrayPointer(h_->y));
    check(STEP(Reset, h_->mem, t_, h_->y), "ARKStepReset");
    attach_linear_solver(false);
    ++accumulated_.restarts;
  }
  set_roots();
}

AdvanceResult ArkodeIntegrator::advance(double t_limit) {
  const ScopedTimer timer(wall_);

  if (!system_) throw IntegrationError(name() + ": advance() before initialize()");
  if (!(t_limit > t_)) return {AdvanceStatus::limit, t_};
  if (std::isfinite(t_limit)) check(STEP(SetStopTime, h_->mem, t_limit), "ARKStepSetStopTime");
  sunrealtype tret = t_;
  const int flag = STEP(Evolve, h_->mem, t_limit, h_->y, &tret, ARK_ONE_STEP);
  if (flag < 0) fail(flag, "ARKStepEvolve");
  t_ = tret;
  if (!options_.sundials_roots) {
    const auto dense = [this](double t) {
      check(STEP(GetDky, h_->mem, t, 0, h_->dense), "ARKStepGetDky");
      return static_cast<const double*>(N_VGetArrayPointer(h_->dense));
    };
    EventOutcome outcome;
    if (locator_.apply_next_event(*system_, t_, N_VGetArrayPointer(h_->y), dense, outcome)) {
      restart(outcome.size_changed);
      return {AdvanceStatus::event, t_};
    }
  }
  if (flag == ARK_ROOT_RETURN) {
    check(STEP(GetRootInfo, h_->mem, rootsfound_.data()), "ARKStepGetRootInfo");
    const EventOutcome outcome =
        system_->handle_events(t_, N_VGetArrayPointer(h_->y), rootsfound_.data());
    restart(outcome.size_changed);
    return {AdvanceStatus::event, t_};
  }
  system_->unpack_state(N_VGetArrayPointer(h_->y));
  return {flag == ARK_TSTOP_RETURN ? AdvanceStatus::limit : AdvanceStatus::step, t_};
}

double real_stability_boundary(const std::string& erk_table) {
  const std::vector<std::string> known = arkode_erk_tables();
  if (std::find(known.begin(), known.end(), erk_table) == known.end())
    throw ConfigError("'" + erk_table + "' is not an embedded ARKODE ERK table");
  ARKodeButcherTable table = ARKodeButcherTable_LoadERKByName(erk_table.c_str());
  if (!table) throw ConfigError("'" + erk_table + "' could not be loaded");
  const int s = table->stages;
  std::vector<double> k(static_cast<std::size_t>(s));
  // R(z) = 1 + z b^T K with K_i = 1 + z sum_{j<i} a_ij K_j (explicit: A strictly lower).
  auto amplification = [&](double z) {
    double r = 1.0;
    for (int i = 0; i < s; ++i) {
      double ki = 1.0;
      for (int j = 0; j < i; ++j) ki += z * table->A[i][j] * k[static_cast<std::size_t>(j)];
      k[static_cast<std::size_t>(i)] = ki;
      r += z * table->b[i] * ki;
    }
    return std::fabs(r);
  };
  constexpr double dz = 1e-3;
  double boundary = 0.0;
  while (boundary < 100.0 && amplification(-(boundary + dz)) <= 1.0 + 1e-12) boundary += dz;
  ARKodeButcherTable_Free(table);
  return boundary;
}

double ArkodeIntegrator::current_step() const {
  sunrealtype h = 0;
  if (h_->mem) STEP(GetCurrentStep, h_->mem, &h);
  return h;
}

double ArkodeIntegrator::last_step() const {
  sunrealtype h = 0;
  if (h_->mem) STEP(GetLastStep, h_->mem, &h);
  return h;
}

SolverStats ArkodeIntegrator::stats() const {
  SolverStats s = accumulated_;
  if (h_->mem) {
    long steps = 0, attempts = 0;
    STEP(GetNumSteps, h_->mem, &steps);
    STEP(GetNumStepAttempts, h_->mem, &attempts);
    s.steps += steps;
    s.failed_steps += attempts - steps;
    if (options_.implicit) {
      long setups = 0, iters = 0;
      ARKStepGetNumLinSolvSetups(h_->mem, &setups);
      ARKStepGetNumNonlinSolvIters(h_->mem, &iters);
      s.lin_setups += setups;
      s.lin_solves += iters;
    }
  }
  s.jac_evals = jac_evals_;
  if (system_) {
    s.rhs_evals = system_->rhs_evaluations();
    s.root_evals = system_->root_evaluations();
    s.events = system_->event_counts();
  }
  s.wall_seconds = wall_;
  return s;
}

#undef STEP

}  // namespace jamode
