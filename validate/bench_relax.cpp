// Relaxation benchmark (engine parts 1 and 2): fixed overlapping packings
// relaxed to mechanical stability by every backend, under both stopping
// rules, with a sweep of each backend's accuracy knob: the work-precision
// data (wall time against the endpoint error Delta r) of every scene.
//
// Scenes: N = 32, 128 (and 512 with --full, or any list with --sizes),
// mu = 0 and 0.1, phi = 0.86 (or a list with --phi, e.g. 0.86,0.845),
// uniform random (overlapping) positions from seed 1. Models: overdamped for
// arkode-erk, erk-bdf (the default), arkode-dirk, cvode-bdf (atol 1e-8,
// 1e-10, 1e-12; the three implicit ones also at 1e-12 with the full Newton
// matrix instead of the condensed one, as METHOD-full) and euler (fixed-step overdamped Euler, the classic
// overdamped DEM; dt 0.1, 0.02, 0.004); the inertial model with a small mass
// for verlet (whose m -> 0 limit is the overdamped flow; dt and m swept);
// FIRE (a fast mode, not the protocol's dynamics) for the cost baseline.
//
// Reference: arkode-erk at atol = 1e-13 under the strict rule with
// force_tol = 1e-9, i.e. the converged endpoint of the overdamped flow.
// Every other run reports Delta r (rms displacement of its endpoint from the
// reference, SPEC section 7) and whether it reached the same contact network.
// validate/work_precision.py turns the CSV into the per-scene tables and the
// target ratios.
//
// Usage: bench_relax [--full] [--sizes N,...] [--phi P,...] [--mu M,...]
//                    [--atols A,...] [--rule strict|paper|both]
//                    [--force-tol T] [--only METHOD,...] [--csv FILE]
// --mu (default 0,0.1) picks the friction coefficients; --atols (default
// 1e-8,1e-10,1e-12) the tolerance sweep of the adaptive backends. Every run
// reports Delta r and Delta Sigma_hat_xy from the reference.
// --force-tol (default 1e-6, the strict rule's) sets where every run stops;
// with the default, Delta r of the accurate runs sits at the floor that the
// rule leaves (~4e-7 at N = 128); a tighter one (down to above the
// reference's 1e-9) exposes the integration error instead.
// Figures, not a test: the ratios are measured side by side in one run.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <string>
#include <vector>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/packing/generate.hpp"

using namespace jamode;

