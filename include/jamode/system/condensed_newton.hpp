// The Newton matrix M = I - gamma J of the implicit solvers, condensed onto
// the disk unknowns. See jacobian.hpp for J and its notation.
//
// The rate of every stretch is a fixed combination of the velocities of its
// two disks plus a geometric term (jacobian.hpp): with q the disk unknowns
// (x, y, theta per disk) and T_c, g_c of contact c = (i, j) in its mode,
//     dxi_c/dt = T_c . (qdot_i, qdot_j),
//     J_xi = T J_v + G,   G_c = (+g_c, 0 | -g_c, 0) on the columns of r_i, r_j,
// where J_v = [J_vq, J_vxi] are the velocity rows of J. Eliminating dxi from
// M (dq, dxi) = (b_q, b_xi) with the q rows, gamma J_v d = dq - b_q, gives
//     dxi = (T + gamma G) dq + b_xi - T b_q                        (exact)
//     R dq = b_q + gamma J_vxi (b_xi - T b_q),
//     R = I - gamma J_vq - gamma J_vxi (T + gamma G).
// J_vxi has one column per contact, on the rows of its two disks, and
// (T + gamma G) one row on their columns, so R couples only disks in contact:
// 3x3 blocks on the contact graph. The full M couples a stretch to the
// neighbours of both its disks (second neighbours). Measured on a relaxed
// N = 512, mu = 0.1 packing (phi = 0.86, 1084 contacts; KLU with AMD):
// M has n = 2620, nnz 49438 and LU factors of 3.6e5 nonzeros, 5.1e7 flops,
// 14.7 ms per refactorization; R has n = 1536, nnz 24120, factors of 1.1e5
// nonzeros, 7.7e6 flops, 2.3 ms (docs/ENGINE.md, "The condensed Newton matrix").
//
// Frictionless systems have no stretches: R is M itself (2x2 blocks).
// A driven disk's rows of J are zero, so its rows of R are the identity.
// Pattern (CSR): row (k, a) holds the columns (l, b) for l in {k} and the
// contact partners of k, sorted; every diagonal present. It depends on the
// contact list only, not on stick/slip modes.
#pragma once

#include <cstdint>
#include <vector>

#include "jamode/system/disk_system.hpp"
#include "jamode/system/jacobian.hpp"

namespace jamode {

class CondensedNewton {
 public:
  /// Snapshot of `system`'s current mode. Throws ConfigError for the inertial model.
  explicit CondensedNewton(const DiskSystem& system);

  /// Pattern of R (disk_unknowns() rows).
  const SparsePattern& pattern() const { return pattern_; }
  std::size_t disk_unknowns() const { return mode_.n_disks * mode_.dof; }
  /// Size of the full state (disk unknowns, then one stretch per contact).
  std::size_t size() const { return disk_unknowns() + (mode_.frictional ? mode_.contacts.size() : 0); }

  /// Evaluates the pieces of J (J_vq, J_vxi, T, g) at (t, y). Allocation-free.
  void evaluate(double t, const double* y);
  /// R(gamma) in pattern order, from the last evaluate().
  void form(double gamma, double* values) const;
  /// The condensed right-hand side bq = b_q + gamma J_vxi (b_xi - T b_q).
  void condense(double gamma, const double* b, double* bq) const;
  /// The full solution from the condensed one: x_q = xq,
  /// x_xi = (T + gamma G) xq + b_xi - T b_q. `x` may not alias `b` or `xq`.
  void expand(double gamma, const double* b, const double* xq, double* x) const;

 private:
  struct Pair {
    std::int32_t i, j;
    // offsets of the column blocks within the block rows of disk i and of disk j
    std::int64_t ii, ij, jj, ji;
    bool i_free, j_free;  // not driven
    // d v/d r block (A_c / b_n), d omega_i/d r_i (and j), per unit sign
    double a[2][2];
    double ar_i[2], ar_j[2];
    // d qdot/d xi_c on disk i and j (w_c), T_c on (qdot_i, qdot_j), g_c
    double w_i[3], w_j[3];
    double t_i[3], t_j[3];
    double g[2];
    Vec2 n, tg;  // geometry at the last evaluate()
    double r, kn;
  };

  /// z = T + gamma G of a pair, on the unknowns of its disks i and j.
  static void z_of(const Pair& q, double gamma, double* z_i, double* z_j);
  /// a_i . v_i + a_j . v_j over the three unknowns of each disk of the pair.
  double pair_dot(const Pair& q, const double* a_i, const double* a_j, const double* v) const;

  std::int64_t entry(std::size_t disk, int row_component, std::int64_t block, int col_component) const {
    return row_start_[disk] + row_component * row_len_[disk] * static_cast<std::int64_t>(mode_.dof) +
           block * static_cast<std::int64_t>(mode_.dof) + col_component;
  }

  SparsePattern pattern_;
  ModeSnapshot mode_;
  std::vector<std::int64_t> row_start_;  // value index of disk k's first row
  std::vector<std::int64_t> row_len_;    // blocks in disk k's rows
  std::vector<std::int64_t> diag_block_; // offset of block (k, k)
  std::vector<Pair> pairs_;
  std::vector<Vec2> velocity_;
  std::vector<double> spin_;
};

}  // namespace jamode
