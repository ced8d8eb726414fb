// FIRE 2.0 ("fire"): a fast minimizer, NOT the protocol's dynamics.
//
// FIRE finds *a* mechanically stable state, but not the one the protocol's
// dynamics (the overdamped flow, or the damped inertial model) would reach
// from the same start: its inertia, velocity mixing and resets take a
// different path through the energy landscape, and with friction the path
// decides the tangential stretches too. RELAXATION-NOTES.md measured 7-11
// distinct end states among the fast methods on one start. Every result a
// caller obtains with this backend must be labelled as FIRE-relaxed.
//
// Algorithm: Guenole, Noehring, Vaid, Houlle, Xie, Prakash, Bitzek,
// "Assessment and optimization of the fast inertial relaxation engine (FIRE)
// for energy minimization in atomistic simulations and its implementation in
// LAMMPS", Comput. Mater. Sci. 175 (2020) 109584, Algorithm 2 (FIRE 2.0 with
// semi-implicit Euler). Each call of advance() is one iteration:
//   P = sum_i (F_i . v_i + tau_i omega_i)         (skipped on the first step, v = 0)
//   P > 0:  N+ += 1, N- = 0;  if N+ > n_delay: dt = min(f_inc dt, dt_max), alpha *= f_alpha
//   P <= 0: N+ = 0, N- += 1;  N- > n_p_negative_max aborts (IntegrationError);
//           unless initial_delay and fewer than n_delay steps were taken:
//               dt = f_dec dt if that stays >= dt_min;  alpha = alpha0
//           half step back: x -= (h/2) v, theta -= (h/2) omega, xi -= (h/2) w,
//               with h the length of the last step, then v = omega = 0
//   kick:   v += dt F / m,  omega += dt tau / I
//   mix:    u = (1 - alpha) u + alpha |u| g / |g|     (see below)
//   drift:  x += dt v, theta += dt omega, xi += dt w   (w at the midpoint of the drift)
// There is no drag: FIRE is a minimizer, and its own velocity control does
// the damping.
//
// Mixing in the mass-weighted space. The generalized velocity and force are
//     u = (sqrt(m) v_i, sqrt(I_i) omega_i)_i,   g = (F_i / sqrt(m), tau_i / sqrt(I_i))_i,
// with m and I_i = m sigma_i^2 / 8 from ModelParams. In the coordinates
// q = (sqrt(m) x, sqrt(I) theta) the kick is u += dt g with g = -dU/dq, so
// this is the textbook FIRE with unit masses in q: |u|^2 = 2 E_kin, u . g = P,
// and the mixing is independent of the units of angles. In the disk variables
//     v_i     <- (1 - alpha) v_i     + alpha (|u|/|g|) F_i / m,
//     omega_i <- (1 - alpha) omega_i + alpha (|u|/|g|) tau_i / I_i.
// The stability limit of the kick-drift pair is dt < 2 / sqrt(lambda_max) of
// the mass-weighted Hessian, ~0.9 for m = 1 at the packing fractions of
// interest; the rotational modes of frictional packings are stiffer. The
// prototype of RELAXATION-NOTES.md (FIRE 2006, velocity Verlet, no half
// step back) stalled with dt_max = 1.0. This FIRE 2.0 does not: past the
// limit the unstable mode turns P negative within a step or two, and the
// resets held dt at 0.68-0.91 (N = 32 and 128, phi = 0.86, mu = 0 and 0.5)
// even with dt_max = 1e3; but dt_max = 0.5 converged with 1.4-7x fewer
// force evaluations than 0.9, hence the default. dt_max scales with sqrt(m).
//
// Contacts: as in the verlet backend (the paper's DEM rule, shared code in
// src/integrate/discrete_contacts): contacts follow the geometry after every
// move (new ones start at xi = 0), xi is advanced with the relative
// tangential velocity w of the velocities that move the disks, and the
// Coulomb reset (Kt|xi| > mu f_n: xi = sign(xi) mu f_n / Kt, sliding) is
// applied after every move, the half step back included. The power P is then
// -dU/dt along sticking motion (SPEC section 3), so the P <= 0 test means
// what it does in FIRE.
//
// Time: t advances by the length of every drift (the half step back does not
// count backwards); it is a fictitious time with no physical meaning.
//
// Divergence: a non-finite velocity, or one that would move a disk (or its
// rim) more than half a small diameter in one step, throws IntegrationError
// naming "fire", the step, dt and dt_max; the DiskSystem then still holds the
// state published by the last successful advance() (the integrator itself
// must be initialized again). An absurd dt_max makes the step grow into this.
//
// Statistics: steps are kick-drift steps; rhs_evals counts force evaluations
// (one per step, one per half step back, one at initialize()); failed_steps
// counts the P <= 0 resets (FIRE's rejected steps: each undoes half of the
// last move), also available as uphill_resets().
//
// Like the verlet backend, the state lives here between steps and is copied
// into the DiskSystem (positions, angles, contacts, velocities) after every
// call; the DiskSystem's own event bookkeeping is not updated, so another
// backend taking over must call normalize_modes() first.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/cell_list.hpp"
#include "jamode/integrate/integrator.hpp"

