// The analytic Jacobian of the overdamped right-hand side against central
// finite differences of DiskSystem::rhs, on random overlapping packings
// (frictionless, all sticking, sticking and sliding mixed; gamma = 0 and a
// Lees-Edwards strain), plus the CSR invariants KLU relies on.
//
// No kink to avoid: the mode (contact list, stick/slip) is frozen inside rhs,
// so f_n = K(1 - r/sigma) stays linear through r = sigma (it just turns
// negative) and a stencil straddling r = sigma sees a smooth function. The
// kink of RELAXATION-NOTES came from a force routine that re-derived contacts
// from the geometry; a dedicated test below puts a pair 1e-10 inside r = sigma
// and differences across it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "support.hpp"
#include "system_fixtures.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"
#include "jamode/system/disk_system.hpp"
#include "jamode/system/jacobian.hpp"

using namespace jamode;
using test::Friction;
using test::make_system;
using Catch::Matchers::WithinAbs;

namespace {

// h = 1e-6 in units of the small diameter (positions, angles and stretches
// all vary on scales >= 0.05 here). Dividing by the exactly representable
// difference (y+h) - (y-h) keeps the rounding of the step itself out.
// Error of a central difference of the rhs:
//   roundoff    eps * sum|terms| / h ~ 2.2e-16 * 10 / 1e-6 ~ 2e-9 (each rate
//               is a sum of O(10) contact terms of size <= K = 1);
//   truncation  h^2/6 |f'''| with f''' ~ f_n / r^3 for the closest pair:
//               ~ 1.3e-9 at r_min = 0.05 (the tests REQUIRE r_min > 0.05).
// The tolerance is 5 x the larger of the two; the observed maximum is 9e-10.
constexpr double fd_step = 1e-6;
constexpr double fd_tolerance = 1e-8;

using Dense = std::vector<std::vector<double>>;  // [row][col]

Dense finite_difference_jacobian(const DiskSystem& system, const std::vector<double>& y0,
                                 double t) {
  const std::size_t n = system.size();
  Dense J(n, std::vector<double>(n, 0.0));
  std::vector<double> yp = y0, ym = y0, fp(n), fm(n);
  for (std::size_t col = 0; col < n; ++col) {
    yp[col] = y0[col] + fd_step;
    ym[col] = y0[col] - fd_step;
    system.rhs(t, yp.data(), fp.data());
    system.rhs(t, ym.data(), fm.data());
    const double width = yp[col] - ym[col];
    for (std::size_t row = 0; row < n; ++row) J[row][col] = (fp[row] - fm[row]) / width;
    yp[col] = ym[col] = y0[col];
  }
  return J;
}

Dense to_dense(const SparsePattern& p, const std::vector<double>& values) {
  const std::size_t n = p.n_rows();
  Dense J(n, std::vector<double>(n, 0.0));
  for (std::size_t row = 0; row < n; ++row)
    for (auto k = p.row_ptr[row]; k < p.row_ptr[row + 1]; ++k) J[row][p.col_index[k]] = values[k];
  return J;
}

bool in_pattern(const SparsePattern& p, std::size_t row, std::int64_t col) {
  const auto* b = p.col_index.data() + p.row_ptr[row];
  const auto* e = p.col_index.data() + p.row_ptr[row + 1];
  return std::binary_search(b, e, col);
}

struct Comparison {
  double max_error = 0.0;           ///< max |J - J_FD| over all entries
  double max_outside = 0.0;         ///< max |J_FD| outside the pattern
  double max_entry = 0.0;           ///< max |J_FD|
  double max_error_xi_rows = 0.0;   ///< the part of max_error in the xi rows
};

Comparison compare_with_fd(const DiskSystem& system, double t) {
  std::vector<double> y(system.size());
  system.pack_state(y.data());
  const Jacobian jac(system);
  std::vector<double> values(jac.nnz());
  jac.evaluate(t, y.data(), values.data());
  const Dense analytic = to_dense(jac.pattern(), values);
  const Dense fd = finite_difference_jacobian(system, y, t);
  const std::size_t first_xi = system.n_disks() * system.dof_per_disk();
  Comparison out;
  for (std::size_t row = 0; row < system.size(); ++row)
    for (std::size_t col = 0; col < system.size(); ++col) {
      const double err = std::fabs(analytic[row][col] - fd[row][col]);
      out.max_error = std::max(out.max_error, err);
      if (row >= first_xi) out.max_error_xi_rows = std::max(out.max_error_xi_rows, err);
      out.max_entry = std::max(out.max_entry, std::fabs(fd[row][col]));
      if (!in_pattern(jac.pattern(), row, static_cast<std::int64_t>(col)))
        out.max_outside = std::max(out.max_outside, std::fabs(fd[row][col]));
    }
  return out;
}

/// Contacts whose minimum image crosses the top/bottom (Lees-Edwards) boundary.
std::size_t boundary_contacts(const DiskSystem& system) {
  const Packing& p = system.packing();
  std::size_t n = 0;
  for (const auto& c : p.contacts)
    n += std::fabs(p.positions[c.i].y - p.positions[c.j].y) > 0.5 * p.box.L;
  return n;
}

double max_rate(const DiskSystem& system) {
  std::vector<double> y(system.size()), ydot(system.size());
  system.pack_state(y.data());
  system.rhs(0.0, y.data(), ydot.data());
  double m = 0.0;
  for (const double v : ydot) m = std::max(m, std::fabs(v));
  return m;
}

double min_distance(const DiskSystem& system) {
  const Packing& p = system.packing();
  double r_min = 1e300;
  for (const auto& c : p.contacts)
    r_min = std::min(r_min, norm(p.box.separation(p.positions[c.i], p.positions[c.j])));
  return r_min;
}

}  // namespace

