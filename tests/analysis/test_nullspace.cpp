// The null-space force ensemble: the balance matrix against hand-derived
// ranks (square lattices), its signs against evaluate_forces, its stress rows
// against measure(), the whole pipeline against the exact uniform
// distribution on a simplex (the frictionless square lattice), and real
// jammed packings (tests/analysis/jammed_fixtures.hpp): isostatic at mu = 0,
// every frictional sample balanced and inside the cones.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>

#include "analysis/jammed_fixtures.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/analysis/nullspace.hpp"
#include "jamode/core/error.hpp"
#include "jamode/system/force_field.hpp"
#include "support.hpp"

using namespace jamode;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// n x n square lattice of unit disks at spacing 0.99 in a periodic box of
/// side 0.99 n: every disk touches its four neighbours with f_n = 0.01.
Packing square_lattice(int n, double mu) {
  Packing p;
  const double a = 0.99;
  p.box = Box{a * n, 0.0};
  p.mu = mu;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      p.positions.push_back({(x + 0.5) * a, (y + 0.5) * a});
      p.diameters.push_back(1.0);
      p.angles.push_back(0.0);
    }
  sync_contacts(p);
  return p;
}

/// Net force and torque on every disk from forces F on the network, summed
/// directly from the contact law's geometry (not through A).
struct Net {
  std::vector<Vec2> force;
  std::vector<double> torque;
};
Net net_forces(const Packing& p, const BalanceSystem& s, const Eigen::VectorXd& F) {
  Net net{std::vector<Vec2>(p.size()), std::vector<double>(p.size(), 0.0)};
  const int per = s.unknowns_per_contact();
  for (std::size_t q = 0; q < s.contacts.size(); ++q) {
    const Contact& c = p.contacts[s.contacts[q]];
    const PairGeometry& g = s.geometry[q];
    const double fn = F[q * per];
    const double ft = per == 2 ? F[q * per + 1] : 0.0;
    // contact_law.hpp: force on i fn n + ft t; both disks get (r/2) Kt xi, ft = -Kt xi.
    net.force[c.i] += fn * g.n + ft * g.t;
    net.force[c.j] -= fn * g.n + ft * g.t;
    net.torque[c.i] += -0.5 * g.r * ft;
    net.torque[c.j] += -0.5 * g.r * ft;
  }
  return net;
}

double mean_fn(const BalanceSystem& s, const Eigen::VectorXd& F) {
  double sum = 0.0;
  for (std::size_t q = 0; q < s.contacts.size(); ++q) sum += F[q * s.unknowns_per_contact()];
  return sum / static_cast<double>(s.contacts.size());
}

}  // namespace

TEST_CASE("null space of square lattices: hand-derived ranks", "[analysis][nullspace]") {
  // Frictionless: F_x balance ties the bonds of each row together, F_y those
  // of each column, so null(A) is spanned by the 2n chain forces.
  {
    const Packing p = square_lattice(3, 0.0);
    const NullspaceResult r = nullspace_ensemble(p, {});
    CHECK(r.n_nonrattlers == 9);
    CHECK(r.n_contacts == 18);
    CHECK(r.rows == 18);  // 2 N' (no torque rows without friction)
    CHECK(r.unknowns == 18);
    CHECK(r.rank == 12);
    CHECK(r.nullity == 6);
    CHECK(r.affine_dimension == 5);
    CHECK(r.dimension == 5);
  }
  // Frictional: per Fourier mode (X, Y) of the periodic lattice the 3 x 4
  // system in (H_n, H_t, V_n, V_t) has rank 3, except rank 1 at k = 0 and,
  // for even n, rank 2 at X = Y = -1. So nullity = n^2 + 2 (odd n) or
  // n^2 + 3 (even n), rank = 3n^2 - 2 resp. 3n^2 - 3.
  for (int n : {3, 4}) {
    const Packing p = square_lattice(n, 0.5);
    const NullspaceResult r = nullspace_ensemble(p, {});
    INFO("n = " << n);
    CHECK(r.rows == 3 * n * n);
    CHECK(r.unknowns == 4 * n * n);
    CHECK(r.rank == 3 * n * n - (n % 2 ? 2 : 3));
    CHECK(r.nullity == n * n + (n % 2 ? 2 : 3));
    // The rank decision is clear-cut: zero singular values are at rounding level.
    CHECK(r.largest_dropped < 1e-12 * r.sigma_max);
    CHECK(r.smallest_kept > 1e-3 * r.sigma_max);
  }
}

