// Event location over one accepted step, for the SUNDIALS backends.
//
// SUNDIALS' own root finding evaluates every root function, on the solver's
// dense output of the whole state, at each of the 15-20 iterations it needs
// to pin a root down to 100 eps t; on a 16-disk relaxation that was half of
// the wall time (docs/ENGINE.md, "Event location"). A root function of this
// system mostly reads four to five numbers: the positions of one pair, and
// its stretch. So after each step the locator:
//   1. evaluates every root function once, at the end of the step, and finds
//      those that crossed zero in their direction since the step began;
//   2. locates each crossed *local* root on a cubic Hermite interpolant of
//      just the entries it reads (from y and dy/dt at both ends of the step;
//      two right-hand sides per step with an event, none otherwise);
//   3. refines the earliest of them on the solver's dense output of the full
//      state (a few evaluations in a narrow bracket), to SUNDIALS' tolerance
//      100 eps (|t| + |h|), ending on the far side of the root as SUNDIALS
//      does, so the event sees the crossed sign;
//   4. checks the non-local roots (a sliding contact's slip-to-stick rate,
//      which needs every force) at that time and, if one has crossed
//      already, locates it on the dense output instead;
//   5. evaluates every root function at the root and flags all that have
//      crossed by then: simultaneous events are applied together.
// Like SUNDIALS, it cannot see a root function that crosses twice within
// one step.
//
// The dense output of steps 3-5 is the solver's own (ARKStepGetDky,
// CVodeGetDky), or, for ARKODE's explicit methods, the same interpolant
// evaluated here (Interpolant::hermite4). ARKODE's default dense output for
// a 5th-order explicit table is its degree-4 Hermite interpolant: the cubic
// on y and dy/dt at both ends of the step, raised to degree 4 with dy/dt at
// t_new - h/3 taken on that cubic. SUNDIALS 6.4.1 recomputes that extra
// right-hand side at every GetDky call, so locating one event cost about 17
// right-hand sides (measured on an N = 16 shear run: 16.5 dense evaluations
// per event, 35% of all right-hand sides). Here it is computed once per
// step, beside the two end slopes step 2 already needs: three per event.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "jamode/system/disk_system.hpp"

namespace jamode {

class EventLocator {
 public:
  /// The solver's dense output over its last step: the state at t, in the
  /// solver's own storage (valid until the next call).
  using DenseOutput = std::function<const double*(double t)>;

  /// Where the state inside a step comes from: the solver's dense output,
  /// or ARKODE's degree-4 Hermite interpolant built here (see above).
  enum class Interpolant { solver, hermite4 };
  void set_interpolant(Interpolant interpolant) { interpolant_ = interpolant; }

  /// Starts a mode at (t, y): the root values every crossing is judged from.
  void arm(const DiskSystem& system, double t, const double* y);

  /// After a step that ended at (t_new, y_new): if a root function crossed
  /// zero in its direction during the step, applies the event at its time
  /// (DiskSystem::handle_events), sets t to that time and returns true with
  /// what the system did in `outcome`; the caller then restarts its solver.
  /// Otherwise the step end becomes the start of the next check.
  bool apply_next_event(DiskSystem& system, double& t, const double* y_new,
                        const DenseOutput& dense, EventOutcome& outcome);

  /// Dense-output evaluations so far.
  std::int64_t dense_evaluations() const { return dense_evals_; }

 private:
  bool crossed(std::size_t r, double g) const;
  bool locate(const DiskSystem& system, double t_new, const double* y_new,
              const DenseOutput& dense);
  /// Right-hand sides at both ends of the step (once per step).
  void ensure_slopes(const DiskSystem& system, double t_new, const double* y_new);
  /// The degree-4 Hermite interpolant of the step at t (ensure_slopes first).
  const double* hermite4(const DiskSystem& system, double t_new, const double* y_new, double t);

  std::vector<int> direction_;
  double t_old_ = 0.0;
  double t_root_ = 0.0;
  Interpolant interpolant_ = Interpolant::solver;
  bool have_slopes_ = false, have_fa_ = false;
  std::vector<double> y_old_, g_old_, g_new_, f_old_, f_new_, y_root_, f_a_, y_dense_;
  std::vector<int> found_;
  std::vector<std::size_t> crossed_, inputs_;
  std::vector<char> local_;  // per crossed root: reads only root_inputs()
  std::int64_t dense_evals_ = 0;
};

}  // namespace jamode
