#include "jamode/system/jacobian.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {

namespace {

std::int64_t offset_of(const std::vector<std::int64_t>& row, std::int64_t col) {
  const auto it = std::lower_bound(row.begin(), row.end(), col);
  assert(it != row.end() && *it == col);
  return it - row.begin();
}

}  // namespace

ModeSnapshot::ModeSnapshot(const DiskSystem& system) {
  if (system.inertial())
    throw ConfigError("Jacobian: only the overdamped model is supported (got dynamics = inertial)");
  const Packing& p = system.packing();
  box = p.box;
  diameters = p.diameters;
  contacts = p.contacts;
  law = system.law();
  drag = system.model().drag;
  n_disks = system.n_disks();
  dof = system.dof_per_disk();
  frictional = system.frictional();
  assert(dof == (frictional ? 3u : 2u));
  const std::size_t nc = contacts.size();
  slip_sign.assign(nc, 1.0);
  if (frictional)
    for (std::size_t c = 0; c < nc; ++c) slip_sign[c] = system.slip_sign(c);
  inv_rot_drag.resize(n_disks);
  for (std::size_t i = 0; i < n_disks; ++i)
    inv_rot_drag[i] = 1.0 / system.model().rotational_drag(diameters[i]);
  drives = system.options().drives;
  drive_of.assign(n_disks, -1);
  for (std::size_t k = 0; k < drives.size(); ++k) drive_of[drives[k].disk] = static_cast<int>(k);
}

void ModeSnapshot::to_velocities(double t, std::vector<Vec2>& velocity,
                                 std::vector<double>& spin) const {
  for (std::size_t i = 0; i < n_disks; ++i) {
    if (drive_of[i] >= 0) {
      const Drive& d = drives[drive_of[i]];
      velocity[i] = d.velocity(t);
      spin[i] = d.spin ? d.spin(t) : 0.0;
    } else {
      velocity[i] = (1.0 / drag) * velocity[i];
      spin[i] *= inv_rot_drag[i];
    }
  }
}

