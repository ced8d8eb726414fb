#include "jamode/analysis/nullspace.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"

namespace jamode {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// The inequalities of the polytope as G F <= 0, one row each: for mu > 0,
/// f_t - mu f_n <= 0 and -f_t - mu f_n <= 0 per contact (together they imply
/// f_n >= 0); for mu = 0, -f_n <= 0.
MatrixXd inequality_matrix(const BalanceSystem& s) {
  const Eigen::Index nc = static_cast<Eigen::Index>(s.contacts.size());
  if (!s.frictional) return -MatrixXd::Identity(nc, nc);
  MatrixXd G = MatrixXd::Zero(2 * nc, 2 * nc);
  for (Eigen::Index q = 0; q < nc; ++q) {
    G(2 * q, 2 * q) = -s.mu;
    G(2 * q, 2 * q + 1) = 1.0;
    G(2 * q + 1, 2 * q) = -s.mu;
    G(2 * q + 1, 2 * q + 1) = -1.0;
  }
  return G;
}

double mean_normal(const BalanceSystem& s, const VectorXd& F) {
  const int per = s.unknowns_per_contact();
  double sum = 0.0;
  for (std::size_t q = 0; q < s.contacts.size(); ++q) sum += F[static_cast<Eigen::Index>(q) * per];
  return s.contacts.empty() ? 0.0 : sum / static_cast<double>(s.contacts.size());
}

}  // namespace

BalanceSystem balance_system(const Packing& p, const ModelParams& model, RattlerRule rule) {
  const ForceEvaluation e = evaluate_forces(p, model);
  const std::size_t n = p.size();

  // The network exactly as measure() counts it: load-bearing contacts, then
  // recursive rattler removal, then the bearing contacts among non-rattlers.
  std::vector<std::array<int, 2>> bearing;
  for (std::size_t c = 0; c < p.contacts.size(); ++c)
    if (e.contacts[c].force.fn > 0.0) bearing.push_back({p.contacts[c].i, p.contacts[c].j});
  const std::vector<bool> rattler = find_rattlers(n, bearing, min_contacts_for(rule, p.mu));

  BalanceSystem s;
  s.frictional = p.mu > 0.0;
  s.mu = p.mu;
  std::vector<int> block(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (!rattler[i]) {
      block[i] = static_cast<int>(s.disks.size());
      s.disks.push_back(static_cast<int>(i));
    }
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const Contact& k = p.contacts[c];
    if (e.contacts[c].force.fn > 0.0 && !rattler[k.i] && !rattler[k.j]) {
      s.contacts.push_back(static_cast<int>(c));
      s.geometry.push_back(e.contacts[c].geometry);
    }
  }

  const int rows_per_disk = s.frictional ? 3 : 2;
  const int per = s.unknowns_per_contact();
  const Eigen::Index nc = static_cast<Eigen::Index>(s.contacts.size());
  s.A = MatrixXd::Zero(static_cast<Eigen::Index>(s.disks.size()) * rows_per_disk, nc * per);
  s.f_dem = VectorXd::Zero(nc * per);
  for (Eigen::Index q = 0; q < nc; ++q) {
    const Contact& k = p.contacts[s.contacts[q]];
    const PairGeometry& g = s.geometry[q];
    const Eigen::Index bi = block[k.i] * rows_per_disk;
    const Eigen::Index bj = block[k.j] * rows_per_disk;
    const Eigen::Index col = q * per;
    // f_n: +n on i, -n on j.
    s.A(bi, col) += g.n.x;
    s.A(bi + 1, col) += g.n.y;
    s.A(bj, col) -= g.n.x;
    s.A(bj + 1, col) -= g.n.y;
    s.f_dem[col] = e.contacts[s.contacts[q]].force.fn;
    if (s.frictional) {
      // f_t: +t on i, -t on j; torque -(r/2) f_t on both (contact_law.hpp).
      s.A(bi, col + 1) += g.t.x;
      s.A(bi + 1, col + 1) += g.t.y;
      s.A(bj, col + 1) -= g.t.x;
      s.A(bj + 1, col + 1) -= g.t.y;
      s.A(bi + 2, col + 1) -= 0.5 * g.r;
      s.A(bj + 2, col + 1) -= 0.5 * g.r;
      s.f_dem[col + 1] = e.contacts[s.contacts[q]].force.ft;
    }
  }

  // P and Sigma_xy are linear in F: read their coefficients off stress_tensor()
  // one unit force at a time, so the convention is measurements.cpp's own.
  s.pressure_row = VectorXd::Zero(nc * per);
  s.sigma_xy_row = VectorXd::Zero(nc * per);
  for (Eigen::Index col = 0; col < nc * per; ++col) {
    VectorXd unit = VectorXd::Zero(nc * per);
    unit[col] = 1.0;
    const StressTensor st = network_stress(p, s, unit);
    s.pressure_row[col] = st.pressure();
    s.sigma_xy_row[col] = st.xy;
  }
  return s;
}

