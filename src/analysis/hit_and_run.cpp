#include "jamode/analysis/hit_and_run.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"

namespace jamode {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Standard normal deviate by Marsaglia's polar method (only uniform draws,
/// a square root and a logarithm: reproducible for a given seed and libm).
double normal(Random& rng) {
  for (;;) {
    const double u = rng.uniform(-1.0, 1.0);
    const double v = rng.uniform(-1.0, 1.0);
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

/// Largest alpha in (0, 1] keeping every u_j + alpha du_j > 0, times 0.99.
double step_to_boundary(const VectorXd& u, const VectorXd& du) {
  double alpha = 1.0;
  for (Eigen::Index j = 0; j < u.size(); ++j)
    if (du[j] < 0.0) alpha = std::min(alpha, -0.99 * u[j] / du[j]);
  return alpha;
}

double log_barrier(const VectorXd& u) { return -u.array().log().sum(); }

/// Phase I: minimize t s - sum_j log(s + slack_j(y)) over (y, s) for growing t
/// (the central path of min { s : C y - h <= s }), stopping as soon as
/// s < -clearance (then y is strictly inside with room to spare).
struct PhaseOne {
  bool found = false;
  VectorXd y;
  double s = 0.0;
  double t = 0.0;
  VectorXd u;  ///< s + slack(y), > 0
};
PhaseOne phase_one(const Polytope& P, VectorXd y, double clearance, int& newton_steps) {
  const Eigen::Index k = P.C.cols();
  const Eigen::Index m = P.C.rows();
  VectorXd slack = P.slack(y);
  const double scale = std::max(1.0, P.h.cwiseAbs().maxCoeff());
  PhaseOne r;
  double s = -slack.minCoeff() + 1e-2 * scale;
  double t = 1.0 / scale;
  for (; t < 1e14 / scale; t *= 8.0) {
    for (int it = 0; it < 60; ++it) {
      const VectorXd u = slack.array() + s;
      const VectorXd inv = u.cwiseInverse();
      const VectorXd inv2 = inv.cwiseAbs2();
      MatrixXd H(k + 1, k + 1);
      H.topLeftCorner(k, k) = P.C.transpose() * inv2.asDiagonal() * P.C;
      H.topRightCorner(k, 1) = -P.C.transpose() * inv2;
      H.bottomLeftCorner(1, k) = H.topRightCorner(k, 1).transpose();
      H(k, k) = inv2.sum();
      VectorXd g(k + 1);
      g.head(k) = P.C.transpose() * inv;
      g[k] = t - inv.sum();
      const VectorXd dz = -H.ldlt().solve(g);
      ++newton_steps;
      const VectorXd du = dz[k] * VectorXd::Ones(m) - P.C * dz.head(k);
      double alpha = step_to_boundary(u, du);
      const double f0 = t * s + log_barrier(u);
      const double slope = g.dot(dz);
      while (alpha > 1e-12 &&
             t * (s + alpha * dz[k]) + log_barrier(u + alpha * du) > f0 + 0.25 * alpha * slope)
        alpha *= 0.5;
      y += alpha * dz.head(k);
      s += alpha * dz[k];
      slack = P.slack(y);
      if (s < -clearance && slack.minCoeff() > clearance) {
        r.found = true;
        break;
      }
      if (!(-slope > 1e-10)) break;  // centred for this t
    }
    if (r.found) break;
  }
  r.y = y;
  r.s = s;
  r.t = t;
  r.u = slack.array() + s;
  return r;
}

}  // namespace

AnalyticCentre analytic_centre(const Polytope& P, const VectorXd& guess) {
  AnalyticCentre a;
  const Eigen::Index k = P.C.cols();
  if (guess.size() != k) throw ConfigError("analytic_centre: guess has the wrong dimension");
  VectorXd y = guess;
  const double clearance = 1e-9 * std::max(1.0, P.h.cwiseAbs().maxCoeff());
  if (!(P.slack(y).minCoeff() > clearance)) {
    const PhaseOne one = phase_one(P, y, clearance, a.newton_steps);
    y = one.y;
    if (!one.found) {
      // No room inside: min_y max_j (C_j y - h_j) = s* >= -clearance. On the
      // central path the dual estimates lambda_j = 1 / (t u_j) (summing to 1)
      // tend to a strictly complementary solution, which is positive exactly
      // on the constraints that are tight at every point of the polytope
      // (Goldman-Tucker): those are the implicit equalities.
      a.centre = y;
      a.min_slack = P.slack(y).minCoeff();
      a.infeasibility = one.s;
      if (one.s > clearance) {
        // Far from any feasible point: the dual estimates certify emptiness
        // (Farkas), they do not name equalities.
        a.empty = true;
        return a;
      }
      const double m = static_cast<double>(P.C.rows());
      for (Eigen::Index j = 0; j < one.u.size(); ++j)
        if (1.0 / (one.t * one.u[j]) > 1e-3 / m)
          a.implicit_equalities.push_back(static_cast<int>(j));
      return a;
    }
  }
  // Phase II: damped Newton on -sum log(slack). Stop at a Newton decrement
  // lambda^2 below 1e-20 (the barrier is self-concordant, so this is
  // quadratic-convergence territory) or after 200 steps.
  VectorXd slack = P.slack(y);
  for (int it = 0; it < 200; ++it) {
    const VectorXd inv = slack.cwiseInverse();
    const MatrixXd H = P.C.transpose() * inv.cwiseAbs2().asDiagonal() * P.C;
    const VectorXd g = P.C.transpose() * inv;
    const VectorXd dy = -H.ldlt().solve(g);
    ++a.newton_steps;
    const double decrement2 = -g.dot(dy);
    if (decrement2 < 1e-20) break;
    const VectorXd ds = -(P.C * dy);
    double alpha = step_to_boundary(slack, ds);
    const double f0 = log_barrier(slack);
    while (alpha > 1e-12 && log_barrier(slack + alpha * ds) > f0 - 0.25 * alpha * decrement2)
      alpha *= 0.5;
    y += alpha * dy;
    slack = P.slack(y);
  }
  a.interior = slack.minCoeff() > 0.0;
  a.centre = y;
  a.min_slack = slack.minCoeff();
  a.hessian = P.C.transpose() * slack.cwiseInverse().cwiseAbs2().asDiagonal() * P.C;
  return a;
}

void HitAndRunOptions::validate() const {
  if (chains < 1)
    throw ConfigError("hit_and_run.chains must be >= 1 (got " + std::to_string(chains) + ")");
  if (samples_per_chain < 1)
    throw ConfigError("hit_and_run.samples_per_chain must be >= 1 (got " +
                      std::to_string(samples_per_chain) + ")");
  if (burn_in_sweeps < 0)
    throw ConfigError("hit_and_run.burn_in_sweeps must be >= 0 (got " +
                      std::to_string(burn_in_sweeps) + ")");
  if (thin_sweeps < 1)
    throw ConfigError("hit_and_run.thin_sweeps must be >= 1 (got " + std::to_string(thin_sweeps) +
                      ")");
}

MatrixXd rounding_transform(const MatrixXd& hessian) {
  const Eigen::LLT<MatrixXd> llt(hessian);
  if (llt.info() != Eigen::Success)
    throw InputError(
        "rounding_transform: the barrier Hessian is not positive definite "
        "(the polytope is flat in some direction)");
  // L^{-T} = solve(L^T, I).
  return llt.matrixU().solve(MatrixXd::Identity(hessian.rows(), hessian.cols()));
}

HitAndRunSamples hit_and_run(const Polytope& P, const VectorXd& start, const MatrixXd& transform,
                             const HitAndRunOptions& o) {
  o.validate();
  const Eigen::Index k = P.C.cols();
  if (start.size() != k || transform.rows() != k || transform.cols() != k)
    throw ConfigError("hit_and_run: start or transform has the wrong dimension");
  if (k == 0) throw ConfigError("hit_and_run: the polytope has dimension 0");
  if (!(P.slack(start).minCoeff() > 0.0))
    throw InputError(
        "hit_and_run: the start point is not strictly inside the polytope "
        "(smallest slack " +
        std::to_string(P.slack(start).minCoeff()) + ")");

  // Work in rounded coordinates u, y = start + T u: the constraints become
  // (C T) u <= h - C start and a step costs one product (C T) u_hat.
  const MatrixXd CT = P.C * transform;
  const VectorXd h0 = P.slack(start);

  HitAndRunSamples out;
  out.dimension = static_cast<int>(k);
  out.chains = o.chains;
  out.samples_per_chain = o.samples_per_chain;
  out.points.resize(k, static_cast<Eigen::Index>(o.chains) * o.samples_per_chain);

  std::uint64_t stream = o.seed;
  VectorXd direction(k), c(CT.rows());
  for (int chain = 0; chain < o.chains; ++chain) {
    Random rng(splitmix64(stream));
    VectorXd u = VectorXd::Zero(k);
    VectorXd slack = h0;
    long long since_refresh = 0;
    auto step = [&] {
      for (Eigen::Index a = 0; a < k; ++a) direction[a] = normal(rng);
      c.noalias() = CT * direction;
      double t_min = -kInf, t_max = kInf;
      for (Eigen::Index j = 0; j < c.size(); ++j) {
        // Rounding can leave a slack a hair below zero; treat it as on the face.
        const double sj = std::max(slack[j], 0.0);
        if (c[j] > 0.0)
          t_max = std::min(t_max, sj / c[j]);
        else if (c[j] < 0.0)
          t_min = std::max(t_min, sj / c[j]);
      }
      if (!std::isfinite(t_min) || !std::isfinite(t_max))
        throw InputError("hit_and_run: the polytope is unbounded");
      const double t = rng.uniform(t_min, t_max);
      u.noalias() += t * direction;
      slack.noalias() -= t * c;
      ++out.steps;
      // Refresh the slacks from u now and then so rounding does not accumulate.
      if (++since_refresh == 512) {
        slack = h0 - CT * u;
        since_refresh = 0;
      }
    };
    const long long burn = static_cast<long long>(o.burn_in_sweeps) * k;
    const long long thin = static_cast<long long>(o.thin_sweeps) * k;
    for (long long s = 0; s < burn; ++s) step();
    for (int n = 0; n < o.samples_per_chain; ++n) {
      for (long long s = 0; s < thin; ++s) step();
      out.points.col(static_cast<Eigen::Index>(chain) * o.samples_per_chain + n) =
          start + transform * u;
    }
  }
  return out;
}

ChainDiagnostics diagnose_chains(const std::vector<std::vector<double>>& draws) {
  ChainDiagnostics d;
  std::size_t total = 0;
  double sum = 0.0;
  for (const auto& ch : draws) {
    total += ch.size();
    for (double x : ch) sum += x;
  }
  if (total == 0) return d;
  d.mean = sum / static_cast<double>(total);
  double ss = 0.0;
  for (const auto& ch : draws)
    for (double x : ch) ss += (x - d.mean) * (x - d.mean);
  d.sd = total > 1 ? std::sqrt(ss / static_cast<double>(total - 1)) : 0.0;
  d.ess = static_cast<double>(total);
  d.standard_error = d.sd / std::sqrt(d.ess);

  // Split every chain into halves (BDA3 sec. 11.4) so that a drift within a
  // chain shows up as a difference between its halves.
  std::size_t n = std::numeric_limits<std::size_t>::max();
  for (const auto& ch : draws) n = std::min(n, ch.size() / 2);
  if (n < 2) {
    d.split_rhat = std::numeric_limits<double>::quiet_NaN();
    return d;
  }
  std::vector<std::vector<double>> split;
  for (const auto& ch : draws) {
    split.emplace_back(ch.begin(), ch.begin() + static_cast<std::ptrdiff_t>(n));
    split.emplace_back(ch.end() - static_cast<std::ptrdiff_t>(n), ch.end());
  }
  const std::size_t M = split.size();
  std::vector<double> means(M, 0.0), vars(M, 0.0);
  for (std::size_t m = 0; m < M; ++m) {
    for (double x : split[m]) means[m] += x;
    means[m] /= static_cast<double>(n);
    for (double x : split[m]) vars[m] += (x - means[m]) * (x - means[m]);
    vars[m] /= static_cast<double>(n - 1);
  }
  double grand = 0.0, W = 0.0;
  for (std::size_t m = 0; m < M; ++m) {
    grand += means[m] / static_cast<double>(M);
    W += vars[m] / static_cast<double>(M);
  }
  double B_over_n = 0.0;
  for (double mm : means) B_over_n += (mm - grand) * (mm - grand);
  B_over_n /= static_cast<double>(M - 1);
  const double nn = static_cast<double>(n);
  const double var_plus = (nn - 1.0) / nn * W + B_over_n;
  if (W <= 0.0) {
    d.split_rhat = B_over_n > 0.0 ? kInf : 1.0;
    return d;
  }
  d.split_rhat = std::sqrt(var_plus / W);

  // ESS from the combined autocorrelation rho_t = 1 - (W - mean_m acov_m(t)) / var_plus,
  // summed in pairs until a pair turns negative, the pairs kept monotone
  // (Geyer's initial monotone sequence, as in BDA3 eq. 11.8 and Stan).
  auto mean_acov = [&](std::size_t lag) {
    double acc = 0.0;
    for (std::size_t m = 0; m < M; ++m) {
      double a = 0.0;
      for (std::size_t i = 0; i + lag < n; ++i)
        a += (split[m][i] - means[m]) * (split[m][i + lag] - means[m]);
      acc += a / nn;  // the biased estimator, as in BDA3
    }
    return acc / static_cast<double>(M);
  };
  auto rho = [&](std::size_t lag) { return 1.0 - (W - mean_acov(lag)) / var_plus; };
  double tau = -1.0;
  double previous_pair = kInf;
  for (std::size_t t = 0; t + 1 < n; t += 2) {
    double pair = (t == 0 ? 1.0 : rho(t)) + rho(t + 1);
    if (pair < 0.0) break;
    pair = std::min(pair, previous_pair);
    previous_pair = pair;
    tau += 2.0 * pair;
  }
  // An anticorrelated chain can give tau < 1 (ESS above the draw count); cap
  // at log10(total) draws' worth as Stan does, which keeps the error honest.
  const double total_d = static_cast<double>(M * n);
  tau = std::max(tau, 1.0 / std::log10(std::max(total_d, 10.0)));
  d.ess = total_d / tau;
  d.standard_error = d.sd / std::sqrt(d.ess);
  return d;
}

}  // namespace jamode
