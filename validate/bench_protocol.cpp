// Protocol benchmark (issue: jamming protocols): time per compression-jammed
// packing with the faithful default (erk-bdf, strict rule), with FIRE (the
// labelled fast mode, strict rule), with the default on the full Newton
// matrix (erk-bdf-full, the path before the condensed one) and with the velocity-Verlet reference at
// the paper's settings (m = b_n = 1, dt = 0.05, K_max < 1e-20), side by side
// on the same seeds in one run.
//
// For each N and seed: wall time, force evaluations (RHS), minimizations,
// bisection halvings, phi_J and |phi_J - phi_J(default)| (fidelity: how far
// each method's packing is from the one the overdamped dynamics reaches).
// The summary gives the means per N and method, each method's cost relative
// to the default measured in this run, and an estimate of the full sweep of
// the issue (10 friction values x 50 packings x 2 protocols at N = 128 on
// 2 cores) from the measured N = 128 CJ cost, with a shear-jamming packing
// counted as two CJ packings (its compression to phi_t plus its shear).
//
// Equal fidelity: Verlet at the paper's settings lands on other packings
// (|Delta phi_J| ~ 1e-3 to 1e-2), so its cost ratio is not one at equal
// fidelity. --methods adds the runs that measure that: erk-bdf-tight (the
// default at atol 1e-13: how far the default's own phi_J moves when its
// tolerance is tightened tenfold, the default's fidelity) and verlet-m<MASS>
// (the inertial model at disk mass MASS under the strict rule, with
// dt = min(0.05, 1.25 MASS), so that the damping factor dt b_n / 2m is 0.625
// and the velocity does not flip sign each step). As MASS -> 0 the inertial
// model tends to the overdamped one (SPEC 4), so these runs show how small a
// mass, at what cost, Verlet needs to reach the default's packings.
// verlet-m<MASS>-kahan is the same with compensated drift
// (VerletOptions::compensated): plain drift loses the sub-ulp moves of the
// last relaxations near jamming and cannot meet the strict rule there.
// euler-dt<DT>[-kahan] is the classic overdamped DEM, forward Euler at step
// DT under the strict rule, with plain or compensated drift.
//
// Usage: bench_protocol [--sizes 16,32,64,128] [--seeds K] [--first-seed S] [--mu MU]
//                       [--verlet-max-n N] [--skip-full] [--methods LIST] [--csv FILE]
// --skip-full leaves out erk-bdf-full (at N = 128 it is 3x the default's time).
// --methods: a comma list of erk-bdf-full, erk-bdf-tight, fire, verlet-paper,
// verlet-m<MASS>[-kahan] (e.g. verlet-m0.001) and euler-dt<DT>[-kahan], replacing
// the default list erk-bdf-full,fire,verlet-paper; erk-bdf, the reference,
// always runs first.
// Every verlet and euler method is left out above --verlet-max-n.
// Figures, not a test.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/protocols/compression.hpp"

using namespace jamode;

namespace {

struct Method {
  std::string name;
  BackendOptions backend;
  StopRule rule;
  ModelParams model;  // m = b_n = 1 unless a verlet-m<MASS> method
};

/// Verlet and Euler are left out above --verlet-max-n.
bool is_fixed_step(const Method& m) {
  return m.backend.name == "verlet" || m.backend.name == "euler";
}

/// The method a --methods name stands for; false if the name is unknown.
bool method_named(const std::string& name, Method& m) {
  m = Method{name, BackendOptions{}, StopRule::strict, ModelParams{}};
  if (name == "erk-bdf-full") {
    // The default with the full Newton matrix I - gamma J in its BDF phases
    // instead of the condensed one (docs/ENGINE.md).
    m.backend.set_newton_matrix("full");
  } else if (name == "erk-bdf-tight") {
    m.backend.set_tolerances(0.1 * m.backend.atol(), 0.0);
  } else if (name == "fire") {
    m.backend.name = "fire";
  } else if (name == "verlet-paper") {
    m.backend.name = "verlet";
    m.backend.verlet.dt = 0.05;
    m.rule = StopRule::paper;
  } else if (name.rfind("verlet-m", 0) == 0 || name.rfind("euler-dt", 0) == 0) {
    const bool verlet = name[0] == 'v';
    static const std::string kahan = "-kahan";
    std::string text = name.substr(8);
    if (text.size() > kahan.size() &&
        text.compare(text.size() - kahan.size(), kahan.size(), kahan) == 0) {
      m.backend.set_compensated_drift(true);
      text.resize(text.size() - kahan.size());
    }
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);  // the mass, or Euler's dt
    if (end == text.c_str() || *end != '\0' || !(value > 0 && value <= 1)) return false;
    if (verlet) {
      m.backend.name = "verlet";
      m.backend.verlet.dt = std::min(0.05, 1.25 * value);
      m.model.mass = value;
    } else {
      m.backend.name = "euler";
      m.backend.euler.dt = value;
    }
  } else {
    return false;
  }
  return true;
}

