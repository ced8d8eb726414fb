// Force indeterminacy of a packing: the null-space force ensemble (SPEC 7).
//
// The contact network is the load-bearing contacts (f_n > 0) among the
// non-rattlers, as measure() defines them. With contact c between disks i < j,
// d = r_i - r_j (minimum image in the Lees-Edwards box), r = |d|, n = d / r,
// t = (-n_y, n_x), the unknowns are F = (f_n, f_t) per contact, in the signs of
// the contact law (contact/contact_law.hpp):
//   force on i   +f_n n + f_t t,   force on j   -(f_n n + f_t t),
//   torque on i and on j   -(r/2) f_t   (lever arm r/2 to the contact point,
//                                        as in the paper; f_t = -Kt xi).
// Force and torque balance on the N' non-rattlers is A F = 0: 3N' rows
// (F_x, F_y, tau per disk, disks in index order) and 2 N_c columns
// (f_n, f_t per contact, contacts in the packing's order). For mu = 0 there is
// no tangential force: N_c columns and 2N' rows (the torque rows would be
// identically zero). Rank and null space come from a singular value
// decomposition; singular values at or below
//   tol = max(rows, columns) * eps * sigma_max
// (the LAPACK / NumPy matrix_rank convention) count as zero. The gap between
// the smallest kept and the largest dropped singular value is reported, so a
// borderline rank is visible.
//
// The packing's own forces F_DEM (from evaluate_forces) balance to the
// packing's residual: |A F_DEM| / |F_DEM| is reported. The pressure
// P = (1/2L^2) sum_c r f_n is linear in F, so fixing it to the packing's
// own is one more equality row. The solution set
//   { F : A F = 0, P(F) = P_DEM, f_n >= 0, |f_t| <= mu f_n }
// (for mu > 0 the two cone inequalities per contact imply f_n >= 0; for
// mu = 0, f_t = 0 and f_n >= 0 is the one inequality) is a bounded convex
// polytope of dimension at most nullity(A) - 1. It is parameterized around
// F_DEM:
//   F = F_0 + Z y,
// with Z an orthonormal basis of null(A) orthogonal to the pressure row and
// F_0 the orthogonal projection of F_DEM onto the equalities. Some
// inequalities may hold with equality on the whole polytope (a disk whose two
// contacts cannot be balanced inside the friction cones carries no force in
// any solution, though the DEM leaves ~1e-15 on them): phase I of the
// analytic-centre search finds them, they join the equalities (F = F_0 +
// Z (y_0 + N w)) and the polytope is sampled in its own, lower dimension.
// Faces that the equalities already pin (a contact whose force balance alone
// fixes to zero) are dropped and counted with them. Sliding
// contacts put F_DEM on the boundary and the projection can move it out by
// the balance residual; the sampler starts from F_0 nudged toward the
// analytic centre, just far enough to be strictly inside (the fraction is
// reported). Hit-and-run (analysis/hit_and_run.hpp) then samples the
// polytope uniformly in y, which, Z being orthonormal, is uniform in F.
// Each sample's Sigma_hat_xy = -Sigma_xy / P uses stress_tensor() of
// analysis/measurements.hpp. Forces are scaled by <f_n> of the packing inside
// the computation, so the tolerances are relative.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "jamode/analysis/hit_and_run.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

/// The balance matrix of a packing's non-rattler contact network.
struct BalanceSystem {
  bool frictional = true;  ///< mu > 0: (f_n, f_t) per contact; else f_n only
  double mu = 0.0;
  std::vector<int> disks;              ///< non-rattler disks, in row-block order
  std::vector<int> contacts;           ///< indices into Packing::contacts, column-block order
  std::vector<PairGeometry> geometry;  ///< per network contact
  Eigen::MatrixXd A;                   ///< rows() x unknowns()
  Eigen::VectorXd f_dem;               ///< the packing's own (f_n[, f_t]) per network contact
  Eigen::VectorXd pressure_row;        ///< P(F) = pressure_row . F
  Eigen::VectorXd sigma_xy_row;        ///< Sigma_xy(F) = sigma_xy_row . F
  int unknowns_per_contact() const { return frictional ? 2 : 1; }
  int rows() const { return static_cast<int>(A.rows()); }
  int unknowns() const { return static_cast<int>(A.cols()); }
};

/// Builds A, F_DEM and the stress functionals of `p` (forces from
/// evaluate_forces with `model`; rattlers by `rule`, as in measure()).
BalanceSystem balance_system(const Packing& p, const ModelParams& model = {},
                             RattlerRule rule = RattlerRule::automatic);

/// The stress of forces F on the network (stress_tensor() of the packing with
/// only the network's contacts carrying F).
StressTensor network_stress(const Packing& p, const BalanceSystem& s, const Eigen::VectorXd& F);

