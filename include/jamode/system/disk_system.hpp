// DiskSystem: the equations of motion of a packing as an ODE with events.
//
// Overdamped model (the default, SPEC section 4):
//     b_n dr_i/dt = F_i,    b_t,i dtheta_i/dt = tau_i,
// Inertial model (velocity-Verlet reference and cross-checks):
//     dr_i/dt = v_i,  m dv_i/dt = F_i - b_n v_i,
//     dtheta_i/dt = omega_i,  I_i domega_i/dt = tau_i - b_t,i omega_i,
// and for every contact one tangential stretch xi (SPEC section 3):
//     sticking:  dxi/dt = w
//     sliding:   dxi/dt = s (mu/Kt) df_n/dt,  s = sign(xi)  (xi stays on the cone)
//
// State layout y (owned here; integrators never look inside):
//     per disk  x, y[, theta][, v_x, v_y][, omega]   (theta, omega only if mu > 0)
//     then      xi of every contact, in Packing::contacts order (only if mu > 0)
// A frictionless packing (mu = 0) has no angles and no stretches in y: the
// model is no bigger than the scene needs.
//
// Inside a *mode* -- a frozen contact list and frozen stick/slip flags -- the
// right-hand side is smooth: no clamp, Heaviside or min. Root functions tell
// when the mode stops being valid; only transitions away from the current
// mode are armed, each with a direction:
//     creation     sigma_ij - r   rising   (candidate pairs from the neighbour list)
//     breakage     sigma_ij - r   falling  (contacts)
//     stick->slip  mu f_n - Kt|xi|                      falling (sticking contacts)
//     slip->stick  s w - (mu/Kt) df_n/dt (outward rate) falling (sliding contacts)
//     neighbours   (skin/2)^2 - |r_i - r_i(build)|^2     falling (each disk)
//     hold timer   t_release - t                         falling (while a hold is active)
// At a root, handle_events applies the change and leaves the state strictly on
// the new side of every switching surface (a re-stuck contact is put a
// relative `cone_margin` plus an absolute `stretch_margin` inside the cone,
// a new contact has a positive
// overlap), so no armed root function is exactly zero after a restart and none
// is identically zero while a contact slides.
//
// Chattering: a pair with more than `chatter.max_events` events within
// `chatter.window` time units is *held*: its mode is frozen (its root
// functions return a constant) for a hold time that doubles with every further
// hold of that pair; a held contact is frozen sliding on its Coulomb cone, so
// Coulomb holds throughout. At release the pair's mode is made consistent with the
// geometry again (see normalize_modes). Each pair thus contributes a bounded
// number of events per unit time, and a persistently chattering pair only
// O(log t) of them, so no run can stall on chatter.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/cell_list.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

enum class Dynamics { overdamped, inertial };

struct ChatterOptions {
  int max_events = 8;        ///< events of one pair tolerated within `window`
  double window = 1.0;       ///< time window for counting a pair's events
  double first_hold = 1e-6;  ///< length of a pair's first hold; doubles after
  void validate() const;
};

/// Kinematic driving: disks whose velocities are prescribed functions of time
/// (for analytic test scenes: a pair driven together, an imposed tangential
/// motion). A driven disk obeys dr/dt = velocity(t), dtheta/dt = spin(t) in
/// both models; its own force balance is ignored.
struct Drive {
  std::int32_t disk = 0;
  Vec2 (*velocity)(double t) = nullptr;
  double (*spin)(double t) = nullptr;
};

struct DiskSystemOptions {
  Dynamics dynamics = Dynamics::overdamped;
  double skin = 0.3;            ///< neighbour-list skin, in small diameters
  double cone_margin = 1e-12;   ///< relative inward offset of a re-stuck contact
  /// Absolute inward offset of a re-stuck stretch. It should exceed the
  /// integration error of xi (backends_system_options sets 10 atol), or that
  /// error alone pushes a re-stuck contact back out and it chatters.
  double stretch_margin = 0.0;
  ChatterOptions chatter;
  std::vector<Drive> drives;
  void validate() const;
};