StressTensor network_stress(const Packing& p, const BalanceSystem& s, const VectorXd& F) {
  const int per = s.unknowns_per_contact();
  ForceEvaluation e;
  e.contacts.resize(s.contacts.size());
  for (std::size_t q = 0; q < s.contacts.size(); ++q) {
    const PairGeometry& g = s.geometry[q];
    const double fn = F[static_cast<Eigen::Index>(q) * per];
    const double ft = s.frictional ? F[static_cast<Eigen::Index>(q) * per + 1] : 0.0;
    e.contacts[q].geometry = g;
    e.contacts[q].force.fn = fn;
    e.contacts[q].force.ft = ft;
    e.contacts[q].force.force_i = fn * g.n + ft * g.t;
  }
  return stress_tensor(p, e);
}

ForceBalanceCheck check_forces(const BalanceSystem& s, const VectorXd& F) {
  ForceBalanceCheck c;
  const double norm = F.norm();
  c.residual = norm > 0.0 ? (s.A * F).norm() / norm : 0.0;
  const double scale = mean_normal(s, F);
  const int per = s.unknowns_per_contact();
  double excess = 0.0;
  for (std::size_t q = 0; q < s.contacts.size(); ++q) {
    const double fn = F[static_cast<Eigen::Index>(q) * per];
    excess = std::max(excess, -fn);
    if (s.frictional)
      excess = std::max(excess, std::fabs(F[static_cast<Eigen::Index>(q) * per + 1]) - s.mu * fn);
  }
  c.constraint_excess = scale > 0.0 ? excess / scale : excess;
  return c;
}

void NullspaceOptions::validate() const {
  auto bad = [](const std::string& field, const std::string& rule, long long v) {
    throw ConfigError("nullspace." + field + " must be " + rule + " (got " + std::to_string(v) +
                      ")");
  };
  if (samples < 1) bad("samples", ">= 1", samples);
  if (chains < 1) bad("chains", ">= 1", chains);
  if (burn_in_sweeps < 0) bad("burn_in_sweeps", ">= 0", burn_in_sweeps);
  if (thin_sweeps < 1) bad("thin_sweeps", ">= 1", thin_sweeps);
  if (histogram_bins < 1) bad("histogram_bins", ">= 1", histogram_bins);
}

Histogram make_histogram(const std::vector<double>& values, int bins) {
  Histogram h;
  h.counts.assign(static_cast<std::size_t>(std::max(bins, 1)), 0);
  if (values.empty()) return h;
  h.lo = *std::min_element(values.begin(), values.end());
  h.hi = *std::max_element(values.begin(), values.end());
  const double width = (h.hi - h.lo) / static_cast<double>(h.counts.size());
  for (double v : values) {
    std::size_t b = width > 0.0 ? static_cast<std::size_t>((v - h.lo) / width) : 0;
    b = std::min(b, h.counts.size() - 1);
    ++h.counts[b];
  }
  return h;
}

