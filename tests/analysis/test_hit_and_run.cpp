// The hit-and-run core on polytopes whose uniform distribution is known in
// closed form (a simplex: Dirichlet(1, ..., 1) marginals; boxes: independent
// uniforms), the analytic centre, and the convergence diagnostics on chains
// with known effective sample sizes.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "jamode/analysis/hit_and_run.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

/// { x >= 0, sum x <= 1 } in R^k.
Polytope simplex(int k) {
  Polytope p;
  p.C = MatrixXd::Zero(k + 1, k);
  p.C.topRows(k) = -MatrixXd::Identity(k, k);
  p.C.row(k).setOnes();
  p.h = VectorXd::Zero(k + 1);
  p.h[k] = 1.0;
  return p;
}

/// { 0 <= x_a <= side_a }.
Polytope box(const std::vector<double>& side) {
  const int k = static_cast<int>(side.size());
  Polytope p;
  p.C = MatrixXd::Zero(2 * k, k);
  p.h = VectorXd::Zero(2 * k);
  for (int a = 0; a < k; ++a) {
    p.C(2 * a, a) = 1.0;
    p.h[2 * a] = side[a];
    p.C(2 * a + 1, a) = -1.0;
  }
  return p;
}

/// Coordinate `a` of the samples, split by chain.
std::vector<std::vector<double>> coordinate(const HitAndRunSamples& s, int a) {
  std::vector<std::vector<double>> chains(s.chains);
  for (int c = 0; c < s.chains; ++c)
    for (int n = 0; n < s.samples_per_chain; ++n)
      chains[c].push_back(s.points(a, c * s.samples_per_chain + n));
  return chains;
}

}  // namespace

TEST_CASE("analytic centre of a box is its centre, found from outside too",
          "[analysis][nullspace]") {
  const Polytope p = box({1.0, 4.0, 0.1});
  // Inside, on a corner and well outside: phase I must bring the last two in.
  for (const VectorXd& guess : {VectorXd(VectorXd::Constant(3, 0.05)), VectorXd(VectorXd::Zero(3)),
                                VectorXd(VectorXd::Constant(3, -7.0))}) {
    const AnalyticCentre a = analytic_centre(p, guess);
    REQUIRE(a.interior);
    // The barrier -log(x) - log(s - x) is minimal at s/2; Newton converges
    // quadratically, so 1e-9 is far above what is left.
    CHECK_THAT(a.centre[0], WithinAbs(0.5, 1e-9));
    CHECK_THAT(a.centre[1], WithinAbs(2.0, 1e-9));
    CHECK_THAT(a.centre[2], WithinAbs(0.05, 1e-9));
  }
}

TEST_CASE("analytic centre tells a flat polytope from an empty one", "[analysis][nullspace]") {
  // Flat: 0 <= x <= 1 and 0 <= y <= 0, a segment with no interior in R^2.
  // Phase I finds no room and names the two faces of y as the equalities.
  Polytope flat;
  flat.C = Eigen::MatrixXd(4, 2);
  flat.C << 1, 0, -1, 0, 0, 1, 0, -1;
  flat.h = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);
  const AnalyticCentre a = analytic_centre(flat, Eigen::Vector2d(0.3, 0.7));
  CHECK_FALSE(a.interior);
  CHECK_FALSE(a.empty);
  CHECK(a.implicit_equalities == std::vector<int>{2, 3});
  // Empty: x <= -1 and x >= 1. min_x max(x + 1, 1 - x) = 1 at x = 0.
  Polytope empty;
  empty.C = Eigen::MatrixXd(2, 1);
  empty.C << 1.0, -1.0;
  empty.h = Eigen::Vector2d(-1.0, -1.0);
  const AnalyticCentre b = analytic_centre(empty, Eigen::VectorXd::Constant(1, 5.0));
  CHECK_FALSE(b.interior);
  CHECK(b.empty);
  CHECK(b.implicit_equalities.empty());
  // The barrier path ends at t ~ 1e14, within m / t of the optimum.
  CHECK_THAT(b.infeasibility, WithinAbs(1.0, 1e-9));
}

TEST_CASE("hit-and-run samples a simplex uniformly: Dirichlet mean and sd",
          "[analysis][nullspace]") {
  const bool rounded = GENERATE(false, true);
  const int k = GENERATE(2, 4);
  const Polytope p = simplex(k);
  const AnalyticCentre a = analytic_centre(p, VectorXd::Constant(k, 0.1));
  REQUIRE(a.interior);
  const MatrixXd T = rounded ? rounding_transform(a.hessian) : MatrixXd::Identity(k, k);
  HitAndRunOptions o;
  o.chains = 4;
  o.samples_per_chain = 4000;
  o.burn_in_sweeps = 50;
  o.seed = 7;
  // Start off-centre, near a vertex, so burn-in has work to do.
  VectorXd start = VectorXd::Constant(k, 0.01);
  start[0] = 0.9;
  const HitAndRunSamples s = hit_and_run(p, start, T, o);
  REQUIRE(s.points.cols() == 16000);
  // Uniform on the simplex = Dirichlet(1,...,1) over k + 1 parts:
  // mean 1/(k+1), variance k / ((k+1)^2 (k+2)).
  const double mean = 1.0 / (k + 1);
  const double sd = std::sqrt(k / ((k + 1.0) * (k + 1.0) * (k + 2.0)));
  for (int c = 0; c < k; ++c) {
    const ChainDiagnostics d = diagnose_chains(coordinate(s, c));
    INFO("rounded " << rounded << ", k " << k << ", coordinate " << c << ": mean " << d.mean
                    << " sd " << d.sd << " ess " << d.ess << " rhat " << d.split_rhat);
    CHECK(d.split_rhat < 1.01);
    // 4.5 Monte Carlo standard errors (sd / sqrt(ESS)): a false alarm about 1 in 10^5.
    CHECK_THAT(d.mean, WithinAbs(mean, 4.5 * d.standard_error));
    // The sample sd of Beta(1, k) draws has relative standard error
    // sqrt((kurtosis - 1) / 4n) <= 0.85 / sqrt(n); allow 5 of them.
    CHECK_THAT(d.sd, WithinAbs(sd, 5.0 * 0.85 * sd / std::sqrt(d.ess)));
  }
  // Every point inside.
  for (Eigen::Index n = 0; n < s.points.cols(); ++n)
    REQUIRE(p.slack(s.points.col(n)).minCoeff() >= -1e-12);
}

