// Analytic sparse Jacobian J = d(dy/dt)/dy of the overdamped right-hand side
// DiskSystem::rhs, for the implicit solvers (CVODE BDF, ARKODE DIRK) with the
// KLU sparse direct solver. Scope: Dynamics::overdamped, frictionless (mu = 0,
// state x, y per disk) and frictional (x, y, theta per disk, then one xi per
// contact), sticking and sliding contacts. The inertial model is not covered
// (the constructor throws ConfigError).
//
// Per contact c = (i, j) (contact_law.hpp conventions): d = r_i - r_j (minimum
// image; the image shift is locally constant, so dd/dr_i = I, dd/dr_j = -I),
// r = |d|, n = d/r, t = P n with P the rotation by +90 degrees, and
//     dn/dd = (I - n n^T)/r = t t^T / r,      dt/dd = P t t^T / r = -n t^T / r,
//     dr/dd = n^T.
// The pair force on i, f = f_n n - Kt xi t with f_n = K(1 - r/sigma_ij), and
// the torque (r/2) Kt xi that both disks receive, have
//     A = df/dd     = -(K/sigma_ij) n n^T + (f_n/r) t t^T + (Kt xi/r) n t^T
//     b = df/dxi    = -Kt t
//     a = dtau/dd   = (Kt xi/2) n^T
//     e = dtau/dxi  = (r/2) Kt.
// (At xi = 0, A is the frictionless block -(K/sigma) n n^T + (f/r)(I - n n^T),
// the negative Hessian block of U_n.) Since F_i = sum_c +-f_c and tau_i =
// sum_c tau_c, and v_i = F_i/b_n, omega_i = tau_i/b_t,i (b_t,i = b_n sigma_i^2/8):
//     dv_i/dr_i = (1/b_n) sum_{c ∋ i} A_c,      dv_i/dr_k = -(1/b_n) A_c  (c = (i, k))
//     dv_i/dxi_c = +-(1/b_n) b_c                (+ if i is the first disk of c)
//     domega_i/dr_i = (1/b_t,i) sum_{c ∋ i} +-a_c,  domega_i/dr_k = -+(1/b_t,i) a_c
//     domega_i/dxi_c = (1/b_t,i) e_c.
// theta appears on no right-hand side: its columns hold only the diagonal 0.
// Rows of xi_c, with u = v_i - v_j and Omega = omega_i + omega_j (both
// functions of y through every contact of i and of j: second neighbours):
//   sticking, w = t.u - (r/2) Omega:
//     dw/dy = [-(u.n/r) t^T - (Omega/2) n^T] dd/dy
//             + t^T (dv_i/dy - dv_j/dy) - (r/2)(domega_i/dy + domega_j/dy)
//   sliding, rate = s (mu/Kt) df_n/dt with df_n/dt = -(K/sigma_ij) n.u and the
//   mode's fixed s = DiskSystem::slip_sign(c):
//     d rate/dy = s (mu/Kt)(-K/sigma_ij) [ (u.t/r) t^T dd/dy + n^T (dv_i/dy - dv_j/dy) ].
// The xi rows are therefore linear combinations of the (already evaluated)
// velocity rows of disks i and j plus a geometric 2-vector on the columns of
// r_i and r_j; evaluate() forms them that way, so its cost is O(nnz).
// A driven disk (DiskSystemOptions::drives) has v, omega functions of t only:
// its rows are kept in the pattern but hold zeros.
//
// Pattern (CSR, columns sorted within a row, every diagonal present):
//   rows x_i, y_i: x_k, y_k for k in {i} ∪ contacts(i); xi_c for c ∋ i
//   row theta_i:   the same plus theta_i (diagonal, always 0)
//   row xi_c:      the union of the x_i and x_j rows (covers xi_c itself).
// It depends on the mode only (contact list, stick/slip flags): a Jacobian is
// a snapshot of the mode, including the box strain and slip signs. After an
// event or a strain step, construct a new one (and re-analyse KLU if nnz or
// the pattern changed).
#pragma once

#include <cstdint>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/box.hpp"
#include "jamode/system/disk_system.hpp"