/// How well forces F (length unknowns(), ordered as the columns of A) satisfy
/// the constraints of the polytope.
struct ForceBalanceCheck {
  double residual = 0.0;           ///< |A F| / |F|
  double constraint_excess = 0.0;  ///< max(0, -f_n, |f_t| - mu f_n) / <f_n>
};
ForceBalanceCheck check_forces(const BalanceSystem& s, const Eigen::VectorXd& F);

struct NullspaceOptions {
  int samples = 10000;  ///< recorded points, over all chains (rounded up to a multiple)
  int chains = 4;
  int burn_in_sweeps = 200;  ///< per chain; a sweep is `dimension` hit-and-run steps
  int thin_sweeps = 1;
  std::uint64_t seed = 1;
  int histogram_bins = 20;
  bool keep_force_samples = false;  ///< fill NullspaceResult::force_samples (tests)
  /// Throws ConfigError naming the field and value.
  void validate() const;
};

struct Histogram {
  double lo = 0.0, hi = 0.0;  ///< range of the bins (the samples' min and max)
  std::vector<long long> counts;
};

struct NullspaceResult {
  // The network and the matrix.
  int n_nonrattlers = 0;  ///< N'
  int n_contacts = 0;     ///< N_c
  int rows = 0;
  int unknowns = 0;
  int rank = 0;
  int nullity = 0;           ///< dim null(A) (pressure free)
  int affine_dimension = 0;  ///< dim of { A F = 0, P = P_DEM }: nullity - 1
  /// Inequalities that hold with equality on the whole polytope (e.g. both
  /// cone faces of a contact whose force must vanish in every solution).
  int implicit_equalities = 0;
  int dimension = 0;             ///< dim of the polytope itself (<= affine_dimension)
  double sigma_max = 0.0;        ///< largest singular value of A
  double rank_tolerance = 0.0;   ///< absolute threshold on singular values
  double smallest_kept = 0.0;    ///< smallest singular value above the threshold
  double largest_dropped = 0.0;  ///< largest at or below it (0 if none)
  // The packing's own forces.
  double pressure = 0.0;              ///< P of F_DEM on the network
  double dem_sigma_hat_xy = 0.0;      ///< Sigma_hat_xy of F_DEM on the network
  double dem_residual = 0.0;          ///< |A F_DEM| / |F_DEM|
  double dem_projection_shift = 0.0;  ///< |F_0 - F_DEM| / |F_DEM|
  double dem_min_slack = 0.0;  ///< smallest inequality slack at F_0, over <f_n> (< 0: outside)
  int n_sliding = 0;           ///< network contacts in the sliding state (on the cone)
  int dem_violated = 0;        ///< inequalities with slack < 0 at F_0
  double nudge = 0.0;          ///< start = F_0 + nudge (F_centre - F_0)
  // The ensemble.
  /// "sampled"; "point" (dimension 0); "empty" (no admissible forces at the
  /// packing's pressure: the DEM forces are not within rounding of an exact
  /// solution, e.g. a loosely balanced packing); "no_interior" (flat, and the
  /// flat directions could not be identified); "no_load" (no contacts, or no
  /// balanced forces with nonzero pressure: an unjammed network).
  std::string status;
  double infeasibility = 0.0;  ///< for "empty": the least max violation, over <f_n>
  int n_samples = 0;
  double mean = 0.0, sd = 0.0, min = 0.0, max = 0.0;  ///< of Sigma_hat_xy over the samples
  double split_rhat = 0.0, ess = 0.0, standard_error = 0.0;
  /// % of samples below the DEM value (ties count half; 50 for a point)
  double dem_percentile = 0.0;
  double dem_z = 0.0;                ///< (DEM - mean) / sd (0 when sd = 0)
  double max_sample_residual = 0.0;  ///< max over samples of |A F| / |F|
  double max_sample_excess = 0.0;    ///< max over samples of the constraint excess
  long long steps = 0;
  Histogram histogram;
  std::vector<std::vector<double>> chains;  ///< Sigma_hat_xy of the samples, per chain
  Eigen::MatrixXd force_samples;  ///< unknowns x n_samples, physical units (keep_force_samples)
};

/// The null-space ensemble of `p`. Never throws for a degenerate network: the
/// status says what was found.
NullspaceResult nullspace_ensemble(const Packing& p, const NullspaceOptions& options = {},
                                   const ModelParams& model = {},
                                   RattlerRule rule = RattlerRule::automatic);

/// Histogram of `values` over [min, max] with `bins` equal bins (the maximum
/// goes into the last bin).
Histogram make_histogram(const std::vector<double>& values, int bins);

}  // namespace jamode