TEST_CASE("Jacobian pattern is sorted CSR with every diagonal", "[jacobian][system]") {
  const Friction friction = GENERATE(Friction::none, Friction::sticking, Friction::mixed);
  const int n_disks = GENERATE(16, 64);
  const DiskSystem system = make_system(n_disks, 0.4, friction, 7);
  const Jacobian jac(system);
  const SparsePattern& p = jac.pattern();
  const std::size_t n = system.size();
  REQUIRE(p.n_rows() == n);
  REQUIRE(p.row_ptr.front() == 0);
  REQUIRE(static_cast<std::size_t>(p.row_ptr.back()) == p.nnz());
  for (std::size_t row = 0; row < n; ++row) {
    REQUIRE(p.row_ptr[row + 1] > p.row_ptr[row]);
    bool has_diagonal = false;
    for (auto k = p.row_ptr[row]; k < p.row_ptr[row + 1]; ++k) {
      REQUIRE(p.col_index[k] >= 0);
      REQUIRE(p.col_index[k] < static_cast<std::int64_t>(n));
      if (k > p.row_ptr[row]) REQUIRE(p.col_index[k] > p.col_index[k - 1]);  // sorted, unique
      has_diagonal = has_diagonal || p.col_index[k] == static_cast<std::int64_t>(row);
    }
    REQUIRE(has_diagonal);
  }
  // Disk rows: x, y rows hold 2 (1 + z_i) position columns (+ z_i stretches);
  // the theta row one more. Summed: 4N + 8 Nc frictionless, 7N + 18 Nc frictional.
  const std::size_t nc = system.contacts().size();
  const std::size_t disk_rows = system.n_disks() * system.dof_per_disk();
  const auto disk_nnz = static_cast<std::size_t>(p.row_ptr[disk_rows]);
  if (friction == Friction::none)
    CHECK(disk_nnz == 4 * system.n_disks() + 8 * nc);
  else
    CHECK(disk_nnz == 7 * system.n_disks() + 18 * nc);
  if (friction == Friction::none) CHECK(p.nnz() == disk_nnz);
}

TEST_CASE("Jacobian equals central finite differences of rhs", "[jacobian][system]") {
  const Friction friction = GENERATE(Friction::none, Friction::sticking, Friction::mixed);
  const double gamma = GENERATE(0.0, 0.4);
  const int n_disks = GENERATE(16, 64);
  const std::uint64_t seed = 100 + static_cast<std::uint64_t>(n_disks);
  const DiskSystem system = make_system(n_disks, gamma, friction, seed);
  const auto& cs = system.contacts();
  const auto n_sliding = std::count_if(cs.begin(), cs.end(), [](const Contact& c) { return c.sliding; });
  INFO("friction " << static_cast<int>(friction) << ", gamma " << gamma << ", N " << n_disks
                   << ", contacts " << cs.size() << ", sliding " << n_sliding
                   << ", r_min " << min_distance(system) << ", across LE boundary "
                   << boundary_contacts(system) << ", max|ydot| " << max_rate(system));
  REQUIRE(cs.size() >= static_cast<std::size_t>(n_disks));
  REQUIRE(min_distance(system) > 0.05);  // the truncation estimate above assumes it
  if (gamma != 0.0) REQUIRE(boundary_contacts(system) > 0);  // Lees-Edwards images in play
  if (friction == Friction::mixed) {
    // Both modes must be exercised, and in the same system.
    REQUIRE(n_sliding >= 3);
    REQUIRE(n_sliding <= static_cast<std::ptrdiff_t>(cs.size()) - 3);
  } else {
    REQUIRE(n_sliding == 0);
  }
  const Comparison cmp = compare_with_fd(system, 0.0);
  INFO("max|J_FD| " << cmp.max_entry << ", max|J - J_FD| " << cmp.max_error << " (xi rows "
                    << cmp.max_error_xi_rows << "), max|J_FD| outside pattern " << cmp.max_outside);
  CHECK(cmp.max_entry > 0.1);
  CHECK_THAT(cmp.max_error, WithinAbs(0.0, fd_tolerance));
  // Outside the pattern the rhs does not depend on the column at all, so the
  // two evaluations are bit-identical and the difference is exactly 0.
  CHECK(cmp.max_outside == 0.0);
}