Jacobian::Jacobian(const DiskSystem& system) : mode_(system) {
  const std::size_t nc = mode_.contacts.size();
  // Columns of row x_i: positions of i and of its contact partners, then the
  // stretches of its contacts (all xi columns come after all disk columns).
  std::vector<std::vector<std::pair<std::int32_t, std::size_t>>> adjacency(mode_.n_disks);
  for (std::size_t c = 0; c < nc; ++c) {
    adjacency[mode_.contacts[c].i].emplace_back(mode_.contacts[c].j, c);
    adjacency[mode_.contacts[c].j].emplace_back(mode_.contacts[c].i, c);
  }
  const auto xi_col = [&](std::size_t c) { return static_cast<std::int64_t>(mode_.n_disks * mode_.dof + c); };
  std::vector<std::vector<std::int64_t>> x_row(mode_.n_disks);
  std::vector<std::int32_t> disks;
  std::vector<std::size_t> own_contacts;
  for (std::size_t i = 0; i < mode_.n_disks; ++i) {
    disks.assign(1, static_cast<std::int32_t>(i));
    own_contacts.clear();
    for (const auto& [k, c] : adjacency[i]) {
      disks.push_back(k);
      own_contacts.push_back(c);
    }
    std::sort(disks.begin(), disks.end());
    std::sort(own_contacts.begin(), own_contacts.end());
    auto& row = x_row[i];
    for (const std::int32_t k : disks) {
      row.push_back(static_cast<std::int64_t>(k * mode_.dof));
      row.push_back(static_cast<std::int64_t>(k * mode_.dof + 1));
    }
    if (mode_.frictional)
      for (const std::size_t c : own_contacts) row.push_back(xi_col(c));
  }

  // Disk rows x_i, y_i (identical columns) and theta_i (theta_i inserted).
  auto& row_ptr = pattern_.row_ptr;
  auto& cols = pattern_.col_index;
  std::size_t xi_rows_bound = 0;  // sum over contacts of the two x-row lengths
  if (mode_.frictional)
    for (const auto& c : mode_.contacts) xi_rows_bound += x_row[c.i].size() + x_row[c.j].size();
  std::size_t disk_nnz = 0;
  for (const auto& row : x_row) disk_nnz += mode_.dof * row.size() + (mode_.frictional ? 1 : 0);
  cols.reserve(disk_nnz + xi_rows_bound);
  xi_map_.reserve(xi_rows_bound);
  row_ptr.reserve(system.size() + 1);
  row_ptr.assign(1, 0);
  disk_row_start_.resize(mode_.n_disks);
  disk_row_len_.resize(mode_.n_disks);
  theta_slot_.assign(mode_.n_disks, -1);
  for (std::size_t i = 0; i < mode_.n_disks; ++i) {
    const auto& row = x_row[i];
    disk_row_start_[i] = static_cast<std::int64_t>(cols.size());
    disk_row_len_[i] = static_cast<std::int64_t>(row.size());
    for (int component = 0; component < 2; ++component) {
      cols.insert(cols.end(), row.begin(), row.end());
      row_ptr.push_back(static_cast<std::int64_t>(cols.size()));
    }
    if (mode_.frictional) {
      const auto theta = static_cast<std::int64_t>(i * mode_.dof + 2);
      const std::int64_t slot = offset_of(row, theta - 2) + 2;  // right after y_i
      theta_slot_[i] = slot;
      cols.insert(cols.end(), row.begin(), row.begin() + slot);
      cols.push_back(theta);
      cols.insert(cols.end(), row.begin() + slot, row.end());
      row_ptr.push_back(static_cast<std::int64_t>(cols.size()));
    }
  }

  slots_.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    const std::int32_t i = mode_.contacts[c].i, j = mode_.contacts[c].j;
    ContactSlots& s = slots_[c];
    s.i = i;
    s.j = j;
    s.i_self = offset_of(x_row[i], i * static_cast<std::int64_t>(mode_.dof));
    s.i_other = offset_of(x_row[i], j * static_cast<std::int64_t>(mode_.dof));
    s.j_self = offset_of(x_row[j], j * static_cast<std::int64_t>(mode_.dof));
    s.j_other = offset_of(x_row[j], i * static_cast<std::int64_t>(mode_.dof));
    s.i_xi = mode_.frictional ? offset_of(x_row[i], xi_col(c)) : -1;
    s.j_xi = mode_.frictional ? offset_of(x_row[j], xi_col(c)) : -1;
    s.xi_row_map = -1;
  }

  // Rows xi_c: the union of the x rows of i and j, with the map from each of
  // their entries to the entry of the same column in row xi_c.
  if (mode_.frictional) {
    std::vector<std::int64_t> merged;
    for (std::size_t c = 0; c < nc; ++c) {
      const auto& ri = x_row[mode_.contacts[c].i];
      const auto& rj = x_row[mode_.contacts[c].j];
      merged.clear();
      std::set_union(ri.begin(), ri.end(), rj.begin(), rj.end(), std::back_inserter(merged));
      const auto start = static_cast<std::int64_t>(cols.size());
      cols.insert(cols.end(), merged.begin(), merged.end());
      row_ptr.push_back(static_cast<std::int64_t>(cols.size()));
      slots_[c].xi_row_map = static_cast<std::int64_t>(xi_map_.size());
      for (const auto* row : {&ri, &rj})
        for (const std::int64_t col : *row) xi_map_.push_back(start + offset_of(merged, col));
    }
  }
  assert(pattern_.n_rows() == system.size());

  scratch_.resize(nc);
  velocity_.resize(mode_.n_disks);
  spin_.resize(mode_.n_disks);
}

std::int64_t Jacobian::disk_row_index(std::size_t i, int component, std::int64_t offset) const {
  const std::int64_t len = disk_row_len_[i];
  std::int64_t index = disk_row_start_[i] + component * len + offset;
  if (component == 2 && offset >= theta_slot_[i]) ++index;
  return index;
}