namespace {

struct Run {
  std::string method;
  std::string setting;
  MinimizeResult result;
};

MinimizeResult run(const Packing& start, const BackendOptions& backend, double mass,
                   const MinimizerOptions& options) {
  ModelParams model;
  model.mass = mass;
  return minimize(start, model, system_options_for(backend), make_integrator_factory(backend),
                  options);
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  bool full = false;
  const char* csv_path = nullptr;
  std::string only;            // run just this method (and the reference)
  std::vector<double> phis = {0.86};
  std::vector<int> sizes = {32, 128};
  std::vector<double> mus = {0.0, 0.1};
  std::vector<double> atols = {1e-8, 1e-10, 1e-12};
  std::vector<StopRule> rules = {StopRule::strict, StopRule::paper};
  double force_tol = MinimizerOptions{}.force_tol;  // of the strict rule, for every run
  auto usage = [] {
    std::fprintf(stderr,
                 "usage: bench_relax [--full] [--sizes N,N,...] [--phi P,P,...] "
                 "[--mu M,M,...] [--atols A,A,...] [--rule strict|paper|both] [--force-tol T] "
                 "[--only METHOD,...] [--csv FILE]\n");
    return 2;
  };
  auto list = [](const char* text) {
    std::vector<double> v;
    for (const char* p = text; *p;) {
      char* end = nullptr;
      v.push_back(std::strtod(p, &end));
      if (end == p) return std::vector<double>{};
      p = *end == ',' ? end + 1 : end;
    }
    return v;
  };
  for (int k = 1; k < argc; ++k) {
    const bool has_value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--full")) full = true;
    else if (!std::strcmp(argv[k], "--csv") && has_value) csv_path = argv[++k];
    else if (!std::strcmp(argv[k], "--only") && has_value) only = argv[++k];
    else if (!std::strcmp(argv[k], "--force-tol") && has_value) {
      force_tol = std::strtod(argv[++k], nullptr);
      if (!(force_tol > 1e-9 && force_tol < 1)) return usage();
    }
    else if (!std::strcmp(argv[k], "--phi") && has_value) {
      phis = list(argv[++k]);
      if (phis.empty()) return usage();
    } else if (!std::strcmp(argv[k], "--mu") && has_value) {
      mus = list(argv[++k]);
      if (mus.empty() || std::any_of(mus.begin(), mus.end(), [](double m) { return !(m >= 0); }))
        return usage();
    } else if (!std::strcmp(argv[k], "--atols") && has_value) {
      atols = list(argv[++k]);
      if (atols.empty() ||
          std::any_of(atols.begin(), atols.end(), [](double a) { return !(a > 0 && a < 1); }))
        return usage();
    } else if (!std::strcmp(argv[k], "--sizes") && has_value) {
      const std::vector<double> v = list(argv[++k]);
      if (v.empty()) return usage();
      sizes.assign(v.begin(), v.end());
    } else if (!std::strcmp(argv[k], "--rule") && has_value) {
      const std::string r = argv[++k];
      if (r == "strict") rules = {StopRule::strict};
      else if (r == "paper") rules = {StopRule::paper};
      else if (r == "both") rules = {StopRule::strict, StopRule::paper};
      else return usage();
    } else {
      return usage();
    }
  }
  if (full && std::find(sizes.begin(), sizes.end(), 512) == sizes.end()) sizes.push_back(512);
  FILE* csv = csv_path ? std::fopen(csv_path, "w") : nullptr;
  if (csv_path && !csv) {
    std::fprintf(stderr, "bench_relax: cannot write %s\n", csv_path);
    return 1;
  }
  if (csv)
    std::fprintf(csv,
                 "N,mu,phi,rule,method,setting,status,wall_s,rhs,roots,steps,jac,lin_setups,"
                 "lin_solves,creation,breakage,stick_to_slip,slip_to_stick,rebuilds,holds,"
                 "U_per_N,rel_force,delta_r,same_network,sigma_hat_xy,delta_sigma_hat_xy\n");
  // --only takes one method or a comma-separated list of them.
  auto wanted = [&](const std::string& method) {
    if (only.empty()) return true;
    const std::string methods = "," + only + ",";
    return methods.find("," + method + ",") != std::string::npos;
  };

  std::printf("%5s %4s %5s %6s %-11s %-16s %-10s %8s %9s %8s %7s %6s %7s %6s %6s %6s %6s %5s %12s %9s %9s %4s\n",
              "N", "mu", "phi", "rule", "method", "setting", "status", "wall_s", "RHS", "roots",
              "jac", "linset", "linsol", "create", "break", "s2slip", "s2stck", "nbr", "U/N",
              "relF", "dr", "net");
  for (int n : sizes)
    for (double phi : phis)
    for (double mu : mus) {
      GenerateOptions g;
      g.n_disks = n;
      g.phi = phi;
      g.seed = 1;
      g.mu = mu;
      g.placement = Placement::random;
      const Packing start = generate_packing(g);

      BackendOptions reference_backend;
      reference_backend.name = "arkode-erk";
      reference_backend.arkode.atol = 1e-13;
      MinimizerOptions reference_options;
      reference_options.force_tol = 1e-9;
      reference_options.max_wall_seconds = 600;
      const MinimizeResult reference = run(start, reference_backend, 1.0, reference_options);

      for (StopRule rule : rules) {
        MinimizerOptions options;
        options.rule = rule;
        options.force_tol = force_tol;
        options.max_wall_seconds = 120;
        std::vector<Run> runs;
        runs.push_back({"reference", "atol=1e-13", reference});
        for (const char* name : {"arkode-erk", "erk-bdf", "arkode-dirk", "cvode-bdf"})
          for (double atol : atols) {
            if (!wanted(name)) continue;
            BackendOptions b;
            b.name = name;
            b.set_tolerances(atol, 0.0);
            runs.push_back({name, fmt("atol=%.0e", atol), run(start, b, 1.0, options)});
          }
        // The implicit backends at the default atol with the full Newton
        // matrix I - gamma J instead of the condensed one, side by side.
        for (const char* name : {"erk-bdf", "arkode-dirk", "cvode-bdf"}) {
          if (!wanted(std::string(name) + "-full")) continue;
          BackendOptions b;
          b.name = name;
          b.set_tolerances(1e-12, 0.0);
          b.set_newton_matrix("full");
          runs.push_back({std::string(name) + "-full", "atol=1e-12", run(start, b, 1.0, options)});
        }
        if (wanted("fire")) {
          BackendOptions b;
          b.name = "fire";
          runs.push_back({"fire", "default", run(start, b, 1.0, options)});
        }
        for (double mass : {1e-2, 1e-3})
          for (double dt : {0.02, 0.005, 0.00125}) {
            if (dt > 2.0 * mass || !wanted("verlet")) continue;  // explicit drag half-kick is unstable beyond 2m/b
            BackendOptions b;
            b.name = "verlet";
            b.verlet.dt = dt;
            runs.push_back({"verlet", fmt("m=%.0e,", mass) + fmt("dt=%g", dt),
                            run(start, b, mass, options)});
          }
        // Fixed-step overdamped Euler (the classic overdamped DEM), first order.
        for (double dt : {0.1, 0.02, 0.004}) {
          if (!wanted("euler")) continue;
          BackendOptions b;
          b.name = "euler";
          b.euler.dt = dt;
          runs.push_back({"euler", fmt("dt=%g", dt), run(start, b, 1.0, options)});
        }
        for (const Run& r : runs) {
          if (r.method == "reference" && rule == StopRule::paper) continue;
          const MinimizeResult& m = r.result;
          const PackingComparison c = compare_packings(m.packing, reference.packing);
          const SolverStats& s = m.stats;
          std::printf(
              "%5d %4.1f %5.3f %6s %-11s %-16s %-10s %8.3f %9lld %8lld %7lld %6lld %7lld %6lld %6lld "
              "%6lld %6lld %5lld %12.6e %9.2e %9.2e %4s\n",
              n, mu, phi, to_string(rule), r.method.c_str(), r.setting.c_str(), to_string(m.status),
              s.wall_seconds, static_cast<long long>(s.rhs_evals),
              static_cast<long long>(s.root_evals), static_cast<long long>(s.jac_evals),
              static_cast<long long>(s.lin_setups), static_cast<long long>(s.lin_solves),
              static_cast<long long>(s.events.creation),
              static_cast<long long>(s.events.breakage),
              static_cast<long long>(s.events.stick_to_slip),
              static_cast<long long>(s.events.slip_to_stick),
              static_cast<long long>(s.events.neighbour_rebuilds), m.residuals.energy_per_disk,
              m.residuals.rel_force, c.delta_r, c.same_network ? "same" : "diff");
          if (csv)
            std::fprintf(csv, "%d,%g,%g,%s,%s,\"%s\",%s,%.6f,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%.10e,%.3e,%.3e,%d,%.10e,%.3e\n",
                         n, mu, phi, to_string(rule), r.method.c_str(), r.setting.c_str(),
                         to_string(m.status), s.wall_seconds,
                         static_cast<long long>(s.rhs_evals), static_cast<long long>(s.root_evals),
                         static_cast<long long>(s.steps), static_cast<long long>(s.jac_evals),
                         static_cast<long long>(s.lin_setups), static_cast<long long>(s.lin_solves),
                         static_cast<long long>(s.events.creation),
                         static_cast<long long>(s.events.breakage),
                         static_cast<long long>(s.events.stick_to_slip),
                         static_cast<long long>(s.events.slip_to_stick),
                         static_cast<long long>(s.events.neighbour_rebuilds),
                         static_cast<long long>(s.events.chatter_holds),
                         m.residuals.energy_per_disk, m.residuals.rel_force, c.delta_r,
                         c.same_network ? 1 : 0, measure(m.packing).sigma_hat_xy,
                         c.delta_sigma_hat_xy);
          std::fflush(stdout);
          if (csv) std::fflush(csv);
        }
      }
    }
  if (csv) std::fclose(csv);
  return 0;
}