namespace jamode {

/// Compressed sparse row pattern: row r holds col_index[row_ptr[r] .. row_ptr[r+1]).
struct SparsePattern {
  std::vector<std::int64_t> row_ptr;    ///< size n_rows + 1, row_ptr[0] = 0
  std::vector<std::int64_t> col_index;  ///< size nnz, sorted within each row
  std::size_t n_rows() const { return row_ptr.empty() ? 0 : row_ptr.size() - 1; }
  std::size_t nnz() const { return col_index.size(); }
  /// Equal patterns let a caller keep KLU's symbolic analysis across a rebuild.
  friend bool operator==(const SparsePattern& a, const SparsePattern& b) {
    return a.row_ptr == b.row_ptr && a.col_index == b.col_index;
  }
  friend bool operator!=(const SparsePattern& a, const SparsePattern& b) { return !(a == b); }
};

/// What a linearisation needs of a DiskSystem's current mode, copied: a
/// Jacobian is a snapshot, valid until the next event or strain step.
struct ModeSnapshot {
  /// Throws ConfigError for the inertial model.
  explicit ModeSnapshot(const DiskSystem& system);
  Box box;
  std::vector<double> diameters;
  std::vector<Contact> contacts;
  std::vector<double> slip_sign;  ///< s of each contact (1 when frictionless)
  ContactLaw law;
  double drag = 1.0;
  std::vector<double> inv_rot_drag;
  std::vector<Drive> drives;
  std::vector<int> drive_of;  ///< index into drives, or -1
  std::size_t n_disks = 0, dof = 2;
  bool frictional = false;

  /// Position of disk i and stretch of contact c in a state vector y.
  Vec2 position(const double* y, std::int32_t i) const {
    const auto k = static_cast<std::size_t>(i) * dof;
    return Vec2{y[k], y[k + 1]};
  }
  double stretch(const double* y, std::size_t c) const {
    return frictional ? y[n_disks * dof + c] : 0.0;
  }
  /// Turns summed forces and torques into the overdamped velocities and
  /// spins at time t (as DiskSystem::rhs); driven disks take their drive's.
  void to_velocities(double t, std::vector<Vec2>& velocity, std::vector<double>& spin) const;
};

class Jacobian {
 public:
  /// Snapshot of `system`'s current mode. Throws ConfigError for the inertial model.
  explicit Jacobian(const DiskSystem& system);

  const SparsePattern& pattern() const { return pattern_; }
  std::size_t size() const { return pattern_.n_rows(); }
  std::size_t nnz() const { return pattern_.nnz(); }

  /// Fills values[0 .. nnz) in pattern order with J(t, y). Allocation-free;
  /// uses mutable scratch, so one Jacobian must not be evaluated concurrently.
  void evaluate(double t, const double* y, double* values) const;

  /// Writes the whole CSR matrix (pointers, indices, values) into caller
  /// arrays of sizes n + 1, nnz and nnz, e.g. a CSR SUNSparseMatrix's
  /// IndexPointers / IndexValues / Data (sunindextype is int64 here).
  void write_csr(std::int64_t* row_ptr, std::int64_t* col_index, double* values, double t,
                 const double* y) const;

 private:
  // One contact's entries in the rows of its two disks, as offsets within the
  // disk's x row (the y row has the same columns; the theta row has theta_i
  // inserted after y_i).
  struct ContactSlots {
    std::int32_t i, j;
    std::int64_t i_self, i_other, i_xi;  // in disk i's rows: columns x_i, x_j, xi_c
    std::int64_t j_self, j_other, j_xi;  // in disk j's rows: columns x_j, x_i, xi_c
    std::int64_t xi_row_map;             // start of this contact's entries in xi_map_
  };
  struct ContactScratch {
    PairGeometry g;
    double fn, xi;
  };

  std::int64_t disk_row_index(std::size_t i, int component, std::int64_t offset) const;

  SparsePattern pattern_;
  ModeSnapshot mode_;

  std::vector<std::int64_t> disk_row_start_;  // value index of row x_i
  std::vector<std::int64_t> disk_row_len_;    // entries in row x_i (= row y_i)
  std::vector<std::int64_t> theta_slot_;      // offset of theta_i in row theta_i
  std::vector<ContactSlots> slots_;
  // For contact c: for every entry k of disk i's x row, then of disk j's x row,
  // the value index of the same column in row xi_c.
  std::vector<std::int64_t> xi_map_;

  mutable std::vector<ContactScratch> scratch_;
  mutable std::vector<Vec2> velocity_;
  mutable std::vector<double> spin_;
};

/// An estimate of the spectral radius of J at the system's current state:
/// power iteration from a fixed start vector (deterministic), the growth rate
/// averaged over the last half of `iterations` matrix-vector products (the
/// frictional J is not symmetric and its leading eigenvalues may be a complex
/// pair, around which single ratios oscillate). What an explicit method's
/// stability limit is set by (erk-bdf's stiffness test).
double estimate_spectral_radius(const DiskSystem& system, double t, int iterations = 30);

}  // namespace jamode