TEST_CASE("hit-and-run with rounding samples a box of aspect ratio 100", "[analysis][nullspace]") {
  const std::vector<double> side{1.0, 10.0, 0.1};
  const Polytope p = box(side);
  const AnalyticCentre a = analytic_centre(p, VectorXd::Constant(3, 0.01));
  REQUIRE(a.interior);
  HitAndRunOptions o;
  o.samples_per_chain = 3000;
  const HitAndRunSamples s = hit_and_run(p, a.centre, rounding_transform(a.hessian), o);
  for (int c = 0; c < 3; ++c) {
    const ChainDiagnostics d = diagnose_chains(coordinate(s, c));
    INFO("coordinate " << c << ": mean " << d.mean << " sd " << d.sd << " ess " << d.ess);
    CHECK_THAT(d.mean, WithinAbs(side[c] / 2, 4.5 * d.standard_error));
    // Uniform on [0, a]: sd a / sqrt(12), relative SE of the sample sd
    // sqrt((1.8 - 1) / 4n) = 0.45 / sqrt(n); allow 5.
    const double sd = side[c] / std::sqrt(12.0);
    CHECK_THAT(d.sd, WithinAbs(sd, 5.0 * 0.45 * sd / std::sqrt(d.ess)));
    // Rounding makes the box a cube to the sampler: the thin side mixes as
    // well as the long one (without rounding its ESS would be ~100x smaller).
    CHECK(d.ess > 0.2 * static_cast<double>(s.points.cols()));
  }
}

TEST_CASE("hit-and-run is reproducible from its seed", "[analysis][nullspace]") {
  const Polytope p = simplex(3);
  const VectorXd start = VectorXd::Constant(3, 0.2);
  HitAndRunOptions o;
  o.samples_per_chain = 50;
  const MatrixXd I = MatrixXd::Identity(3, 3);
  const HitAndRunSamples a = hit_and_run(p, start, I, o);
  const HitAndRunSamples b = hit_and_run(p, start, I, o);
  CHECK(a.points == b.points);
  o.seed = 2;
  const HitAndRunSamples c = hit_and_run(p, start, I, o);
  CHECK(a.points != c.points);
}

TEST_CASE("hit-and-run refuses a start outside and bad options", "[analysis][nullspace]") {
  const Polytope p = simplex(2);
  const MatrixXd I = MatrixXd::Identity(2, 2);
  CHECK_THROWS_AS(hit_and_run(p, VectorXd::Constant(2, 0.6), I, {}), InputError);
  HitAndRunOptions o;
  o.thin_sweeps = 0;
  CHECK_THROWS_WITH(hit_and_run(p, VectorXd::Constant(2, 0.2), I, o),
                    Catch::Matchers::Contains("thin_sweeps") && Catch::Matchers::Contains("got 0"));
}

TEST_CASE("chain diagnostics: ESS of independent and AR(1) draws, R-hat of split chains",
          "[analysis][nullspace]") {
  Random rng(11);
  auto normal = [&] {
    // Box-Muller from two uniforms; fine for a test.
    const double u = 1.0 - rng.uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * rng.uniform());
  };
  const int n = 20000;
  std::vector<std::vector<double>> iid(4), ar(4), shifted(4);
  const double rho = 0.8;
  for (int c = 0; c < 4; ++c) {
    double x = normal() / std::sqrt(1 - rho * rho);
    for (int i = 0; i < n; ++i) {
      iid[c].push_back(normal());
      x = rho * x + normal();
      ar[c].push_back(x);
      shifted[c].push_back(normal() + (c == 0 ? 1.0 : 0.0));
    }
  }
  const ChainDiagnostics d_iid = diagnose_chains(iid);
  CHECK(d_iid.split_rhat < 1.005);
  // ESS of independent draws is the draw count; its estimate scatters by a few percent.
  CHECK_THAT(d_iid.ess / (4.0 * n), WithinAbs(1.0, 0.1));
  const ChainDiagnostics d_ar = diagnose_chains(ar);
  // AR(1): integrated autocorrelation time (1 + rho) / (1 - rho) = 9.
  CHECK_THAT(d_ar.ess / (4.0 * n / 9.0), WithinAbs(1.0, 0.15));
  // One chain displaced by one sd: R-hat well above 1.
  CHECK(diagnose_chains(shifted).split_rhat > 1.1);
  // A constant scalar: sd 0, R-hat 1.
  const ChainDiagnostics d_const = diagnose_chains({{2.0, 2.0, 2.0, 2.0}, {2.0, 2.0, 2.0, 2.0}});
  CHECK(d_const.sd == 0.0);
  CHECK(d_const.split_rhat == 1.0);
}
