// Advancing a control parameter in steps with bisection (SPEC 6.1, 6.2):
// the loop shared by compression jamming (control phi, step dphi), shear
// jamming (control gamma, step dgamma) and the unjamming loop of protocol B.
//
// From the last accepted state a trial applies one step to a *copy* of it and
// minimizes; with e = U/N of the minimized trial and U_tol the tolerance:
//   goal jam (compression, shear):
//     e <= U_tol             accept, keep the step (or, with max_step > 0,
//                            double it up to max_step), go on;
//     U_tol < e < 2 U_tol    accept and stop: jammed;
//     e >= 2 U_tol           discard the trial (the accepted state was never
//                            touched: reverting is free) and halve the step.
//   goal unjam (protocol B):
//     accept every trial; stop as soon as e < U_tol: unjammed.
// The step never carries the control past `limit`: the step that would is
// clipped to land on it exactly, and an accepted trial at the limit stops the
// loop (phi_t reached, or gamma_max reached unjammed).
// It also stops, with the reason recorded, on a failed trial (minimization
// not ok), on the step falling below min_relative_step * max(|control|, 1)
// ("bisection step underflow"), and on the cap on trials.
//
// Written as a template over the state so that the logic is tested on a
// synthetic 1-D "energy" as well as run on packings. The paper's rule halves
// the step and then keeps the halved step for the following trials; so does
// this loop by default (SPEC 6.1: the step only ever shrinks). max_step > 0 is
// an experiment, not SPEC: the step grows back after accepted trials, so that a
// run whose jamming point recedes (FIRE at large mu) is not left crawling at a
// step of 1e-8. The rule depends on the step alone, so a run resumes exactly.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "jamode/core/error.hpp"