NullspaceResult nullspace_ensemble(const Packing& p, const NullspaceOptions& o,
                                   const ModelParams& model, RattlerRule rule) {
  o.validate();
  const BalanceSystem s = balance_system(p, model, rule);
  NullspaceResult r;
  r.n_nonrattlers = static_cast<int>(s.disks.size());
  r.n_contacts = static_cast<int>(s.contacts.size());
  r.rows = s.rows();
  r.unknowns = s.unknowns();
  if (s.contacts.empty()) {
    r.status = "no_load";
    return r;
  }
  const Eigen::Index m = s.unknowns();

  // Rank and null space of A.
  const Eigen::BDCSVD<MatrixXd> svd(s.A, Eigen::ComputeFullV);
  const VectorXd& sv = svd.singularValues();
  r.sigma_max = sv.size() > 0 ? sv[0] : 0.0;
  r.rank_tolerance = static_cast<double>(std::max<Eigen::Index>(s.A.rows(), m)) *
                     std::numeric_limits<double>::epsilon() * r.sigma_max;
  for (Eigen::Index a = 0; a < sv.size(); ++a)
    if (sv[a] > r.rank_tolerance) ++r.rank;
  r.smallest_kept = r.rank > 0 ? sv[r.rank - 1] : 0.0;
  r.largest_dropped = r.rank < sv.size() ? sv[r.rank] : 0.0;
  r.nullity = static_cast<int>(m) - r.rank;
  const MatrixXd ZA = svd.matrixV().rightCols(r.nullity);

  // The packing's own forces, scaled by their mean normal force so that every
  // tolerance below is relative.
  const double scale = mean_normal(s, s.f_dem);
  const VectorXd f_dem = s.f_dem / scale;
  r.dem_residual = (s.A * f_dem).norm() / f_dem.norm();
  const double pressure_scaled = s.pressure_row.dot(f_dem);
  r.pressure = pressure_scaled * scale;
  r.dem_sigma_hat_xy = -s.sigma_xy_row.dot(f_dem) / pressure_scaled;

  // F_0: F_DEM projected onto null(A), then within null(A) onto P = P_DEM.
  const VectorXd w = ZA.transpose() * s.pressure_row;
  if (r.nullity == 0 || w.norm() <= 1e-12 * s.pressure_row.norm()) {
    r.status = "no_load";  // no balanced forces carry the packing's pressure
    return r;
  }
  VectorXd F0 = ZA * (ZA.transpose() * f_dem);
  F0 += ZA * w * ((pressure_scaled - s.pressure_row.dot(F0)) / w.squaredNorm());
  r.dem_projection_shift = (F0 - f_dem).norm() / f_dem.norm();

  // Z: orthonormal basis of null(A) orthogonal to the pressure row (columns
  // 2.. of the Householder reflection that maps w onto the first axis).
  r.affine_dimension = r.nullity - 1;
  MatrixXd Z(m, r.affine_dimension);
  if (r.affine_dimension > 0) {
    const Eigen::HouseholderQR<MatrixXd> qr(w);
    const MatrixXd Q = qr.householderQ() * MatrixXd::Identity(r.nullity, r.nullity);
    Z = ZA * Q.rightCols(r.affine_dimension);
  }

  const MatrixXd G = inequality_matrix(s);
  const VectorXd slack0 = -(G * F0);
  r.dem_min_slack = slack0.minCoeff();
  for (Eigen::Index j = 0; j < slack0.size(); ++j)
    if (slack0[j] < 0.0) ++r.dem_violated;
  for (int c : s.contacts)
    if (p.contacts[c].sliding) ++r.n_sliding;

  auto sigma_hat = [&](const VectorXd& F) {
    return -s.sigma_xy_row.dot(F) / s.pressure_row.dot(F);
  };
  auto record_checks = [&](const VectorXd& F) {
    const ForceBalanceCheck c = check_forces(s, F);
    r.max_sample_residual = std::max(r.max_sample_residual, c.residual);
    r.max_sample_excess = std::max(r.max_sample_excess, c.constraint_excess);
  };

  // The polytope { w : G_K (F_base + Z w) <= 0 } over the inequality rows K
  // not (yet) known to be implicit equalities. Phase I either finds room
  // inside or names the implicit equalities; they join the equalities
  // (F_base and Z shrink to their solution set) and the search repeats.
  // A row that the equalities already pin (|G_j Z| at rounding level: a
  // contact whose force balance alone fixes, usually to zero) is constant on
  // the polytope: dropped if satisfied (counted as an implicit equality when
  // it holds with equality), and the polytope is empty if it is violated.
  constexpr double kPinnedRow = 1e-10;     // |G_j Z| / |G_j|; Z's null directions are ~1e-15
  constexpr double kFaceTolerance = 1e-9;  // slack in units of <f_n>
  VectorXd F_base = F0;
  std::vector<Eigen::Index> rows_left;
  for (Eigen::Index j = 0; j < G.rows(); ++j) rows_left.push_back(j);
  bool empty = false;
  auto polytope_of = [&](const MatrixXd& basis) {
    std::vector<Eigen::Index> free_rows;
    for (Eigen::Index j : rows_left) {
      const double h_j = -G.row(j).dot(F_base);
      if ((G.row(j) * basis).norm() > kPinnedRow * G.row(j).norm()) {
        free_rows.push_back(j);
      } else if (h_j < -kFaceTolerance) {
        empty = true;
      } else if (h_j <= kFaceTolerance) {
        ++r.implicit_equalities;
      }
    }
    rows_left = free_rows;
    Polytope poly{MatrixXd(static_cast<Eigen::Index>(rows_left.size()), basis.cols()),
                  VectorXd(static_cast<Eigen::Index>(rows_left.size()))};
    for (std::size_t a = 0; a < rows_left.size(); ++a) {
      poly.C.row(static_cast<Eigen::Index>(a)) = G.row(rows_left[a]) * basis;
      poly.h[static_cast<Eigen::Index>(a)] = -G.row(rows_left[a]).dot(F_base);
    }
    return poly;
  };
  Polytope polytope;
  AnalyticCentre centre;
  VectorXd guess;
  for (;;) {
    r.dimension = static_cast<int>(Z.cols());
    if (r.dimension == 0) {
      // The polytope is the single point F_base, if that is admissible.
      const double worst = (G * F_base).maxCoeff();
      if (worst > kFaceTolerance) {
        r.status = "empty";
        r.infeasibility = worst;
        return r;
      }
      r.status = "point";
      r.n_samples = 1;
      r.mean = r.min = r.max = sigma_hat(F_base);
      r.sd = 0.0;
      r.split_rhat = 1.0;
      r.ess = 1.0;
      r.dem_percentile = 50.0;
      r.dem_z = 0.0;
      record_checks(F_base);
      r.chains = {{r.mean}};
      r.histogram = make_histogram({r.mean}, o.histogram_bins);
      if (o.keep_force_samples) r.force_samples = F_base * scale;
      return r;
    }
    polytope = polytope_of(Z);
    if (empty) {
      r.status = "empty";  // a pinned inequality is violated: no solution
      return r;
    }
    guess = Z.transpose() * (F0 - F_base);  // F_0 projected onto the current affine set
    centre = analytic_centre(polytope, guess);
    if (centre.interior) break;
    if (centre.empty) {
      r.status = "empty";
      r.infeasibility = centre.infeasibility;
      return r;
    }
    if (centre.implicit_equalities.empty()) {
      r.status = "no_interior";
      return r;
    }
    // Solve G_I (F_base + Z w) = 0 for w = w_p + N v (SVD, relative
    // tolerance 1e-9: the rows are exact combinations, far from that).
    const Eigen::Index ni = static_cast<Eigen::Index>(centre.implicit_equalities.size());
    MatrixXd M(ni, Z.cols());
    VectorXd rhs(ni);
    std::vector<Eigen::Index> kept;
    for (Eigen::Index a = 0; a < ni; ++a) {
      M.row(a) = polytope.C.row(centre.implicit_equalities[a]);
      rhs[a] = polytope.h[centre.implicit_equalities[a]];  // C w = h on the face
    }
    for (std::size_t a = 0; a < rows_left.size(); ++a)
      if (std::find(centre.implicit_equalities.begin(), centre.implicit_equalities.end(),
                    static_cast<int>(a)) == centre.implicit_equalities.end())
        kept.push_back(rows_left[a]);
    Eigen::JacobiSVD<MatrixXd> reduce(M, Eigen::ComputeThinU | Eigen::ComputeFullV);
    reduce.setThreshold(1e-9);
    const VectorXd w_p = reduce.solve(rhs);
    if ((M * w_p - rhs).norm() > kFaceTolerance * std::max(1.0, rhs.norm())) {
      r.status = "empty";  // the implicit equalities contradict each other
      return r;
    }
    const Eigen::Index rank_i = reduce.rank();
    F_base += Z * w_p;
    Z = MatrixXd(Z * reduce.matrixV().rightCols(Z.cols() - rank_i));
    r.implicit_equalities += static_cast<int>(ni);
    rows_left = kept;
  }

  // A strictly interior start: F_0 itself when it is, else F_0 moved toward
  // the analytic centre by the smallest fraction that clears every face.
  const double centre_slack = polytope.slack(centre.centre).minCoeff();
  const double clearance = std::min(kFaceTolerance, 0.5 * centre_slack);
  VectorXd start = centre.centre;
  r.nudge = 1.0;
  for (double eps : {0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 0.5}) {
    const VectorXd y = guess + eps * (centre.centre - guess);
    if (polytope.slack(y).minCoeff() > clearance) {
      start = y;
      r.nudge = eps;
      break;
    }
  }

  HitAndRunOptions h;
  h.chains = o.chains;
  h.samples_per_chain = (o.samples + o.chains - 1) / o.chains;
  h.burn_in_sweeps = o.burn_in_sweeps;
  h.thin_sweeps = o.thin_sweeps;
  h.seed = o.seed;
  const HitAndRunSamples samples =
      hit_and_run(polytope, start, rounding_transform(centre.hessian), h);
  r.steps = samples.steps;
  r.status = "sampled";
  r.n_samples = static_cast<int>(samples.points.cols());

  r.chains.assign(static_cast<std::size_t>(h.chains), {});
  std::vector<double> all;
  all.reserve(static_cast<std::size_t>(r.n_samples));
  if (o.keep_force_samples) r.force_samples.resize(m, r.n_samples);
  for (Eigen::Index col = 0; col < samples.points.cols(); ++col) {
    const VectorXd F = F_base + Z * samples.points.col(col);
    const double v = sigma_hat(F);
    r.chains[static_cast<std::size_t>(col / h.samples_per_chain)].push_back(v);
    all.push_back(v);
    record_checks(F);
    if (o.keep_force_samples) r.force_samples.col(col) = F * scale;
  }

  const ChainDiagnostics d = diagnose_chains(r.chains);
  r.mean = d.mean;
  r.sd = d.sd;
  r.split_rhat = d.split_rhat;
  r.ess = d.ess;
  r.standard_error = d.standard_error;
  r.min = *std::min_element(all.begin(), all.end());
  r.max = *std::max_element(all.begin(), all.end());
  double below = 0.0;
  for (double v : all)
    below += v < r.dem_sigma_hat_xy ? 1.0 : (v == r.dem_sigma_hat_xy ? 0.5 : 0.0);
  r.dem_percentile = 100.0 * below / static_cast<double>(all.size());
  r.dem_z = r.sd > 0.0 ? (r.dem_sigma_hat_xy - r.mean) / r.sd : 0.0;
  r.histogram = make_histogram(all, o.histogram_bins);
  return r;
}

}  // namespace jamode