namespace jamode {

/// FIRE 2.0 parameters (Guenole et al. 2020, Table 1 values unless noted).
struct FireOptions {
  double dt = 0.05;           ///< initial step, in units of sqrt(m sigma_s / K)
  double dt_max = 0.5;        ///< largest step; keep below the stability limit ~0.9 (m = 1)
  double dt_min = 1e-4;       ///< dt is not decreased below this
  int n_delay = 20;           ///< P > 0 steps before dt may grow (and alpha shrink)
  bool initial_delay = true;  ///< no dt decrease on P <= 0 during the first n_delay steps
  double alpha0 = 0.25;       ///< mixing parameter after a reset
  double f_alpha = 0.99;      ///< alpha *= f_alpha when dt grows
  double f_inc = 1.1;         ///< dt growth factor
  double f_dec = 0.5;         ///< dt reduction factor on P <= 0
  std::int64_t n_p_negative_max = 2000;  ///< consecutive P <= 0 steps that abort the run
  double skin = 0.3;                     ///< neighbour-list skin, in small diameters
  void validate() const;
};

class FireIntegrator final : public Integrator {
 public:
  explicit FireIntegrator(const FireOptions& options);
  std::string name() const override { return "fire"; }
  /// Requires a system built with DiskSystemOptions::dynamics = Dynamics::inertial
  /// (for m, I and the velocities the stopping rules judge) and without drives
  /// (ConfigError otherwise). Starts from rest whatever the system's
  /// velocities; contacts are made to follow the geometry (existing ones keep
  /// xi) and the Coulomb reset is applied at t0.
  void initialize(DiskSystem& system, double t0) override;
  /// One FIRE iteration; its step is shortened to land on t_limit.
  AdvanceResult advance(double t_limit) override;
  double time() const override { return t_; }
  SolverStats stats() const override;
  /// Forces, f_n and U at the published state, formed by the step itself.
  const ContactSums* published_sums() const override { return published_ ? &sums_ : nullptr; }

  /// The step the next iteration starts from (before its P test).
  double dt() const { return dt_; }
  /// The current mixing parameter.
  double alpha() const { return alpha_; }
  /// Number of P <= 0 resets (half step back and v = 0) so far.
  std::int64_t uphill_resets() const { return resets_; }

 private:
  struct State {
    std::vector<Vec2> position;  // wrapped
    std::vector<double> angle;
    std::vector<Vec2> velocity;
    std::vector<double> spin;
    std::vector<Vec2> force;
    std::vector<double> torque;
    std::vector<Contact> contacts;  // sorted by (i, j)
    ContactTotals totals;  // f_n, U, Coulomb excess at this state
  };

  double power() const;
  /// P <= 0 branch: the half step back into now_, then v = omega = 0.
  void step_back(EventCounts& events);
  /// Kick, mix and drift from now_ into trial_; throws on divergence.
  void step(double h, EventCounts& events);
  /// trial_ := now_ moved by h times trial_'s velocities (which the caller
  /// has set): positions, angles, stretches, contacts, reset, forces.
  void move(double h, EventCounts& events);
  void rebuild_neighbours(const std::vector<Vec2>& positions);
  std::int64_t runaway_disk(const State& s, double h) const;
  [[noreturn]] void diverged(std::int64_t disk, double h) const;
  [[noreturn]] void stalled() const;
  void publish();

  FireOptions options_;
  DiskSystem* system_ = nullptr;
  bool frictional_ = false;
  double mass_ = 1.0;
  double max_step_length_ = 0.5;  // 0.5 sigma_s: a larger move per step is divergence
  std::vector<double> inertia_;   // I_i
  std::vector<double> half_diameter_;

  State now_;
  State trial_;
  ContactSums sums_;        // views of now_, set by publish()
  bool published_ = false;  // now_ is the state the system holds
  std::vector<Vec2> midpoint_;       // midpoint of the drift, for the stretch update
  std::vector<double> advanced_xi_;  // xi of now_.contacts after the stretch update

  CellList cells_;
  std::vector<CandidatePair> neighbours_;
  std::vector<Vec2> build_positions_;
  double cutoff_ = 0.0;

  // FIRE's controller
  double dt_ = 0.0;
  double alpha_ = 0.0;
  double last_step_ = 0.0;  // length of the drift that produced now_.velocity
  std::int64_t n_positive_ = 0;
  std::int64_t n_negative_ = 0;

  double t_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t force_evals_ = 0;
  std::int64_t resets_ = 0;
  EventCounts events_;
  double wall_ = 0.0;
};

}  // namespace jamode
