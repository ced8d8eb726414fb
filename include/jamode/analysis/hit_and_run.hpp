// Uniform sampling of a bounded convex polytope by hit-and-run.
//
// The polytope is P = { y in R^k : C y <= h } (one row of C per inequality),
// bounded with a non-empty interior. Hit-and-run (Smith 1984) moves from a
// point y by drawing a direction d, intersecting the line y + t d with P
// exactly (the chord [t_min, t_max] follows from the slacks s = h - C y and
// c = C d: t <= s_j / c_j where c_j > 0, t >= s_j / c_j where c_j < 0) and
// jumping to a uniform point of the chord. The uniform distribution on P is
// stationary for any direction distribution that is symmetric and fixed, so
// the directions may be drawn isotropically in *rounded* coordinates
// u = T^{-1} (y - y_c): d = T u_hat with u_hat uniform on the unit sphere.
// jamode takes T from the Dikin ellipsoid at the analytic centre y_c
// (H = C^T diag(1/s^2) C = L L^T, T = L^{-T}): the ellipsoid lies inside P and
// P inside it scaled by the number of constraints, so a thin polytope (the
// tangential forces of mu = 0.1 span a tenth of the normal ones) looks round
// to the sampler and mixes in O(k^2) steps instead of O(k^2 aspect^2).
// (Rounding as in Haraldsdottir et al. 2017, "CHRR", with the Dikin ellipsoid
// in place of a maximum-volume one.)
//
// Several chains start from the same point with independent streams of
// jamode's portable generator; each discards a burn-in and then records one
// point every `thin` sweeps (a sweep is k steps). Convergence is judged from
// a scalar function of the points by the split-chain potential scale
// reduction R-hat and the effective sample size (Gelman et al., Bayesian Data
// Analysis 3rd ed., sec. 11.4-11.5; Geyer's initial monotone sequence).
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace jamode {

/// { y : C y <= h }.
struct Polytope {
  Eigen::MatrixXd C;
  Eigen::VectorXd h;
  int dimension() const { return static_cast<int>(C.cols()); }
  /// h - C y.
  Eigen::VectorXd slack(const Eigen::VectorXd& y) const { return h - C * y; }
};

/// Analytic centre argmin_y -sum_j log(h_j - C_j y), reached from `guess` by a
/// phase-I barrier method (when `guess` is not inside by at least
/// 1e-9 max(1, |h|_inf)) and damped Newton steps. `interior` is false when no
/// point has every slack above that clearance. Then `infeasibility` is phase
/// I's min_y max_j (C_j y - h_j): above the clearance the polytope is empty
/// (`empty`); otherwise it is flat, and `implicit_equalities` lists the
/// constraints that hold with equality on all of it, read off phase I's dual
/// estimates. `centre` is then the phase-I point.
struct AnalyticCentre {
  bool interior = false;
  bool empty = false;
  Eigen::VectorXd centre;
  Eigen::MatrixXd hessian;  ///< C^T diag(1/s^2) C at the centre
  double min_slack = 0.0;
  double infeasibility = 0.0;
  int newton_steps = 0;
  std::vector<int> implicit_equalities;  ///< rows of C (only when flat)
};
AnalyticCentre analytic_centre(const Polytope& polytope, const Eigen::VectorXd& guess);

struct HitAndRunOptions {
  int chains = 4;  ///< independent chains, all started at `start`
  int samples_per_chain = 2500;
  int burn_in_sweeps = 200;  ///< sweeps discarded at the start of each chain
  int thin_sweeps = 1;       ///< sweeps between recorded points
  std::uint64_t seed = 1;
  /// Throws ConfigError naming the field and value.
  void validate() const;
};

struct HitAndRunSamples {
  int dimension = 0;
  int chains = 0;
  int samples_per_chain = 0;
  /// dimension x (chains * samples_per_chain); chain c holds the columns
  /// [c * samples_per_chain, (c + 1) * samples_per_chain).
  Eigen::MatrixXd points;
  long long steps = 0;  ///< hit-and-run moves made, burn-in included
};

/// Samples `polytope` uniformly from `start`, which must be strictly inside
/// (throws InputError otherwise). Directions are d = transform * u_hat; pass
/// the identity for plain hit-and-run, or rounding_transform(hessian).
HitAndRunSamples hit_and_run(const Polytope& polytope, const Eigen::VectorXd& start,
                             const Eigen::MatrixXd& transform, const HitAndRunOptions& options);

/// T = L^{-T} for H = L L^T (Cholesky): isotropic u maps to directions shaped
/// like the Dikin ellipsoid {d : d^T H d <= 1}.
Eigen::MatrixXd rounding_transform(const Eigen::MatrixXd& hessian);

/// Convergence figures of one scalar observed along several equal-length chains.
struct ChainDiagnostics {
  double mean = 0.0;
  double sd = 0.0;              ///< over all draws (n - 1 in the denominator)
  double split_rhat = 1.0;      ///< ~1 when converged; > 1.01 is a warning sign
  double ess = 0.0;             ///< effective sample size over all chains
  double standard_error = 0.0;  ///< sd / sqrt(ess), the Monte Carlo error of the mean
};
/// `draws[c]` is chain c. Chains of fewer than 4 draws give R-hat = NaN and
/// ESS = the number of draws. A constant scalar gives sd = 0, R-hat = 1,
/// ESS = the number of draws.
ChainDiagnostics diagnose_chains(const std::vector<std::vector<double>>& draws);

}  // namespace jamode