struct EventCounts {
  std::int64_t creation = 0;
  std::int64_t breakage = 0;
  std::int64_t stick_to_slip = 0;
  std::int64_t slip_to_stick = 0;
  std::int64_t neighbour_rebuilds = 0;
  std::int64_t chatter_holds = 0;
  std::int64_t total() const {
    return creation + breakage + stick_to_slip + slip_to_stick + neighbour_rebuilds;
  }
  EventCounts& operator+=(const EventCounts& o);
};

/// What an event handler did to the state.
struct EventOutcome {
  bool size_changed = false;  ///< the length of y changed (contacts added or removed)
  int applied = 0;            ///< number of discrete changes applied
};

class DiskSystem {
 public:
  DiskSystem(Packing packing, const ModelParams& model, const DiskSystemOptions& options);

  // ---- layout
  std::size_t size() const { return n_disks_ * dof_ + (frictional_ ? contacts().size() : 0); }
  std::size_t n_disks() const { return n_disks_; }
  bool frictional() const { return frictional_; }
  bool inertial() const { return options_.dynamics == Dynamics::inertial; }
  std::size_t dof_per_disk() const { return dof_; }

  /// Writes the current packing (and velocities, inertial model) into y.
  void pack_state(double* y) const;
  /// Reads y into the packing: positions wrapped, angles, stretches, velocities.
  void unpack_state(const double* y);

  // ---- the ODE (pure: the same (t, y) gives the same result)
  void rhs(double t, const double* y, double* ydot) const;

  // ---- events
  std::size_t n_roots() const { return root_direction_.size(); }
  const std::vector<int>& root_directions() const { return root_direction_; }
  void roots(double t, const double* y, double* g) const;
  /// Root function r alone, equal to roots()'s entry r at (t, y). A *local*
  /// root (creation, breakage, the Coulomb margin of a sticking contact, a
  /// neighbour-list displacement, the hold timer) reads only the entries of y
  /// that root_inputs() lists; the others (a sliding contact's outward slip
  /// rate, which needs the forces on both disks) read all of y.
  double root_value(std::size_t r, double t, const double* y) const;
  /// The entries of y that local root r reads (appended to `inputs`); false
  /// if r is not local.
  bool root_inputs(std::size_t r, std::vector<std::size_t>& inputs) const;
  /// Applies every root flagged in `found` (SUNDIALS' rootsfound, one entry
  /// per root function) at time t and state y, then rebuilds the layout.
  EventOutcome handle_events(double t, const double* y, const int* found);

  /// Makes the mode consistent with the geometry: adds overlapping pairs as
  /// sticking contacts with xi = 0, drops contacts with r >= sigma_ij, projects
  /// any stretch outside the Coulomb cone onto it (sliding, the paper's reset),
  /// and re-sticks sliding contacts that are inside the cone or not moving
  /// outward. Called before integration starts and when a hold is released.
  void normalize_modes();

  // ---- state access
  const Packing& packing() const { return packing_; }
  Packing& mutable_packing() { return packing_; }
  const std::vector<Contact>& contacts() const { return packing_.contacts; }
  const std::vector<Vec2>& velocities() const { return velocity_; }
  const std::vector<double>& spins() const { return spin_; }
  /// Copies into the existing storage (no allocation once sized).
  void set_velocities(const std::vector<Vec2>& v, const std::vector<double>& omega);
  const ModelParams& model() const { return model_; }
  const ContactLaw& law() const { return law_; }
  const DiskSystemOptions& options() const { return options_; }
  const EventCounts& event_counts() const { return counts_; }
  /// Slip direction s = sign(xi) of contact c, fixed while its mode lasts.
  double slip_sign(std::size_t c) const { return slip_sign_[c]; }
  std::int64_t rhs_evaluations() const { return rhs_evals_; }
  std::int64_t root_evaluations() const { return root_evals_; }

