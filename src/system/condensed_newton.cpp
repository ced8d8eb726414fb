#include "jamode/system/condensed_newton.hpp"

#include <algorithm>

#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {

CondensedNewton::CondensedNewton(const DiskSystem& system) : mode_(system) {
  const std::size_t nc = mode_.contacts.size();
  // Block columns of disk k's rows: k and its contact partners, sorted.
  std::vector<std::vector<std::int32_t>> blocks(mode_.n_disks);
  for (std::size_t k = 0; k < mode_.n_disks; ++k) blocks[k].push_back(static_cast<std::int32_t>(k));
  for (const Contact& c : mode_.contacts) {
    blocks[c.i].push_back(c.j);
    blocks[c.j].push_back(c.i);
  }
  for (auto& b : blocks) {
    std::sort(b.begin(), b.end());
    b.erase(std::unique(b.begin(), b.end()), b.end());
  }
  const auto block_of = [&](std::size_t k, std::int32_t l) {
    const auto& b = blocks[k];
    return static_cast<std::int64_t>(std::lower_bound(b.begin(), b.end(), l) - b.begin());
  };

  const auto d = static_cast<std::int64_t>(mode_.dof);
  row_start_.resize(mode_.n_disks);
  row_len_.resize(mode_.n_disks);
  diag_block_.resize(mode_.n_disks);
  auto& row_ptr = pattern_.row_ptr;
  auto& cols = pattern_.col_index;
  row_ptr.assign(1, 0);
  for (std::size_t k = 0; k < mode_.n_disks; ++k) {
    row_start_[k] = static_cast<std::int64_t>(cols.size());
    row_len_[k] = static_cast<std::int64_t>(blocks[k].size());
    diag_block_[k] = block_of(k, static_cast<std::int32_t>(k));
    for (std::int64_t a = 0; a < d; ++a) {
      for (const std::int32_t l : blocks[k])
        for (std::int64_t b = 0; b < d; ++b) cols.push_back(l * d + b);
      row_ptr.push_back(static_cast<std::int64_t>(cols.size()));
    }
  }

  pairs_.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    Pair& q = pairs_[c];
    q = Pair{};
    q.i = mode_.contacts[c].i;
    q.j = mode_.contacts[c].j;
    q.ii = block_of(q.i, q.i);
    q.ij = block_of(q.i, q.j);
    q.jj = block_of(q.j, q.j);
    q.ji = block_of(q.j, q.i);
    q.i_free = mode_.drive_of[q.i] < 0;
    q.j_free = mode_.drive_of[q.j] < 0;
  }
  velocity_.resize(mode_.n_disks);
  spin_.resize(mode_.n_disks);
}

void CondensedNewton::evaluate(double t, const double* y) {
  const double k_n = mode_.law.k_normal;
  const double k_t = mode_.law.k_tangential;
  const double inv_drag = 1.0 / mode_.drag;
  std::fill(velocity_.begin(), velocity_.end(), Vec2{});
  std::fill(spin_.begin(), spin_.end(), 0.0);
  // Forces and torques at y (as DiskSystem::rhs), and each pair's own blocks.
  for_each_contact(
      mode_.box, mode_.diameters, mode_.contacts, mode_.law,
      [&](std::int32_t i) { return mode_.position(y, i); },
      [&](std::size_t c) { return mode_.stretch(y, c); },
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g,
          const PairForce& f) {
        velocity_[i] += f.force_i;
        velocity_[j] -= f.force_i;
        spin_[i] += f.torque;
        spin_[j] += f.torque;
        Pair& q = pairs_[c];
        const double xi = mode_.stretch(y, c);
        const Vec2 n = g.n, tg = g.t;
        const double kn = k_n / g.sigma_ij;
        q.n = n, q.tg = tg, q.r = g.r, q.kn = kn;
        const double ftt = f.fn / g.r;       // coefficient of t t^T
        const double fnt = k_t * xi / g.r;   // coefficient of n t^T
        q.a[0][0] = inv_drag * (-kn * n.x * n.x + ftt * tg.x * tg.x + fnt * n.x * tg.x);
        q.a[0][1] = inv_drag * (-kn * n.x * n.y + ftt * tg.x * tg.y + fnt * n.x * tg.y);
        q.a[1][0] = inv_drag * (-kn * n.y * n.x + ftt * tg.y * tg.x + fnt * n.y * tg.x);
        q.a[1][1] = inv_drag * (-kn * n.y * n.y + ftt * tg.y * tg.y + fnt * n.y * tg.y);
        if (!mode_.frictional) return;
        const double a_coef = 0.5 * k_t * xi;  // dtau/dd = a_coef n^T
        const double e = 0.5 * g.r * k_t;      // dtau/dxi
        q.ar_i[0] = a_coef * mode_.inv_rot_drag[i] * n.x;
        q.ar_i[1] = a_coef * mode_.inv_rot_drag[i] * n.y;
        q.ar_j[0] = a_coef * mode_.inv_rot_drag[j] * n.x;
        q.ar_j[1] = a_coef * mode_.inv_rot_drag[j] * n.y;
        const double bx = -inv_drag * k_t * tg.x, by = -inv_drag * k_t * tg.y;
        q.w_i[0] = bx, q.w_i[1] = by, q.w_i[2] = e * mode_.inv_rot_drag[i];
        q.w_j[0] = -bx, q.w_j[1] = -by, q.w_j[2] = e * mode_.inv_rot_drag[j];
        if (mode_.contacts[c].sliding) {
          const double k = mode_.slip_sign[c] * (mode_.law.mu / k_t) * (-kn);
          q.t_i[0] = k * n.x, q.t_i[1] = k * n.y, q.t_i[2] = 0.0;
          q.t_j[0] = -k * n.x, q.t_j[1] = -k * n.y, q.t_j[2] = 0.0;
        } else {
          const double half_r = 0.5 * g.r;
          q.t_i[0] = tg.x, q.t_i[1] = tg.y, q.t_i[2] = -half_r;
          q.t_j[0] = -tg.x, q.t_j[1] = -tg.y, q.t_j[2] = -half_r;
        }
        // g needs every velocity: below.
      });
  mode_.to_velocities(t, velocity_, spin_);
  if (!mode_.frictional) return;
  // The geometric term of each stretch rate (jacobian.hpp), from the velocities.
  const std::size_t nc = mode_.contacts.size();
  for (std::size_t c = 0; c < nc; ++c) {
    Pair& q = pairs_[c];
    const Vec2 u = velocity_[q.i] - velocity_[q.j];
    Vec2 geometric;
    if (mode_.contacts[c].sliding) {
      const double k = mode_.slip_sign[c] * (mode_.law.mu / mode_.law.k_tangential) * (-q.kn);
      geometric = (k * dot(u, q.tg) / q.r) * q.tg;
    } else {
      const double omega = spin_[q.i] + spin_[q.j];
      geometric = (-dot(u, q.n) / q.r) * q.tg - (0.5 * omega) * q.n;
    }
    q.g[0] = geometric.x;
    q.g[1] = geometric.y;
  }
}