TEST_CASE("Jacobian is smooth through r = sigma within a mode", "[jacobian][system]") {
  // Two disks (sigma_ij = 1.2) 1e-10 inside contact: the stencil +-1e-6 in x
  // straddles r = sigma, where a geometry-derived contact list would kink.
  const bool sliding = GENERATE(false, true);
  Packing p;
  p.diameters = {1.0, 1.4};
  p.box = Box{6.0, 0.0};
  const Vec2 dir = (1.0 / std::sqrt(1.0 + 0.3 * 0.3)) * Vec2{1.0, 0.3};
  const double r = 1.2 * (1.0 - 1e-10);
  p.positions = {Vec2{3.0, 3.0} + r * dir, {3.0, 3.0}};
  p.angles = {0.2, -1.1};
  p.mu = 0.5;
  const double fn = 1.0 - r / 1.2;
  p.contacts = {Contact{0, 1, 0.5 * p.mu * fn * 3.0, false}};
  DiskSystem system(p, ModelParams{}, DiskSystemOptions{});
  REQUIRE(system.contacts().size() == 1);
  REQUIRE(!system.contacts()[0].sliding);
  // A lone relaxing pair would not slide; the Jacobian of the sliding
  // equations is defined in any state, so set the flag by hand (s = +1).
  system.mutable_packing().contacts[0].sliding = sliding;
  const Comparison cmp = compare_with_fd(system, 0.0);
  CHECK_THAT(cmp.max_error, WithinAbs(0.0, fd_tolerance));
}

TEST_CASE("Jacobian rows of a driven disk vanish", "[jacobian][system]") {
  DiskSystemOptions options;
  options.drives.push_back(Drive{3, [](double t) { return Vec2{0.1 * t, -0.2}; },
                                 [](double t) { return 0.05 + t; }});
  const DiskSystem system = make_system(16, 0.4, Friction::mixed, 31, options);
  const Comparison cmp = compare_with_fd(system, 0.7);
  CHECK_THAT(cmp.max_error, WithinAbs(0.0, fd_tolerance));
  CHECK(cmp.max_outside == 0.0);
  const Jacobian jac(system);
  std::vector<double> y(system.size()), values(jac.nnz());
  system.pack_state(y.data());
  jac.evaluate(0.7, y.data(), values.data());
  const auto& p = jac.pattern();
  for (std::size_t row = 3 * 3; row < 3 * 3 + 3; ++row)
    for (auto k = p.row_ptr[row]; k < p.row_ptr[row + 1]; ++k) REQUIRE(values[k] == 0.0);
}

TEST_CASE("Jacobian write_csr copies the pattern and the values", "[jacobian][system]") {
  const DiskSystem system = make_system(16, 0.0, Friction::mixed, 5);
  const Jacobian jac(system);
  std::vector<double> y(system.size());
  system.pack_state(y.data());
  std::vector<std::int64_t> ptr(jac.size() + 1, -1), idx(jac.nnz(), -1);
  std::vector<double> values(jac.nnz()), direct(jac.nnz());
  jac.write_csr(ptr.data(), idx.data(), values.data(), 0.0, y.data());
  jac.evaluate(0.0, y.data(), direct.data());
  CHECK(ptr == jac.pattern().row_ptr);
  CHECK(idx == jac.pattern().col_index);
  CHECK(values == direct);  // evaluate is pure: bit-identical
  CHECK(Jacobian(system).pattern() == jac.pattern());
}