  /// Forces and torques at state y (scratch buffers are reused).
  void forces_at(const double* y, std::vector<Vec2>& force, std::vector<double>& torque) const;

  /// Index offsets into y.
  std::size_t position_index(std::size_t i) const { return i * dof_; }
  std::size_t xi_index(std::size_t c) const { return n_disks_ * dof_ + c; }

 private:
  struct PairKey {
    std::int32_t i, j;
  };
  Vec2 position(const double* y, std::size_t i) const {
    return {y[i * dof_], y[i * dof_ + 1]};
  }
  double stretch(const double* y, std::size_t c) const {
    return frictional_ ? y[xi_index(c)] : 0.0;
  }
  void compute_forces(const double* y) const;
  // Root functions shared by roots() and root_value().
  double creation_root(const CandidatePair& p, const double* y) const;
  double neighbour_root(std::size_t i, const double* y) const;
  double timer_root(double t) const;
  /// An exact 0 of root r moved to a tiny value of sign -direction (see roots()).
  double off_zero(std::size_t r, double g) const {
    return g == 0.0 ? -root_direction_[r] * 1e-100 : g;
  }
  void disk_velocities(double t, const double* y) const;
  void rebuild_neighbours();
  void settle_sliding_modes(double t);
  void rebuild_candidates();
  void rebuild_roots();
  bool note_event(double t, std::int32_t i, std::int32_t j);
  bool is_held(std::int32_t i, std::int32_t j) const;
  void release_holds(double t);
  /// |xi| of a contact re-stuck just inside a cone of radius `cone`.
  double inside_cone(double cone) const {
    const double inside = cone * (1.0 - options_.cone_margin) - options_.stretch_margin;
    return inside > 0.0 ? inside : 0.0;
  }

  Packing packing_;
  ModelParams model_;
  ContactLaw law_;
  DiskSystemOptions options_;
  std::size_t n_disks_ = 0;
  std::size_t dof_ = 0;
  bool frictional_ = false;
  double max_diameter_ = 1.0;
  std::vector<double> inv_rot_drag_;  // 1 / b_t,i
  std::vector<double> inv_inertia_;   // 1 / I_i
  std::vector<int> drive_of_;         // index into options_.drives, or -1

  // velocities carried by the inertial model between segments
  std::vector<Vec2> velocity_;
  std::vector<double> spin_;

  // neighbour list: every pair within max sigma_ij + skin at the last build
  CellList cells_;
  std::vector<CandidatePair> neighbours_;
  std::vector<Vec2> build_positions_;
  std::vector<CandidatePair> candidates_;  // neighbours not in contact

  // roots: [creation | breakage | coulomb (frictional) | neighbour | timer]
  std::vector<int> root_direction_;
  std::vector<double> slip_sign_;  // s of each contact, fixed within a mode
  std::size_t root_breakage_ = 0, root_coulomb_ = 0, root_neighbour_ = 0, root_timer_ = 0;

  // chatter bookkeeping, keyed by i * N + j
  struct PairHistory {
    double window_start = -1e300;
    int events = 0;
    int holds = 0;
    double release = -1e300;
  };
  std::unordered_map<std::int64_t, PairHistory> history_;
  double next_release_ = 1e300;

  EventCounts counts_;

  // scratch (mutable: rhs and roots are logically const)
  mutable std::vector<Vec2> force_;
  mutable std::vector<double> torque_;
  mutable std::vector<Vec2> vel_;
  mutable std::vector<double> omega_;
  mutable std::vector<PairGeometry> geometry_;
  mutable std::vector<double> fn_;
  mutable std::int64_t rhs_evals_ = 0;
  mutable std::int64_t root_evals_ = 0;
};

}  // namespace jamode