void Jacobian::evaluate(double t, const double* y, double* values) const {
  const std::size_t nc = mode_.contacts.size();
  const double k_n = mode_.law.k_normal;
  const double k_t = mode_.law.k_tangential;

  // Forces, torques and the overdamped velocities at y (as DiskSystem::rhs).
  std::fill(velocity_.begin(), velocity_.end(), Vec2{});
  std::fill(spin_.begin(), spin_.end(), 0.0);
  for_each_contact(
      mode_.box, mode_.diameters, mode_.contacts, mode_.law,
      [&](std::int32_t i) { return mode_.position(y, i); },
      [&](std::size_t c) { return mode_.stretch(y, c); },
      [&](std::size_t c, std::int32_t i, std::int32_t j, const PairGeometry& g,
          const PairForce& f) {
        scratch_[c] = ContactScratch{g, f.fn, mode_.stretch(y, c)};
        velocity_[i] += f.force_i;
        velocity_[j] -= f.force_i;
        spin_[i] += f.torque;
        spin_[j] += f.torque;
      });
  mode_.to_velocities(t, velocity_, spin_);

  std::fill(values, values + pattern_.nnz(), 0.0);

  // Velocity rows of every disk: contact c adds A_c/b_n etc. (header formulas).
  const double inv_drag = 1.0 / mode_.drag;
  for (std::size_t c = 0; c < nc; ++c) {
    const ContactScratch& s = scratch_[c];
    const ContactSlots& slot = slots_[c];
    const Vec2 n = s.g.n, tg = s.g.t;
    const double kn = k_n / s.g.sigma_ij;
    const double ftt = s.fn / s.g.r;          // coefficient of t t^T
    const double fnt = k_t * s.xi / s.g.r;    // coefficient of n t^T
    const double axx = inv_drag * (-kn * n.x * n.x + ftt * tg.x * tg.x + fnt * n.x * tg.x);
    const double axy = inv_drag * (-kn * n.x * n.y + ftt * tg.x * tg.y + fnt * n.x * tg.y);
    const double ayx = inv_drag * (-kn * n.y * n.x + ftt * tg.y * tg.x + fnt * n.y * tg.x);
    const double ayy = inv_drag * (-kn * n.y * n.y + ftt * tg.y * tg.y + fnt * n.y * tg.y);
    const double bx = -inv_drag * k_t * tg.x, by = -inv_drag * k_t * tg.y;
    const double a_coef = 0.5 * k_t * s.xi;  // dtau/dd = a_coef n^T
    const double e = 0.5 * s.g.r * k_t;      // dtau/dxi

    // Disk i: +A on r_i, -A on r_j, +b on xi_c; theta row +a on r_i, -a on r_j.
    // Disk j: +A on r_j, -A on r_i, -b on xi_c; theta row -a on r_j, +a on r_i.
    const std::pair<std::int32_t, double> ends[2] = {{slot.i, 1.0}, {slot.j, -1.0}};
    for (const auto& [disk, sign] : ends) {
      const auto k = static_cast<std::size_t>(disk);
      if (mode_.drive_of[k] >= 0) continue;
      const std::int64_t self = sign > 0 ? slot.i_self : slot.j_self;
      const std::int64_t other = sign > 0 ? slot.i_other : slot.j_other;
      double* rx = values + disk_row_index(k, 0, 0);
      double* ry = values + disk_row_index(k, 1, 0);
      rx[self] += axx;
      rx[self + 1] += axy;
      rx[other] -= axx;
      rx[other + 1] -= axy;
      ry[self] += ayx;
      ry[self + 1] += ayy;
      ry[other] -= ayx;
      ry[other + 1] -= ayy;
      if (!mode_.frictional) continue;
      const std::int64_t xi = sign > 0 ? slot.i_xi : slot.j_xi;
      rx[xi] += sign * bx;
      ry[xi] += sign * by;
      const double ar = a_coef * mode_.inv_rot_drag[k];
      // theta row: d/dr_i = +a, d/dr_j = -a for both disks (tau_c is shared).
      const std::int64_t col_i = sign > 0 ? self : other;
      const std::int64_t col_j = sign > 0 ? other : self;
      values[disk_row_index(k, 2, col_i)] += ar * n.x;
      values[disk_row_index(k, 2, col_i + 1)] += ar * n.y;
      values[disk_row_index(k, 2, col_j)] -= ar * n.x;
      values[disk_row_index(k, 2, col_j + 1)] -= ar * n.y;
      values[disk_row_index(k, 2, xi)] += e * mode_.inv_rot_drag[k];
    }
  }
  if (!mode_.frictional) return;

  // Rows xi_c: a combination of the velocity rows of i and j plus a geometric
  // term on the columns of r_i (+) and r_j (-).
  const double mu_kt = mode_.law.mu / k_t;
  for (std::size_t c = 0; c < nc; ++c) {
    const ContactScratch& s = scratch_[c];
    const ContactSlots& slot = slots_[c];
    const Vec2 n = s.g.n, tg = s.g.t;
    const Vec2 u = velocity_[slot.i] - velocity_[slot.j];
    double coef_i[3], coef_j[3];
    Vec2 geometric;
    if (mode_.contacts[c].sliding) {
      const double k = mode_.slip_sign[c] * mu_kt * (-k_n / s.g.sigma_ij);
      coef_i[0] = k * n.x, coef_i[1] = k * n.y, coef_i[2] = 0.0;
      coef_j[0] = -k * n.x, coef_j[1] = -k * n.y, coef_j[2] = 0.0;
      geometric = (k * dot(u, tg) / s.g.r) * tg;
    } else {
      const double half_r = 0.5 * s.g.r;
      const double omega = spin_[slot.i] + spin_[slot.j];
      coef_i[0] = tg.x, coef_i[1] = tg.y, coef_i[2] = -half_r;
      coef_j[0] = -tg.x, coef_j[1] = -tg.y, coef_j[2] = -half_r;
      geometric = (-dot(u, n) / s.g.r) * tg - (0.5 * omega) * n;
    }
    const std::int64_t* map = xi_map_.data() + slot.xi_row_map;
    const std::pair<std::int32_t, const double*> ends[2] = {{slot.i, coef_i}, {slot.j, coef_j}};
    for (const auto& [disk, coef] : ends) {
      const auto k = static_cast<std::size_t>(disk);
      const std::int64_t len = disk_row_len_[k];
      const double* rx = values + disk_row_index(k, 0, 0);
      const double* ry = rx + len;
      const double* rt = ry + len;  // theta row; shifted by one after theta_slot
      const std::int64_t split = theta_slot_[k];
      for (std::int64_t q = 0; q < split; ++q)
        values[map[q]] += coef[0] * rx[q] + coef[1] * ry[q] + coef[2] * rt[q];
      for (std::int64_t q = split; q < len; ++q)
        values[map[q]] += coef[0] * rx[q] + coef[1] * ry[q] + coef[2] * rt[q + 1];
      map += len;
    }
    map = xi_map_.data() + slot.xi_row_map;  // disk i's x row: r_i at i_self, r_j at i_other
    values[map[slot.i_self]] += geometric.x;
    values[map[slot.i_self + 1]] += geometric.y;
    values[map[slot.i_other]] -= geometric.x;
    values[map[slot.i_other + 1]] -= geometric.y;
  }
}

