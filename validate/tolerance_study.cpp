// Tolerance study: is the endpoint of the overdamped flow converged?
//
// For each scene, arkode-erk relaxes the same start at atol = 1e-8 ... 1e-13
// under the strict rule with force_tol = 1e-9 (so that where a run stops
// along the last slow creep adds less than ~1e-10 to the differences). Each
// row compares the endpoint at atol with the endpoint at atol / 10: Delta r
// (rms over all disks) and whether the contact network is the same. The
// default atol must leave the network unchanged and Delta r < 1e-9.
//
// Scenes (overdamped, phi = 0.86, seed 1):
//   overlap  uniform random positions (heavy overlaps, U/N ~ 0.1): the
//            relaxation benchmark's scenes;
//   step     a relaxed packing (the overlap scene's tightest endpoint) after
//            an affine shear step of 1e-3 and a compression by dphi = 1e-3:
//            the kind of relaxation the jamming protocols perform.
// Usage: tolerance_study [--full] [--csv FILE]    (--full adds N = 512)
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "jamode/analysis/compare.hpp"
#include "jamode/geometry/affine.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/packing/generate.hpp"

using namespace jamode;

namespace {

MinimizeResult relax(const Packing& start, double atol) {
  BackendOptions b;
  b.name = "arkode-erk";
  b.arkode.atol = atol;
  MinimizerOptions o;
  o.force_tol = 1e-9;
  o.max_wall_seconds = 20;  // loose explicit runs can floor above force_tol: report, move on
  return minimize(start, ModelParams{}, system_options_for(b), make_integrator_factory(b), o);
}

}  // namespace

int main(int argc, char** argv) {
  bool full = false;
  FILE* csv = nullptr;
  for (int k = 1; k < argc; ++k) {
    if (!std::strcmp(argv[k], "--full")) full = true;
    else if (!std::strcmp(argv[k], "--csv") && k + 1 < argc) csv = std::fopen(argv[++k], "w");
    else {
      std::fprintf(stderr, "usage: tolerance_study [--full] [--csv FILE]\n");
      return 2;
    }
  }
  if (csv) std::fprintf(csv, "scene,N,mu,atol,status,wall_s,rhs,events,U_per_N,delta_r_vs_tighter,same_network_vs_tighter\n");
  std::vector<int> sizes{32, 128};
  if (full) sizes.push_back(512);
  const std::vector<double> atols{1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13};
  std::printf("%-8s %5s %4s %7s %-10s %8s %9s %7s %16s %10s %5s\n", "scene", "N", "mu", "atol",
              "status", "wall_s", "RHS", "events", "U/N", "dr(tol/10)", "net");
  for (int n : sizes)
    for (double mu : {0.0, 0.1}) {
      GenerateOptions g;
      g.n_disks = n;
      g.phi = 0.86;
      g.seed = 1;
      g.mu = mu;
      g.placement = Placement::random;
      const Packing overlap = generate_packing(g);
      std::vector<MinimizeResult> overlap_runs;
      for (double atol : atols) overlap_runs.push_back(relax(overlap, atol));
      Packing step = overlap_runs.back().packing;
      affine_shear(step.box, step.positions, 1e-3);
      affine_scale(step.box, step.positions, std::sqrt(0.86 / 0.861));
      std::vector<MinimizeResult> step_runs;
      for (double atol : atols) step_runs.push_back(relax(step, atol));
      for (const char* scene : {"overlap", "step"}) {
        const auto& runs = std::strcmp(scene, "overlap") ? step_runs : overlap_runs;
        for (std::size_t k = 0; k < runs.size(); ++k) {
          const MinimizeResult& r = runs[k];
          double dr = NAN;
          bool same = false;
          if (k + 1 < runs.size()) {
            const PackingComparison c = compare_packings(r.packing, runs[k + 1].packing);
            dr = c.delta_r;
            same = c.same_network;
          }
          std::printf("%-8s %5d %4.1f %7.0e %-10s %8.3f %9lld %7lld %16.10e %10.2e %5s\n",
                      scene, n, mu, atols[k], to_string(r.status), r.stats.wall_seconds,
                      static_cast<long long>(r.stats.rhs_evals),
                      static_cast<long long>(r.stats.events.total()),
                      r.residuals.energy_per_disk, dr,
                      k + 1 < runs.size() ? (same ? "same" : "diff") : "-");
          if (csv)
            std::fprintf(csv, "%s,%d,%g,%g,%s,%.6f,%lld,%lld,%.12e,%.3e,%d\n", scene, n, mu,
                         atols[k], to_string(r.status), r.stats.wall_seconds,
                         static_cast<long long>(r.stats.rhs_evals),
                         static_cast<long long>(r.stats.events.total()),
                         r.residuals.energy_per_disk, dr, same ? 1 : 0);
          std::fflush(stdout);
        }
      }
    }
  if (csv) std::fclose(csv);
  return 0;
}