struct Row {
  int n;
  std::uint64_t seed;
  std::string method;
  ProtocolResult r;
  double z;
};

std::vector<std::string> parse_list(const char* s) {
  std::vector<std::string> v;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(item);
  return v;
}

std::vector<int> parse_sizes(const char* s) {
  std::vector<int> v;
  for (const std::string& item : parse_list(s)) v.push_back(std::atoi(item.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {16, 32, 64, 128};
  int seeds = 2;
  int first_seed = 1;
  double mu = 0.1;
  int verlet_max_n = 32;
  const char* csv_path = nullptr;
  bool skip_full = false;
  std::vector<std::string> names = {"erk-bdf-full", "fire", "verlet-paper"};
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--sizes") && k + 1 < argc) sizes = parse_sizes(argv[++k]);
    else if (!std::strcmp(argv[k], "--seeds") && k + 1 < argc) seeds = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--first-seed") && k + 1 < argc)
      first_seed = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--mu") && k + 1 < argc) mu = std::atof(argv[++k]);
    else if (!std::strcmp(argv[k], "--verlet-max-n") && k + 1 < argc)
      verlet_max_n = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--csv") && k + 1 < argc) csv_path = argv[++k];
    else if (!std::strcmp(argv[k], "--skip-full")) skip_full = true;
    else if (!std::strcmp(argv[k], "--methods") && k + 1 < argc) names = parse_list(argv[++k]);
    else {
      std::fprintf(stderr,
                   "usage: bench_protocol [--sizes 16,32,64,128] [--seeds K] [--first-seed S] "
                   "[--mu MU] [--verlet-max-n N] [--skip-full] [--methods LIST] [--csv FILE]\n");
      return 2;
    }
  }
  if (sizes.empty() || seeds < 1 || first_seed < 1) {
    std::fprintf(stderr,
                 "bench_protocol: need at least one size, one seed and a first seed >= 1\n");
    return 2;
  }

  std::vector<Method> methods = {
      Method{"erk-bdf", BackendOptions{}, StopRule::strict, ModelParams{}}};
  for (const std::string& name : names) {
    if (name == "erk-bdf" || (skip_full && name == "erk-bdf-full")) continue;
    Method m;
    if (!method_named(name, m)) {
      std::fprintf(stderr,
                   "bench_protocol: --methods: unknown method '%s' (erk-bdf-full, "
                   "erk-bdf-tight, fire, verlet-paper, verlet-m<MASS>[-kahan] with 0 < MASS <= "
                   "1, euler-dt<DT>[-kahan] with 0 < DT <= 1)\n",
                   name.c_str());
      return 2;
    }
    methods.push_back(m);
  }

  FILE* csv = csv_path ? std::fopen(csv_path, "w") : nullptr;
  if (csv)
    std::fprintf(csv,
                 "N,mu,seed,method,status,wall_s,rhs,minimizations,halvings,phi_J,dphi_J,z,"
                 "phi_end,dphi_end,reason\n");
  std::printf("# bench_protocol: compression jamming from RSA at phi0 = 0.3, dphi = 1e-4, "
              "mu = %g, U_tol = 1e-16\n",
              mu);
  std::printf("%5s %5s %-18s %-19s %9s %11s %7s %5s %13s %9s %6s\n", "N", "seed", "method",
              "status", "wall_s", "RHS", "minims", "halv", "phi_J", "|dphi_J|", "z");
  std::vector<Row> rows;
  for (int n : sizes)
    for (int s = first_seed; s < first_seed + seeds; ++s) {
      double phi_default = std::nan("");
      for (const Method& m : methods) {
        if (is_fixed_step(m) && n > verlet_max_n) continue;
        CompressionOptions c;
        c.start.n_disks = n;
        c.start.mu = mu;
        c.start.seed = static_cast<std::uint64_t>(s);
        MinimizerOptions o;
        o.rule = m.rule;
        const Relaxer relaxer = Relaxer::for_backend(m.backend, o, m.model);
        const ProtocolResult r = compression_jam(c, relaxer, JammingOptions{});
        if (m.name == "erk-bdf") phi_default = r.phi_J;
        const double z = measure(r.packing).z;
        rows.push_back({n, static_cast<std::uint64_t>(s), m.name, r, z});
        const double dphi = std::fabs(r.phi_J - phi_default);
        std::printf("%5d %5d %-18s %-19s %9.2f %11lld %7lld %5lld %13.10f %9.2e %6.3f\n", n, s,
                    m.name.c_str(), to_string(r.status), r.wall_seconds,
                    static_cast<long long>(r.stats.rhs_evals),
                    static_cast<long long>(r.counts.minimizations),
                    static_cast<long long>(r.counts.halvings), r.phi_J, dphi, z);
        // Where a failed run stopped: its last accepted state (the jammed one
        // when only the certification failed), to show how close it came.
        const double phi_end = packing_fraction(r.packing);
        const double dphi_end = std::fabs(phi_end - phi_default);
        if (r.status == ProtocolStatus::failed)
          std::printf("      %s failed: %s; last accepted phi %.10f (%.2e from the default's "
                      "phi_J)\n",
                      m.name.c_str(), r.reason.c_str(), phi_end, dphi_end);
        if (csv) {
          std::string reason = r.reason;
          for (char& ch : reason)
            if (ch == '"') ch = '\'';
          std::fprintf(csv,
                       "%d,%g,%d,%s,%s,%.4f,%lld,%lld,%lld,%.12f,%.3e,%.5f,%.12f,%.3e,\"%s\"\n",
                       n, mu, s, m.name.c_str(), to_string(r.status), r.wall_seconds,
                       static_cast<long long>(r.stats.rhs_evals),
                       static_cast<long long>(r.counts.minimizations),
                       static_cast<long long>(r.counts.halvings), r.phi_J, dphi, z, phi_end,
                       dphi_end, reason.c_str());
        }
        if (csv) std::fflush(csv);  // a run cut short keeps its rows
        std::fflush(stdout);
      }
    }

  std::printf("\n# means per N and method; cost ratios against erk-bdf on the same seeds\n");
  std::printf("# (a method with failed runs: its wall/default is a lower bound, the cost of "
              "failing, and |dphi_J| is over its finished runs)\n");
  std::printf("%5s %-18s %9s %11s %9s %12s %11s %7s\n", "N", "method", "wall_s", "RHS", "minims",
              "wall/default", "|dphi_J|", "failed");
  double cj128 = std::nan("");
  for (int n : sizes)
    for (const Method& m : methods) {
      double wall = 0, rhs = 0, minims = 0, dphi = 0, wall_default = 0;
      int count = 0, failed = 0, finished = 0;
      for (const Row& row : rows) {
        if (row.n != n || row.method != m.name) continue;
        for (const Row& d : rows)
          if (d.n == n && d.seed == row.seed && d.method == "erk-bdf") {
            wall_default += d.r.wall_seconds;
            if (std::isfinite(row.r.phi_J) && std::isfinite(d.r.phi_J)) {
              dphi += std::fabs(row.r.phi_J - d.r.phi_J);
              ++finished;
            }
          }
        wall += row.r.wall_seconds;
        rhs += static_cast<double>(row.r.stats.rhs_evals);
        minims += static_cast<double>(row.r.counts.minimizations);
        if (row.r.status == ProtocolStatus::failed) ++failed;
        ++count;
      }
      if (count == 0) continue;
      std::printf("%5d %-18s %9.2f %11.0f %9.0f %12.3f %11.2e %4d/%-2d\n", n, m.name.c_str(),
                  wall / count, rhs / count, minims / count, wall / wall_default,
                  finished ? dphi / finished : std::nan(""), failed, count);
      if (n == 128 && m.name == "erk-bdf") cj128 = wall / count;
    }
  if (std::isfinite(cj128))
    std::printf("\n# sweep estimate at N = 128 (10 mu x 50 packings x {CJ, SJ = 2 CJ}) on 2 "
                "cores: %.2f h from %.1f s per CJ packing (mu = %g only)\n",
                cj128 * 10 * 50 * 3 / 2 / 3600.0, cj128, mu);
  if (csv) std::fclose(csv);
  return 0;
}