TEST_CASE("null-space sampling of the frictionless square lattice is exactly uniform",
          "[analysis][nullspace]") {
  // The polytope is { chain forces f_1..f_2n >= 0, sum = 2n f0 } (pressure
  // fixed): a simplex, uniform on which each chain force has mean f0 and
  // variance f0^2 (K - 1)/(K + 1), K = 2n (Dirichlet(1, ..., 1) times K f0).
  const int n = 3;
  const Packing p = square_lattice(n, 0.0);
  NullspaceOptions o;
  o.samples = 12000;
  o.keep_force_samples = true;
  const NullspaceResult r = nullspace_ensemble(p, o);
  REQUIRE(r.status == "sampled");
  const double f0 = 1.0 - 0.99;  // K (1 - r/sigma) with r = 0.99, sigma = 1
  const double K = 2.0 * n;
  // Bond 0's force along the chains, chain by chain for the diagnostics.
  std::vector<std::vector<double>> chains(o.chains);
  const Eigen::Index per_chain = r.force_samples.cols() / o.chains;
  for (Eigen::Index k = 0; k < r.force_samples.cols(); ++k)
    chains[k / per_chain].push_back(r.force_samples(0, k));
  const ChainDiagnostics d = diagnose_chains(chains);
  INFO("mean " << d.mean << " sd " << d.sd << " ess " << d.ess << " rhat " << d.split_rhat);
  CHECK(d.split_rhat < 1.01);
  CHECK_THAT(d.mean, WithinAbs(f0, 4.5 * d.standard_error));
  // Beta(1, K-1) kurtosis keeps the sample sd's relative SE below 0.85/sqrt(n); 5 of them.
  const double sd = f0 * std::sqrt((K - 1) / (K + 1));
  CHECK_THAT(d.sd, WithinAbs(sd, 5.0 * 0.85 * sd / std::sqrt(d.ess)));
  // Axis-aligned chains carry no shear stress at all.
  CHECK_THAT(r.sd, WithinAbs(0.0, 1e-12));
}

TEST_CASE("balance matrix signs: A F_DEM is the net force and torque of evaluate_forces",
          "[analysis][nullspace]") {
  const Packing p = test::random_packing(32, 0.95, 5, 0.5);
  const BalanceSystem s = balance_system(p);
  const ForceEvaluation e = evaluate_forces(p, {});
  REQUIRE(s.frictional);
  REQUIRE(s.rows() == 3 * static_cast<int>(s.disks.size()));
  const Eigen::VectorXd AF = s.A * s.f_dem;
  // Disks whose every contact is in the network get exactly their DEM net
  // force and torque (others also feel contacts to rattlers).
  std::vector<int> outside(p.size(), 0);
  std::vector<bool> in_network(p.contacts.size(), false);
  for (int c : s.contacts) in_network[c] = true;
  for (std::size_t c = 0; c < p.contacts.size(); ++c)
    if (!in_network[c]) {
      ++outside[p.contacts[c].i];
      ++outside[p.contacts[c].j];
    }
  int checked = 0;
  const double scale = mean_fn(s, s.f_dem);
  for (std::size_t b = 0; b < s.disks.size(); ++b) {
    const int i = s.disks[b];
    if (outside[i]) continue;
    ++checked;
    // Sums of a few O(f) terms: 1e-13 of the mean force is far above rounding.
    CHECK_THAT(AF[3 * b], WithinAbs(e.forces[i].x, 1e-13 * scale));
    CHECK_THAT(AF[3 * b + 1], WithinAbs(e.forces[i].y, 1e-13 * scale));
    CHECK_THAT(AF[3 * b + 2], WithinAbs(e.torques[i], 1e-13 * scale));
  }
  CHECK(checked > 20);
}

