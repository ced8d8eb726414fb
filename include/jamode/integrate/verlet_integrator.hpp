// Fixed-step velocity Verlet on the inertial model ("verlet"), with the
// paper's discrete Coulomb reset: the reference the event-driven ARKODE
// backends are checked against.
//
// Equations (SPEC sections 3 and 4; m = b_n = 1, I_i = m sigma_i^2 / 8,
// b_t,i = b_n sigma_i^2 / 8 from ModelParams):
//     m dv_i/dt = F_i - b_n v_i,    I_i domega_i/dt = tau_i - b_t,i omega_i,
//     dxi/dt = w = (v_i - v_j).t - (r/2)(omega_i + omega_j)   per contact.
// One step of length h:
//     v'     = v + (h / 2m)(F - b_n v)                  half kick, explicit drag
//     x     += h v'                                      drift (positions wrapped)
//     xi    += h w(x + (h/2) v', v')                     midpoint stretch update
//     contacts := pairs with r < sigma_ij at the new x   (new ones xi = 0)
//     if Kt|xi| > mu f_n:  xi = sign(xi) mu f_n / Kt, sliding; else sticking
//     F, tau at the new x and xi
//     v      = (v' + (h / 2m) F) / (1 + b_n h / 2m)      half kick, implicit drag
// and the same for theta and omega with I_i and b_t,i. The explicit and the
// implicit half kick of the drag compose to the trapezoidal rule, so the
// scheme stays second order in h with the drag, and the implicit half keeps
// the drag itself unconditionally stable; the springs need h well below
// 2 / omega_max (omega_max^2 ~ 2 z K / (m sigma)). Measured for N = 32 at
// phi = 0.86: dt = 0.7 still runs from a random start, dt = 1.5 diverges
// even near balance; the default 0.05 leaves a wide margin for accuracy.
//
// Unlike the ARKODE backends this one does not stop at mode changes: contact
// creation and breakage and the Coulomb projection happen at the end of each
// step, as in the paper's DEM. The contact set therefore lags the geometry by
// up to one step. Measured against ARKODE (validate/cross_check, docs/
// VALIDATION.md): creation and breakage (a kink in f_n) and the projection at
// stick -> slip and slip -> stick cost O(h^2) in the step where they happen,
// so motions through them stay second order, as smooth stretches are
// (tests/integrate checks those); but a contact created sticking starts at
// xi = 0 at the step's end, where the continuous model has already stretched
// it by w (t_{n+1} - t_c), an O(h) offset that the sticking spring keeps, so a
// run through such a creation is first order.
//
// Divergence (a non-finite value, or a disk moving more than half a small
// diameter in one step, far past the stability limit) throws IntegrationError
// naming "verlet", the time, the step and dt; the DiskSystem then still holds
// the last finite state, because a step is computed into a trial buffer and
// only published once it has passed the checks.
//
// The state lives here between steps (two buffers swapped per step, so the
// step loops do not allocate) and is copied into the DiskSystem's packing and
// velocities after every step. The DiskSystem's own event bookkeeping (its
// neighbour list, candidates and root layout) is not updated: another backend
// taking over the same DiskSystem must call normalize_modes() first.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/cell_list.hpp"
#include "jamode/integrate/integrator.hpp"

namespace jamode {

struct VerletOptions {
  double dt = 0.05;   ///< fixed time step, in units of b_n sigma_s / K
  double skin = 0.3;  ///< neighbour-list skin, in small diameters
  /// Carry each drift's rounding error into the next (Kahan summation of
  /// x += h v). Plain drift loses a move h|v| below half an ulp of x: near
  /// jamming (<f_n> ~ 1e-8) a residual force of 1e-14 moves a disk at
  /// x ~ 4 by 5e-16 per dt = 0.05 step, under the ulp, so the disks stop
  /// with forces unbalanced and the strict rule cannot be met at any dt
  /// (docs/ENGINE.md, "Verlet's drift below an ulp"). Off by default: the
  /// paper's method is plain drift, and its rule (K_max < 1e-20) stops at
  /// speeds far above this.
  bool compensated = false;
  void validate() const;
};

class VerletIntegrator final : public Integrator {
 public:
  explicit VerletIntegrator(const VerletOptions& options);
  std::string name() const override { return "verlet"; }
  /// Requires a system built with DiskSystemOptions::dynamics = Dynamics::inertial
  /// and without drives (ConfigError otherwise). Contacts are made to follow the
  /// geometry (existing ones keep xi) and the Coulomb reset is applied at t0.
  void initialize(DiskSystem& system, double t0) override;
  /// One step of dt, or the shorter step that lands on t_limit.
  AdvanceResult advance(double t_limit) override;
  double time() const override { return t_; }
  SolverStats stats() const override;
  /// Forces, f_n and U at the published state, formed by the step itself.
  const ContactSums* published_sums() const override { return published_ ? &sums_ : nullptr; }

 private:
  /// Everything a step changes; `now_` is the accepted state, `trial_` the next.
  struct State {
    std::vector<Vec2> position;  // wrapped
    std::vector<double> angle;
    std::vector<Vec2> velocity;
    std::vector<double> spin;
    std::vector<Vec2> force;
    std::vector<double> torque;
    std::vector<Contact> contacts;  // sorted by (i, j)
    ContactTotals totals;           // f_n, U, Coulomb excess at this state
    std::vector<Vec2> carry;        // rounding error of position (compensated drift; empty: plain)
  };

  void step(double h);
  void advance_stretches(double h);
  void find_contacts(EventCounts& events);
  /// Coulomb reset of every contact of `s`, then its forces and torques.
  void reset_and_compute_forces(State& s, EventCounts& events);
  void rebuild_neighbours(const std::vector<Vec2>& positions);
  bool needs_rebuild(const std::vector<Vec2>& positions) const;
  /// Index of the first disk whose velocity or rim speed |omega| sigma/2 is
  /// non-finite or would carry it more than max_step_length_ in one dt; -1 if none.
  std::int64_t runaway_disk(const State& s) const;
  [[noreturn]] void diverged(std::int64_t disk, const char* where, double h);
  void publish();

  VerletOptions options_;
  DiskSystem* system_ = nullptr;
  ContactLaw law_;
  bool frictional_ = false;
  double mass_ = 1.0;
  double drag_ = 1.0;
  double max_step_length_ = 0.5;  // 0.5 sigma_s: a larger move per step is divergence
  std::vector<double> inertia_;   // I_i
  std::vector<double> rot_drag_;  // b_t,i
  std::vector<double> half_diameter_;

  State now_;
  State trial_;
  ContactSums sums_;        // views of now_, set by publish()
  bool published_ = false;  // now_ is the state the system holds
  std::vector<Vec2> midpoint_;       // x + (h/2) v', for the stretch update
  std::vector<double> advanced_xi_;  // xi of now_.contacts after the midpoint update

  CellList cells_;
  std::vector<CandidatePair> neighbours_;  // pairs within max diameter + skin at the build
  std::vector<Vec2> build_positions_;
  double cutoff_ = 0.0;

  double t_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t force_evals_ = 0;
  EventCounts events_;
  double wall_ = 0.0;
};

}  // namespace jamode