void CondensedNewton::z_of(const Pair& q, double gamma, double* z_i, double* z_j) {
  z_i[0] = q.t_i[0] + gamma * q.g[0], z_i[1] = q.t_i[1] + gamma * q.g[1], z_i[2] = q.t_i[2];
  z_j[0] = q.t_j[0] - gamma * q.g[0], z_j[1] = q.t_j[1] - gamma * q.g[1], z_j[2] = q.t_j[2];
}

double CondensedNewton::pair_dot(const Pair& q, const double* a_i, const double* a_j,
                                 const double* v) const {
  const double* vi = v + q.i * mode_.dof;
  const double* vj = v + q.j * mode_.dof;
  return a_i[0] * vi[0] + a_i[1] * vi[1] + a_i[2] * vi[2] + a_j[0] * vj[0] + a_j[1] * vj[1] +
         a_j[2] * vj[2];
}

void CondensedNewton::form(double gamma, double* values) const {
  std::fill(values, values + pattern_.nnz(), 0.0);
  const int d = static_cast<int>(mode_.dof);
  for (std::size_t k = 0; k < mode_.n_disks; ++k)
    for (int a = 0; a < d; ++a) values[entry(k, a, diag_block_[k], a)] = 1.0;
  for (const Pair& q : pairs_) {
    // Rows of disk i (sign +1) and of disk j (sign -1): -gamma J_vq.
    struct End {
      std::int32_t disk;
      bool free;
      std::int64_t self, other;
      const double* ar;
      const double* w;
    };
    const End ends[2] = {{q.i, q.i_free, q.ii, q.ij, q.ar_i, q.w_i},
                         {q.j, q.j_free, q.jj, q.ji, q.ar_j, q.w_j}};
    double z_i[3], z_j[3];
    z_of(q, gamma, z_i, z_j);
    for (int e = 0; e < 2; ++e) {
      const End& end = ends[e];
      if (!end.free) continue;
      const auto k = static_cast<std::size_t>(end.disk);
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
          values[entry(k, a, end.self, b)] -= gamma * q.a[a][b];
          values[entry(k, a, end.other, b)] += gamma * q.a[a][b];
        }
      if (!mode_.frictional) continue;
      // theta row: d omega/d r_i = +ar, d omega/d r_j = -ar for both disks.
      const std::int64_t col_i = e == 0 ? end.self : end.other;
      const std::int64_t col_j = e == 0 ? end.other : end.self;
      for (int b = 0; b < 2; ++b) {
        values[entry(k, 2, col_i, b)] -= gamma * end.ar[b];
        values[entry(k, 2, col_j, b)] += gamma * end.ar[b];
      }
      // -gamma w z^T on the columns of i and j.
      for (int a = 0; a < 3; ++a) {
        const double gw = gamma * end.w[a];
        for (int b = 0; b < 3; ++b) {
          values[entry(k, a, col_i, b)] -= gw * z_i[b];
          values[entry(k, a, col_j, b)] -= gw * z_j[b];
        }
      }
    }
  }
}

void CondensedNewton::condense(double gamma, const double* b, double* bq) const {
  const std::size_t nq = disk_unknowns();
  std::copy(b, b + nq, bq);
  if (!mode_.frictional) return;
  for (std::size_t c = 0; c < pairs_.size(); ++c) {
    const Pair& q = pairs_[c];
    const double s = b[nq + c] - pair_dot(q, q.t_i, q.t_j, b);
    if (q.i_free)
      for (int a = 0; a < 3; ++a) bq[q.i * mode_.dof + a] += gamma * q.w_i[a] * s;
    if (q.j_free)
      for (int a = 0; a < 3; ++a) bq[q.j * mode_.dof + a] += gamma * q.w_j[a] * s;
  }
}

void CondensedNewton::expand(double gamma, const double* b, const double* xq, double* x) const {
  const std::size_t nq = disk_unknowns();
  std::copy(xq, xq + nq, x);
  if (!mode_.frictional) return;
  for (std::size_t c = 0; c < pairs_.size(); ++c) {
    const Pair& q = pairs_[c];
    double z_i[3], z_j[3];
    z_of(q, gamma, z_i, z_j);
    x[nq + c] = pair_dot(q, z_i, z_j, xq) + b[nq + c] - pair_dot(q, q.t_i, q.t_j, b);
  }
}

}  // namespace jamode
