// The condensed Newton solve (condensed_newton.hpp) against a dense LU solve
// of the full M = I - gamma J, with J from the Jacobian class (itself checked
// against finite differences in test_jacobian.cpp), on random overlapping
// packings: frictionless, all sticking, sticking and sliding mixed, with and
// without a Lees-Edwards strain and a driven disk, at Newton factors gamma
// from 1e-2 to 1e2 (BDF and DIRK steps span that range near jamming).
#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support.hpp"
#include "system_fixtures.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"
#include "jamode/system/condensed_newton.hpp"
#include "jamode/system/disk_system.hpp"
#include "jamode/system/jacobian.hpp"

using namespace jamode;
using test::Friction;
using test::make_system;

namespace {

Eigen::MatrixXd to_dense(const SparsePattern& p, const std::vector<double>& values) {
  const auto n = static_cast<Eigen::Index>(p.n_rows());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
  for (std::size_t row = 0; row < p.n_rows(); ++row)
    for (auto k = p.row_ptr[row]; k < p.row_ptr[row + 1]; ++k)
      m(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(p.col_index[k])) = values[k];
  return m;
}

struct Outcome {
  double solution_error;  ///< max |x - x_dense| / max |x_dense|
  double residual;        ///< max |M x - b| / (max|M| max|x| + max|b|)
};

Outcome solve_both(const DiskSystem& system, double t, double gamma, std::uint64_t seed) {
  std::vector<double> y(system.size());
  system.pack_state(y.data());
  const Jacobian jac(system);
  std::vector<double> values(jac.nnz());
  jac.evaluate(t, y.data(), values.data());
  const auto n = static_cast<Eigen::Index>(system.size());
  const Eigen::MatrixXd M =
      Eigen::MatrixXd::Identity(n, n) - gamma * to_dense(jac.pattern(), values);
  Random random(seed);
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 0; k < n; ++k) b(k) = random.uniform(-1.0, 1.0);
  const Eigen::VectorXd x_dense = M.partialPivLu().solve(b);

  CondensedNewton condensed(system);
  REQUIRE(condensed.size() == system.size());
  condensed.evaluate(t, y.data());
  std::vector<double> r_values(condensed.pattern().nnz());
  condensed.form(gamma, r_values.data());
  const Eigen::MatrixXd R = to_dense(condensed.pattern(), r_values);
  std::vector<double> bq(condensed.disk_unknowns()), x(system.size());
  condensed.condense(gamma, b.data(), bq.data());
  const Eigen::VectorXd xq =
      R.partialPivLu().solve(Eigen::Map<const Eigen::VectorXd>(bq.data(), R.rows()));
  condensed.expand(gamma, b.data(), xq.data(), x.data());
  const Eigen::Map<const Eigen::VectorXd> xv(x.data(), n);
  Outcome out;
  out.solution_error = (xv - x_dense).lpNorm<Eigen::Infinity>() / x_dense.lpNorm<Eigen::Infinity>();
  out.residual = (M * xv - b).lpNorm<Eigen::Infinity>() /
                 (M.lpNorm<Eigen::Infinity>() * xv.lpNorm<Eigen::Infinity>() +
                  b.lpNorm<Eigen::Infinity>());
  return out;
}

}  // namespace

TEST_CASE("Condensed Newton solve equals the dense solve of I - gamma J", "[jacobian][system]") {
  const Friction friction = GENERATE(Friction::none, Friction::sticking, Friction::mixed);
  const double strain = GENERATE(0.0, 0.4);
  const int n_disks = GENERATE(16, 64);
  const double gamma = GENERATE(1e-2, 1.0, 1e2);
  const DiskSystem system =
      make_system(n_disks, strain, friction, 100 + static_cast<std::uint64_t>(n_disks));
  const auto& cs = system.contacts();
  const auto n_sliding =
      std::count_if(cs.begin(), cs.end(), [](const Contact& c) { return c.sliding; });
  if (friction == Friction::mixed) REQUIRE(n_sliding >= 3);
  if (friction != Friction::mixed) REQUIRE(n_sliding == 0);
  const Outcome o = solve_both(system, 0.0, gamma, 7);
  INFO("friction " << static_cast<int>(friction) << ", strain " << strain << ", N " << n_disks
                   << ", gamma " << gamma << ", contacts " << cs.size() << ", sliding "
                   << n_sliding << ": error " << o.solution_error << ", residual "
                   << o.residual);
  // Both solves are backward stable; at gamma = 100 the condition number of M
  // reaches ~1e4, so 1e-9 leaves two orders of margin over eps * cond.
  CHECK(o.solution_error < 1e-9);
  CHECK(o.residual < 1e-13);
}

TEST_CASE("Condensed Newton solve with a driven disk", "[jacobian][system]") {
  DiskSystemOptions options;
  options.drives.push_back(Drive{3, [](double t) { return Vec2{0.1 * t, -0.2}; },
                                 [](double t) { return 0.05 + t; }});
  const DiskSystem system = make_system(16, 0.4, Friction::mixed, 31, options);
  for (const double gamma : {0.1, 10.0}) {
    const Outcome o = solve_both(system, 0.7, gamma, 11);
    INFO("gamma " << gamma << ": error " << o.solution_error << ", residual " << o.residual);
    CHECK(o.solution_error < 1e-9);
    CHECK(o.residual < 1e-13);
  }
}

TEST_CASE("Condensed Newton pattern: 3x3 blocks on the contact graph, every diagonal",
          "[jacobian][system]") {
  const DiskSystem system = make_system(64, 0.0, Friction::mixed, 164);
  const CondensedNewton condensed(system);
  const SparsePattern& p = condensed.pattern();
  REQUIRE(p.n_rows() == 3 * system.n_disks());
  // Partners of each disk (a pair may touch once only).
  const std::size_t blocks = system.n_disks() + 2 * system.contacts().size();
  CHECK(p.nnz() == 9 * blocks);
  for (std::size_t row = 0; row < p.n_rows(); ++row) {
    const auto* b = p.col_index.data() + p.row_ptr[row];
    const auto* e = p.col_index.data() + p.row_ptr[row + 1];
    REQUIRE(std::is_sorted(b, e));
    REQUIRE(std::adjacent_find(b, e) == e);
    REQUIRE(std::binary_search(b, e, static_cast<std::int64_t>(row)));
  }
}

TEST_CASE("Condensed Newton rejects the inertial model", "[jacobian][system]") {
  DiskSystemOptions options;
  options.dynamics = Dynamics::inertial;
  const DiskSystem system = make_system(16, 0.0, Friction::mixed, 5, options);
  CHECK_THROWS_AS(CondensedNewton(system), ConfigError);
}