void Jacobian::write_csr(std::int64_t* row_ptr, std::int64_t* col_index, double* values,
                         double t, const double* y) const {
  std::copy(pattern_.row_ptr.begin(), pattern_.row_ptr.end(), row_ptr);
  std::copy(pattern_.col_index.begin(), pattern_.col_index.end(), col_index);
  evaluate(t, y, values);
}

double estimate_spectral_radius(const DiskSystem& system, double t, int iterations) {
  const Jacobian jacobian(system);
  const std::size_t n = jacobian.size();
  if (n == 0 || iterations < 2) return 0.0;
  std::vector<double> y(n), values(jacobian.nnz()), v(n), w(n);
  system.pack_state(y.data());
  jacobian.evaluate(t, y.data(), values.data());
  const SparsePattern& pattern = jacobian.pattern();
  // A fixed start with every component nonzero and no symmetry of the layout.
  for (std::size_t k = 0; k < n; ++k)
    v[k] = 0.5 + static_cast<double>((k * 2654435761u) % 1024u) / 1024.0;
  double norm_v = 0.0;
  for (double x : v) norm_v += x * x;
  norm_v = std::sqrt(norm_v);
  for (double& x : v) x /= norm_v;
  const int averaged = iterations / 2;
  double log_growth = 0.0;
  for (int it = 0; it < iterations; ++it) {
    double norm_w = 0.0;
    for (std::size_t r = 0; r < n; ++r) {
      double sum = 0.0;
      for (std::int64_t q = pattern.row_ptr[r]; q < pattern.row_ptr[r + 1]; ++q)
        sum += values[static_cast<std::size_t>(q)] * v[static_cast<std::size_t>(pattern.col_index[q])];
      w[r] = sum;
      norm_w += sum * sum;
    }
    norm_w = std::sqrt(norm_w);
    if (!(norm_w > 0.0)) return 0.0;  // J v = 0: nothing moves along v
    if (it >= iterations - averaged) log_growth += std::log(norm_w);
    for (std::size_t r = 0; r < n; ++r) v[r] = w[r] / norm_w;
  }
  return std::exp(log_growth / averaged);
}

}  // namespace jamode