TEST_CASE("stress rows reproduce measure()'s pressure and anisotropy", "[analysis][nullspace]") {
  const Packing p = test::random_packing(32, 0.95, 6, 0.3, 0.2);
  const BalanceSystem s = balance_system(p);
  // measure() sums every contact of the list; keep only the network's, so
  // that both sum the same forces (through pair_force there, A's rows here).
  Packing network = p;
  network.contacts.clear();
  for (int c : s.contacts) network.contacts.push_back(p.contacts[c]);
  REQUIRE(network.contacts.size() > 40);
  const Measurements m = measure(network);
  const double P = s.pressure_row.dot(s.f_dem);
  CHECK_THAT(P, WithinRel(m.pressure, 1e-12));
  CHECK_THAT(-s.sigma_xy_row.dot(s.f_dem) / P, WithinRel(m.sigma_hat_xy, 1e-10));
  const StressTensor st = network_stress(p, s, s.f_dem);
  CHECK_THAT(st.xy, WithinRel(m.stress.xy, 1e-12));
  CHECK_THAT(st.yy, WithinRel(m.stress.yy, 1e-12));
}

TEST_CASE("a jammed frictionless packing is isostatic: its force polytope is one point",
          "[analysis][nullspace]") {
  const Packing p = test::jammed_frictionless_n16();
  const Measurements m = measure(p);
  const NullspaceResult r = nullspace_ensemble(p, {});
  CHECK(r.n_nonrattlers == m.n_nonrattlers);
  CHECK(r.n_contacts == m.n_contacts);
  // Periodic, fixed box: N_c = 2 (N' - 1) + 1, rank 2N' - 2 (global
  // translations), so null(A) is the force scale alone.
  CHECK(r.n_contacts == 2 * r.n_nonrattlers - 1);
  CHECK(r.rank == 2 * r.n_nonrattlers - 2);
  CHECK(r.nullity == 1);
  CHECK(r.dimension == 0);
  CHECK(r.status == "point");
  CHECK(r.sd == 0.0);
  // The one solution is F_DEM up to its balance residual (strict rule: 1e-6).
  CHECK(r.dem_residual < 1e-6);
  CHECK_THAT(r.mean, WithinAbs(r.dem_sigma_hat_xy, 1e-5));
  CHECK(r.max_sample_excess == 0.0);
}

TEST_CASE("a jammed frictional packing: F_DEM balances, every sample is admissible",
          "[analysis][nullspace]") {
  const Packing p = test::jammed_frictional_n16();
  const Measurements m = measure(p);
  NullspaceOptions o;
  o.samples = 2000;
  o.keep_force_samples = true;
  const NullspaceResult r = nullspace_ensemble(p, o);
  const BalanceSystem s = balance_system(p);

  CHECK(r.n_nonrattlers == m.n_nonrattlers);
  CHECK(r.n_contacts == m.n_contacts);
  CHECK(r.rows == 3 * r.n_nonrattlers);
  CHECK(r.unknowns == 2 * r.n_contacts);
  // A generic frictional network: only the two global translations are
  // dependent rows.
  CHECK(r.rank == 3 * r.n_nonrattlers - 2);
  CHECK(r.nullity == r.unknowns - r.rank);
  // Disk 2's balance (3 equations, 4 unknowns) leaves its two contacts one
  // free parameter, the force along the chord between the contact points;
  // that chord lies outside the friction cones, so every solution has zero
  // force there: the 4 cone faces are implicit equalities and the polytope
  // is one dimension lower than the equalities allow.
  CHECK(r.implicit_equalities == 4);
  CHECK(r.dimension == r.affine_dimension - 1);

  // The packing's own forces balance to the packing's residual: |A F|
  // <= sqrt(3N') max_i |F_i, tau_i| and |F| >= sqrt(N_c) <f_n>.
  const double bound = std::sqrt(3.0 * r.n_nonrattlers / r.n_contacts) *
                       std::max(m.rel_force_residual, m.rel_torque_residual);
  CHECK(r.dem_residual <= 1.01 * bound);
  CHECK(r.dem_residual > 0.0);
  CHECK(r.n_sliding == m.n_sliding);

  REQUIRE(r.status == "sampled");
  REQUIRE(r.force_samples.cols() == r.n_samples);
  const double P = s.pressure_row.dot(s.f_dem);
  for (Eigen::Index k = 0; k < r.force_samples.cols(); ++k) {
    const Eigen::VectorXd F = r.force_samples.col(k);
    const double f_mean = mean_fn(s, F);
    const Net net = net_forces(p, s, F);
    double worst_balance = 0.0, worst_cone = 0.0;
    for (int i : s.disks)
      worst_balance = std::max({worst_balance, norm(net.force[i]), std::fabs(net.torque[i])});
    for (std::size_t q = 0; q < s.contacts.size(); ++q)
      worst_cone = std::max({worst_cone, -F[2 * q], std::fabs(F[2 * q + 1]) - p.mu * F[2 * q]});
    INFO("sample " << k);
    // Rounding of O(1) combinations in units of <f_n>: 1e-12 leaves 1e3 eps of room.
    REQUIRE(worst_balance < 1e-12 * f_mean);
    REQUIRE(worst_cone < 1e-12 * f_mean);
    REQUIRE_THAT(s.pressure_row.dot(F), WithinRel(P, 1e-12));
  }
  CHECK(r.max_sample_residual < 1e-13);
  CHECK(r.max_sample_excess < 1e-12);
  CHECK(r.split_rhat < 1.01);
  CHECK(r.sd > 0.0);
  CHECK(r.dem_percentile > 0.0);
  CHECK(r.dem_percentile < 100.0);
  CHECK(r.min <= r.dem_sigma_hat_xy + 1e-3);
  CHECK(r.max >= r.dem_sigma_hat_xy - 1e-3);
  long long total = 0;
  for (long long c : r.histogram.counts) total += c;
  CHECK(total == r.n_samples);
}