namespace jamode {

enum class BisectionGoal { jam, unjam };

enum class BisectionStop {
  jammed,            ///< goal jam: U_tol < U/N < 2 U_tol after an accepted trial
  unjammed,          ///< goal unjam: U/N < U_tol after an accepted trial
  limit,             ///< an accepted trial landed on `limit`
  failed,            ///< a trial failed (its reason is recorded)
  step_underflow,    ///< the step fell below the minimum
  trial_cap,         ///< max_trials trials were run
};

const char* to_string(BisectionStop stop);

struct BisectionOptions {
  BisectionGoal goal = BisectionGoal::jam;
  double u_tol = 1e-16;            ///< SPEC 6 default
  double initial_step = 1e-4;      ///< signed: its sign is the direction
  /// The loop stops when |step| < min_relative_step * max(|control|, 1):
  /// phi and gamma are both of order one, and below ~1e-14 relative a step no
  /// longer changes the positions (which are resolved to ~1e-16 L).
  double min_relative_step = 1e-14;
  /// The control never passes it (in the step's direction); infinite: no cap.
  double limit = std::numeric_limits<double>::infinity();
  /// 0 (SPEC 6.1): the step never grows. > 0 (not SPEC): after each trial
  /// accepted below U_tol (goal jam) the step doubles, up to this size.
  double max_step = 0.0;
  std::int64_t max_trials = 1'000'000;
  /// Throws ConfigError naming the bad field; `prefix` names the caller's
  /// options ("shear.").
  void validate(const std::string& prefix = "") const;
};

/// What one trial produced: the minimized state and its U/N, or a failure.
template <class State>
struct BisectionTrial {
  State state;
  double energy_per_disk = 0.0;
  bool ok = true;
  std::string reason;  ///< why it failed
};

struct BisectionCounts {
  std::int64_t trials = 0;      ///< minimizations
  std::int64_t accepted = 0;    ///< accepted steps
  std::int64_t halvings = 0;    ///< reverts
};

template <class State>
struct BisectionResult {
  State state;               ///< the last accepted state (the jammed one when jammed)
  double control = 0.0;      ///< its control value
  /// The step size (signed): at the end, or, as on_accept sees it, the step
  /// the loop applies next.
  double step = 0.0;
  double energy_per_disk = 0.0;  ///< U/N of `state`
  BisectionStop stop = BisectionStop::failed;
  std::string reason;
  BisectionCounts counts;
};

/// A fresh bisection run at `state`: control `control`, U/N `energy_per_disk`,
/// first step `step`, no trials yet.
template <class State>
BisectionResult<State> bisection_start(State state, double control, double energy_per_disk,
                                       double step) {
  BisectionResult<State> r;
  r.state = std::move(state);
  r.control = control;
  r.energy_per_disk = energy_per_disk;
  r.step = step;
  return r;
}

/// Does nothing with an accepted state (the default observer).
struct IgnoreAccepted {
  template <class State>
  void operator()(const BisectionResult<State>&) const {}
};

/// Goes on with a bisection run from where `from` stands: its accepted state,
/// control value, U/N, counts and the (signed, nonzero) step it applies next,
/// as on_accept (advance_with_bisection, below) saw them. Going on from a run's accepted state gives the same
/// trials, counts and result as the run that was never stopped, since a trial
/// depends on the accepted state, the control and the step alone.
/// `options.initial_step` is not used (from.step is the step).
template <class State, class TrialFn, class OnAccept = IgnoreAccepted>
BisectionResult<State> resume_bisection(BisectionResult<State> from, TrialFn&& trial,
                                        const BisectionOptions& options,
                                        OnAccept&& on_accept = {}) {
  options.validate();
  if (!(std::isfinite(from.step) && from.step != 0.0))
    throw ConfigError("bisection: the step to resume with must be finite and nonzero");
  BisectionResult<State> r = std::move(from);
  double step = r.step;
  const double direction = step > 0 ? 1.0 : -1.0;
  auto stop = [&](BisectionStop why, std::string reason) {
    r.stop = why;
    r.reason = std::move(reason);
    r.step = step;
    return std::move(r);
  };
  if (direction * (options.limit - r.control) <= 0.0)
    return stop(BisectionStop::limit, "the start is already at the limit");
  for (;;) {
    if (r.counts.trials >= options.max_trials) {
      std::ostringstream why;
      why << "cap of " << options.max_trials << " minimizations reached at control "
          << r.control;
      return stop(BisectionStop::trial_cap, why.str());
    }
    // Clip the step that would pass the limit so that it lands on it.
    double applied = step;
    bool at_limit = false;
    if (direction * (r.control + step - options.limit) >= 0.0) {
      applied = options.limit - r.control;
      at_limit = true;
    }
    BisectionTrial<State> t = trial(static_cast<const State&>(r.state), r.control, applied);
    ++r.counts.trials;
    if (!t.ok) return stop(BisectionStop::failed, t.reason);
    const double e = t.energy_per_disk;
    auto accept = [&] {
      r.state = std::move(t.state);
      r.control = at_limit ? options.limit : r.control + applied;
      r.energy_per_disk = e;
      ++r.counts.accepted;
    };
    // An accepted state the loop goes on from.
    auto go_on = [&] {
      r.step = step;
      on_accept(static_cast<const BisectionResult<State>&>(r));
    };
    if (options.goal == BisectionGoal::unjam) {
      accept();
      if (e < options.u_tol) return stop(BisectionStop::unjammed, "U/N below U_tol");
      if (at_limit) return stop(BisectionStop::limit, "limit reached before unjamming");
      go_on();
      continue;
    }
    if (e <= options.u_tol) {
      accept();
      if (at_limit) return stop(BisectionStop::limit, "limit reached unjammed");
      if (options.max_step > 0.0)
        step = direction * std::fmin(2.0 * std::fabs(step), options.max_step);
      go_on();
      continue;
    }
    if (e < 2.0 * options.u_tol) {
      accept();
      return stop(BisectionStop::jammed, "U_tol < U/N < 2 U_tol");
    }
    // Overshot: the trial is discarded, the accepted state is untouched.
    ++r.counts.halvings;
    step = 0.5 * (at_limit ? applied : step);
    if (std::fabs(step) < options.min_relative_step * std::fmax(std::fabs(r.control), 1.0)) {
      std::ostringstream why;
      why << "bisection step underflow (step " << step << " at control " << r.control
          << ", last trial U/N " << e << ")";
      return stop(BisectionStop::step_underflow, why.str());
    }
  }
}

/// `trial(accepted, control, step)` applies `step` to a copy of `accepted`
/// (whose control value is `control`), minimizes and returns the result; it
/// must not modify anything the loop relies on. `start` is the accepted state
/// at `control`, with U/N `start_energy`. `on_accept(progress)` sees the run
/// after every accepted trial it goes on from (progress.step: the step it
/// applies next), so that a caller can checkpoint it and resume_bisection()
/// from there exactly; the accepted state it stops at is the result's.
template <class State, class TrialFn, class OnAccept = IgnoreAccepted>
BisectionResult<State> advance_with_bisection(State start, double control, double start_energy,
                                              TrialFn&& trial, const BisectionOptions& options,
                                              OnAccept&& on_accept = {}) {
  options.validate();
  return resume_bisection(bisection_start(std::move(start), control, start_energy,
                                          options.initial_step),
                          std::forward<TrialFn>(trial), options,
                          std::forward<OnAccept>(on_accept));
}

}  // namespace jamode
