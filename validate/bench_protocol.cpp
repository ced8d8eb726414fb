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
// Usage: bench_protocol [--sizes 16,32,64,128] [--seeds K] [--mu MU]
//                       [--verlet-max-n N] [--skip-full] [--csv FILE]
// --skip-full leaves out erk-bdf-full (at N = 128 it is 3x the default's time).
// Figures, not a test.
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
};

struct Row {
  int n;
  std::uint64_t seed;
  std::string method;
  ProtocolResult r;
  double z;
};

std::vector<int> parse_sizes(const char* s) {
  std::vector<int> v;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(std::atoi(item.c_str()));
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {16, 32, 64, 128};
  int seeds = 2;
  double mu = 0.1;
  int verlet_max_n = 32;
  const char* csv_path = nullptr;
  bool skip_full = false;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--sizes") && k + 1 < argc) sizes = parse_sizes(argv[++k]);
    else if (!std::strcmp(argv[k], "--seeds") && k + 1 < argc) seeds = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--mu") && k + 1 < argc) mu = std::atof(argv[++k]);
    else if (!std::strcmp(argv[k], "--verlet-max-n") && k + 1 < argc)
      verlet_max_n = std::atoi(argv[++k]);
    else if (!std::strcmp(argv[k], "--csv") && k + 1 < argc) csv_path = argv[++k];
    else if (!std::strcmp(argv[k], "--skip-full")) skip_full = true;
    else {
      std::fprintf(stderr,
                   "usage: bench_protocol [--sizes 16,32,64,128] [--seeds K] [--mu MU] "
                   "[--verlet-max-n N] [--skip-full] [--csv FILE]\n");
      return 2;
    }
  }
  if (sizes.empty() || seeds < 1) {
    std::fprintf(stderr, "bench_protocol: need at least one size and one seed\n");
    return 2;
  }

  std::vector<Method> methods;
  methods.push_back({"erk-bdf", BackendOptions{}, StopRule::strict});
  if (!skip_full) {
    // The default with the full Newton matrix I - gamma J in its BDF phases
    // instead of the condensed one (docs/ENGINE.md).
    BackendOptions b;
    b.set_newton_matrix("full");
    methods.push_back({"erk-bdf-full", b, StopRule::strict});
  }
  {
    BackendOptions b;
    b.name = "fire";
    methods.push_back({"fire", b, StopRule::strict});
  }
  {
    BackendOptions b;
    b.name = "verlet";
    b.verlet.dt = 0.05;
    methods.push_back({"verlet-paper", b, StopRule::paper});
  }

  FILE* csv = csv_path ? std::fopen(csv_path, "w") : nullptr;
  if (csv)
    std::fprintf(csv,
                 "N,mu,seed,method,status,wall_s,rhs,minimizations,halvings,phi_J,dphi_J,z\n");
  std::printf("# bench_protocol: compression jamming from RSA at phi0 = 0.3, dphi = 1e-4, "
              "mu = %g, U_tol = 1e-16\n",
              mu);
  std::printf("%5s %5s %-13s %-19s %9s %11s %7s %5s %13s %9s %6s\n", "N", "seed", "method",
              "status", "wall_s", "RHS", "minims", "halv", "phi_J", "|dphi_J|", "z");
  std::vector<Row> rows;
  for (int n : sizes)
    for (int s = 1; s <= seeds; ++s) {
      double phi_default = std::nan("");
      for (const Method& m : methods) {
        if (m.name == "verlet-paper" && n > verlet_max_n) continue;
        CompressionOptions c;
        c.start.n_disks = n;
        c.start.mu = mu;
        c.start.seed = static_cast<std::uint64_t>(s);
        MinimizerOptions o;
        o.rule = m.rule;
        ModelParams model;  // m = b_n = 1
        const Relaxer relaxer = Relaxer::for_backend(m.backend, o, model);
        const ProtocolResult r = compression_jam(c, relaxer, JammingOptions{});
        if (m.name == "erk-bdf") phi_default = r.phi_J;
        const double z = measure(r.packing).z;
        rows.push_back({n, static_cast<std::uint64_t>(s), m.name, r, z});
        const double dphi = std::fabs(r.phi_J - phi_default);
        std::printf("%5d %5d %-13s %-19s %9.2f %11lld %7lld %5lld %13.10f %9.2e %6.3f\n", n, s,
                    m.name.c_str(), to_string(r.status), r.wall_seconds,
                    static_cast<long long>(r.stats.rhs_evals),
                    static_cast<long long>(r.counts.minimizations),
                    static_cast<long long>(r.counts.halvings), r.phi_J, dphi, z);
        if (csv)
          std::fprintf(csv, "%d,%g,%d,%s,%s,%.4f,%lld,%lld,%lld,%.12f,%.3e,%.5f\n", n, mu, s,
                       m.name.c_str(), to_string(r.status), r.wall_seconds,
                       static_cast<long long>(r.stats.rhs_evals),
                       static_cast<long long>(r.counts.minimizations),
                       static_cast<long long>(r.counts.halvings), r.phi_J, dphi, z);
        if (csv) std::fflush(csv);  // a run cut short keeps its rows
        std::fflush(stdout);
      }
    }

  std::printf("\n# means per N and method; cost ratios against erk-bdf on the same seeds\n");
  std::printf("%5s %-13s %9s %11s %9s %12s %11s\n", "N", "method", "wall_s", "RHS", "minims",
              "wall/default", "|dphi_J|");
  double cj128 = std::nan("");
  for (int n : sizes)
    for (const Method& m : methods) {
      double wall = 0, rhs = 0, minims = 0, dphi = 0, wall_default = 0;
      int count = 0;
      for (const Row& row : rows) {
        if (row.n != n || row.method != m.name) continue;
        for (const Row& d : rows)
          if (d.n == n && d.seed == row.seed && d.method == "erk-bdf") {
            wall_default += d.r.wall_seconds;
            dphi += std::fabs(row.r.phi_J - d.r.phi_J);
          }
        wall += row.r.wall_seconds;
        rhs += static_cast<double>(row.r.stats.rhs_evals);
        minims += static_cast<double>(row.r.counts.minimizations);
        ++count;
      }
      if (count == 0) continue;
      std::printf("%5d %-13s %9.2f %11.0f %9.0f %12.3f %11.2e\n", n, m.name.c_str(),
                  wall / count, rhs / count, minims / count, wall / wall_default, dphi / count);
      if (n == 128 && m.name == "erk-bdf") cj128 = wall / count;
    }
  if (std::isfinite(cj128))
    std::printf("\n# sweep estimate at N = 128 (10 mu x 50 packings x {CJ, SJ = 2 CJ}) on 2 "
                "cores: %.2f h from %.1f s per CJ packing (mu = %g only)\n",
                cj128 * 10 * 50 * 3 / 2 / 3600.0, cj128, mu);
  if (csv) std::fclose(csv);
  return 0;
}