TEST_CASE("Jacobian rejects the inertial model", "[jacobian][system]") {
  DiskSystemOptions options;
  options.dynamics = Dynamics::inertial;
  const DiskSystem system = make_system(16, 0.0, Friction::sticking, 5, options);
  REQUIRE_THROWS_AS(Jacobian(system), ConfigError);
}

// Timing of evaluate() against one rhs() call (hidden: run with
// `jamode_tests "[jacobian_timing]"`).
TEST_CASE("Jacobian evaluation cost", "[.][slow][jacobian_timing]") {
  for (const int n_disks : {128, 512}) {
    GenerateOptions o;
    o.n_disks = n_disks;
    o.phi = 0.86;
    o.seed = 3;
    o.mu = 0.1;
    o.placement = Placement::random;
    for (const double mu : {0.0, 0.1}) {
      o.mu = mu;
      const DiskSystem system(generate_packing(o), ModelParams{}, DiskSystemOptions{});
      std::vector<double> y(system.size()), ydot(system.size());
      system.pack_state(y.data());
      const auto build0 = std::chrono::steady_clock::now();
      const Jacobian jac(system);
      const double build =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - build0).count();
      std::vector<double> values(jac.nnz());
      auto time = [&](auto&& f) {
        int reps = 1;
        for (;;) {
          const auto t0 = std::chrono::steady_clock::now();
          for (int k = 0; k < reps; ++k) f();
          const double dt =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (dt > 0.2) return dt / reps;
          reps *= 2;
        }
      };
      const double t_rhs = time([&] { system.rhs(0.0, y.data(), ydot.data()); });
      const double t_jac = time([&] { jac.evaluate(0.0, y.data(), values.data()); });
      std::size_t sliding = 0;
      for (const auto& c : system.contacts()) sliding += c.sliding;
      std::printf(
          "N %4d mu %.1f: n %6zu contacts %5zu (sliding %zu) nnz %7zu (%.1f/row)  "
          "rhs %.2f us  evaluate %.2f us (%.1f rhs)  construct %.2f us\n",
          n_disks, mu, jac.size(), system.contacts().size(), sliding, jac.nnz(),
          static_cast<double>(jac.nnz()) / static_cast<double>(jac.size()), 1e6 * t_rhs,
          1e6 * t_jac, t_jac / t_rhs, 1e6 * build);
    }
  }
}

TEST_CASE("Spectral radius estimate of a frictionless pair is 2K/(sigma b)", "[jacobian][system]") {
  // Two unit disks at r = 0.9 along x: the relative coordinate relaxes at
  // rate 2K/(sigma b) = 2, the transverse one grows at 2 f_n/(r b) = 0.22 and
  // the centre of mass does not move; rho = 2.
  Packing p;
  p.diameters = {1.0, 1.0};
  p.box = Box{6.0, 0.0};
  p.positions = {Vec2{3.45, 3.0}, Vec2{2.55, 3.0}};
  p.angles = {0.0, 0.0};
  p.mu = 0.0;
  p.contacts = {Contact{0, 1, 0.0, false}};
  const DiskSystem system(p, ModelParams{}, DiskSystemOptions{});
  REQUIRE(system.size() == 4);
  CHECK_THAT(estimate_spectral_radius(system, 0.0), WithinAbs(2.0, 1e-9));
}

TEST_CASE("Spectral radius estimate bounds the growth of J on a random frictional packing",
          "[jacobian][system]") {
  // Power iteration from below: rho_est <= ||J||_inf (Gershgorin), and it is
  // not far below it on a packing whose contacts all have similar stiffness.
  const DiskSystem system(test::random_packing(32, 0.86, 3, 0.1), ModelParams{},
                          DiskSystemOptions{});
  const Jacobian jacobian(system);
  std::vector<double> y(jacobian.size()), values(jacobian.nnz());
  system.pack_state(y.data());
  jacobian.evaluate(0.0, y.data(), values.data());
  double gershgorin = 0.0;
  const SparsePattern& pattern = jacobian.pattern();
  for (std::size_t r = 0; r < pattern.n_rows(); ++r) {
    double sum = 0.0;
    for (auto q = pattern.row_ptr[r]; q < pattern.row_ptr[r + 1]; ++q)
      sum += std::fabs(values[static_cast<std::size_t>(q)]);
    gershgorin = std::max(gershgorin, sum);
  }
  const double rho = estimate_spectral_radius(system, 0.0);
  INFO("rho " << rho << ", Gershgorin bound " << gershgorin);
  CHECK(rho <= gershgorin);
  CHECK(rho > 0.1 * gershgorin);
  CHECK(estimate_spectral_radius(system, 0.0) == rho);  // deterministic
}