TEST_CASE("contacts pinned to zero force by balance alone leave the polytope sampleable",
          "[analysis][nullspace]") {
  const Packing p = test::jammed_frictional_n32();
  NullspaceOptions o;
  o.samples = 1000;
  o.keep_force_samples = true;
  const NullspaceResult r = nullspace_ensemble(p, o);
  const BalanceSystem s = balance_system(p);
  REQUIRE(r.status == "sampled");
  // Both cone faces of the four pinned contacts hold with equality; the
  // equalities already enforce them, so no dimension is lost.
  CHECK(r.implicit_equalities == 8);
  CHECK(r.dimension == r.affine_dimension);
  const double f_mean = mean_fn(s, s.f_dem);
  int pinned = 0;
  for (std::size_t q = 0; q < s.contacts.size(); ++q) {
    if (s.f_dem[2 * q] > 1e-5 * f_mean) continue;
    ++pinned;
    // Zero in every sample, to rounding (1e-12 of <f_n>).
    CHECK(r.force_samples.row(2 * q).cwiseAbs().maxCoeff() < 1e-12 * f_mean);
    CHECK(r.force_samples.row(2 * q + 1).cwiseAbs().maxCoeff() < 1e-12 * f_mean);
  }
  CHECK(pinned == 4);
  CHECK(r.max_sample_excess < 1e-12);
  CHECK(r.max_sample_residual < 1e-13);
}

TEST_CASE("the null-space ensemble is reproducible from its seed", "[analysis][nullspace]") {
  const Packing p = test::jammed_frictional_n16();
  NullspaceOptions o;
  o.samples = 400;
  const NullspaceResult a = nullspace_ensemble(p, o);
  const NullspaceResult b = nullspace_ensemble(p, o);
  CHECK(a.chains == b.chains);
  o.seed = 99;
  const NullspaceResult c = nullspace_ensemble(p, o);
  CHECK(a.chains != c.chains);
}

TEST_CASE("null-space options are validated by name", "[analysis][nullspace]") {
  NullspaceOptions o;
  o.samples = 0;
  CHECK_THROWS_WITH(o.validate(), Catch::Matchers::Contains("nullspace.samples") &&
                                      Catch::Matchers::Contains("got 0"));
  o = {};
  o.histogram_bins = -3;
  CHECK_THROWS_AS(nullspace_ensemble(square_lattice(3, 0.0), o), ConfigError);
}
