// The failure and stability atlas: where each method of the engine fails,
// why, shown by measurement, and what jamode does about it. One program,
// seven sub-studies, each on the simplest scene that answers its question.
//
//   verlet     velocity Verlet beyond its stability limit. Inertial model
//              (m = b_n = 1, the verlet backend's drag), N = 32, phi = 0.86,
//              mu = 0 and 0.1: a relaxed (overlapping, jammed) packing, each
//              disk displaced by 1e-5, relaxed again by the verlet backend
//              at dt = r dt_crit. dt_crit comes from the stiffest mode: the
//              eigenvalues lambda of the analytic overdamped Jacobian
//              (system/jacobian) at the relaxed state, dense Eigen solve. With
//              b_t,i / I_i = b_n / m for every disk the damping is
//              mass-proportional, so the inertial modes decouple exactly:
//              x'' = (b_n/m) lambda x - (b_n/m) x' (and the stretch stays
//              xi = W x + const in the scheme too, so the tangential springs
//              enter as stiffness). The scheme's 2x2 step map on that mode
//              gives the damped limit; for real lambda it is exactly
//              2 / omega_max (det G = (1 - bh/2m)/(1 + bh/2m), and G has the
//              eigenvalue -1 at h omega = 2 whatever the drag). With friction
//              the modes depend on which contacts stick, so the limit is also
//              computed with every contact sticking. Checked: every run with
//              r <= 0.95 converges, none with r >= 1.02 does, and (mu = 0)
//              the measured growth per step of the unstable runs matches the
//              largest eigenvalue of the step map to 1%.
//   erk-stall  explicit RK near jamming. Overdamped model, N = 16, mu = 0.1
//              (and mu = 0 in the full run): the compression-jammed packing of
//              seed 1 (phi0 = 0.5, dphi = 1e-3, erk-bdf) compressed by
//              dphi = 1e-9 more, relaxed by arkode-erk at atol 1e-12 (rtol 0,
//              the default), at atol 1e-14, at rtol 1e-6 with atol 1e-14, at
//              atol 1e-12 with a re-stick margin of 1e-13 instead of 10 atol
//              (mu > 0), by erk-bdf (the default) and by cvode-bdf. History:
//              step size h, h rho (rho: estimate_spectral_radius, the power
//              iteration erk-bdf uses) against Dormand-Prince's real stability
//              interval, and the force residual max|F| / <f_n>. Checked: ERK at
//              atol 1e-12 does not reach the strict rule within its step cap
//              and its late steps sit at the stability boundary; erk-bdf and
//              cvode-bdf converge.
//   bdf-order  BDF order cycling. Overdamped model, cvode-bdf with maximum
//              order 5 and 2 on the near-jammed N = 16 start above and (full
//              run) on the N = 32, mu = 0.1, phi = 0.86 random start and on
//              the prototype's cycling scene, N = 128, phi = 0.845, mu = 0,
//              random start, with AMD and COLAMD orderings and at the
//              prototype's tolerances (rtol 1e-6, atol 1e-10). Per step:
//              order (CvodeIntegrator::last_order) and step (last_step); a
//              search for periodic (h, order) sequences of period 2-8.
//              Checked: every run reaches the strict rule.
//   fire       FIRE with dt_max swept across the kick-drift stability limit
//              2 / omega_max (semi-implicit Euler, no drag: exactly 2/omega
//              for a real mode) of the verlet scenes, from their random
//              starts, from their displaced relaxed states, and from those
//              with FIRE's first step set to dt_max. Checked: the default
//              dt_max converges from every start.
//   chatter    event detection on a chattering contact: the driven pair of
//              tests/integrate/test_events_chatter.cpp (slip rate
//              0.5 + sin(2 pi 1e7 t), two mode changes per period), with
//              chatter holds (the defaults) and without, on arkode-erk,
//              erk-bdf and cvode-bdf. Checked: without holds ERK sees both
//              events of every period; with holds every backend stays under
//              the bound (max_events + 1)(H + 1).
//   grazing    a contact that opens and closes within one step. Two unit
//              disks, one driven at v = 0.1 past the other (free, overdamped,
//              mu = 0) at closest distance 1 - delta_max, so the overlap
//              rises to delta_max and falls back within the window
//              2 sqrt(2 delta_max - delta_max^2) / v; delta_max from 1e-2 to
//              1e-12. "free": the pair alone, the step set by max_step (the
//              error estimate is zero on this scene); "clock": with a
//              far-away overlapping pair relaxing beside it, so that atol sets
//              the step. arkode-erk and cvode-bdf, jamode's EventLocator and
//              SUNDIALS' root finder. Reported: creation and breakage seen or
//              not, the internal step that reached the window, the free disk's
//              displacement (the contact's effect) against the leading-order
//              D = (4/3) (K / (b_n sigma)) delta_max sqrt(2 sigma delta_max) / v.
//              Checked: with the EventLocator a graze is seen exactly when an
//              internal step not cut by an earlier event ends inside the
//              window (SUNDIALS' finder sees those too, and some more, by
//              evaluating every root function at the iterates of another
//              root's search); with either, always when the window exceeds
//              twice the step in use.
//   mirror     rounding carried to the end of a whole compression. A start
//              and its mirror image x -> -x (angles and stretches negated)
//              are the same scene; only the rounding differs (-x wraps to
//              L - x). N = 16, phi0 = 0.5, dphi = 1e-3 (the tests' small
//              compression), mu = 0.1 and 1, seeds 1-10 (quick: mu = 1, 2
//              seeds), compressed to phi_J by the default (erk-bdf) and by
//              FIRE. Reported per run: phi_J of both, Sigma_hat_xy of the one
//              and minus that of the other, the largest distance of a disk
//              from its mirror image, the same contact network (jamode
//              compare's, at 1e-4 <f_n>). Checked: the default ends on the
//              mirror image (every disk within 1e-6) from every start.
//              (tests/system/test_mirror.cpp checks every backend's single
//              relaxation for the symmetry itself.)
//
// Usage: failure_atlas [--quick] [--study NAME[,NAME...]] [--out DIR]
// --quick: fewer points, scenes and shorter caps (the ctest smoke run, ~15 s);
// --out DIR: writes DIR/failure_atlas_<study>.csv (one row per run) and, for
// verlet, erk-stall and bdf-order, DIR/failure_atlas_<study>_history.csv
// (per-step records, subsampled); validate/plot_failure_atlas.py draws them.
// Exit codes: 0 when every checked claim held, 3 when one failed (named in
// the output), 1 if a file cannot be written or a scene cannot be built,
// 2 on bad usage.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/packing/generate.hpp"
#include "jamode/protocols/compression.hpp"
#include "jamode/system/jacobian.hpp"

#include "study.hpp"

using namespace jamode;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using namespace study;  // Context, check, format, Csv, Clock (validate/study.hpp)

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// Keeps every step up to `dense`, then steps growing geometrically by `factor`.
class Sampler {
 public:
  explicit Sampler(long dense = 200, double factor = 1.02) : dense_(dense), factor_(factor) {}
  bool take(long step) {
    if (step < dense_) return true;
    if (static_cast<double>(step) < next_) return false;
    next_ = std::max(next_ * factor_, static_cast<double>(step) + 1.0);
    return true;
  }

 private:
  long dense_;
  double factor_;
  double next_ = 0.0;
};

// ------------------------------------------------------------------ scenes

Packing random_start(int n, double phi, double mu, std::uint64_t seed = 1) {
  GenerateOptions g;
  g.n_disks = n;
  g.phi = phi;
  g.seed = seed;
  g.mu = mu;
  g.placement = Placement::random;
  return generate_packing(g);
}

MinimizeResult relax(const Packing& start, const BackendOptions& backend,
                     const MinimizerOptions& options, const ModelParams& model = {}) {
  return minimize(start, model, system_options_for(backend), make_integrator_factory(backend),
                  options);
}

/// Moves every disk by `amplitude` in a random direction (deterministic).
Packing displaced(const Packing& p, double amplitude, std::uint64_t seed) {
  Packing q = p;
  Random random(seed);
  for (Vec2& r : q.positions) {
    const double angle = random.uniform(0.0, 2.0 * M_PI);
    r = q.box.wrap(r + amplitude * Vec2{std::cos(angle), std::sin(angle)});
  }
  return q;
}

// ------------------------------------------------------------------ the stiffest modes

/// Eigenvalues of the overdamped Jacobian at a packing (dense solve), with
/// the contacts in the modes DiskSystem gives them, or all sticking.
struct Spectrum {
  std::vector<std::complex<double>> lambda;
  std::size_t size = 0;
  std::size_t contacts = 0, sliding = 0;
  double max_abs = 0.0;       // spectral radius
  double max_rel_imag = 0.0;  // max |Im| / rho over the eigenvalues
};

Spectrum jacobian_spectrum(const Packing& packing, const ModelParams& model, bool all_stick) {
  Packing p = packing;
  if (all_stick)
    for (Contact& c : p.contacts)
      if (c.sliding) {
        c.sliding = false;
        c.xi *= 1.0 - 1e-9;  // strictly inside the cone: normalize_modes keeps it stuck
      }
  DiskSystem system(p, model, DiskSystemOptions{});
  const Jacobian jacobian(system);
  const std::size_t n = jacobian.size();
  std::vector<double> y(n), values(jacobian.nnz());
  system.pack_state(y.data());
  jacobian.evaluate(0.0, y.data(), values.data());
  Eigen::MatrixXd dense =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  const SparsePattern& pattern = jacobian.pattern();
  for (std::size_t r = 0; r < n; ++r)
    for (std::int64_t q = pattern.row_ptr[r]; q < pattern.row_ptr[r + 1]; ++q)
      dense(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(pattern.col_index[q])) =
          values[static_cast<std::size_t>(q)];
  Eigen::EigenSolver<Eigen::MatrixXd> solver(dense, false);
  Spectrum s;
  s.size = n;
  s.contacts = system.contacts().size();
  for (const Contact& c : system.contacts()) s.sliding += c.sliding ? 1 : 0;
  for (Eigen::Index k = 0; k < solver.eigenvalues().size(); ++k) {
    s.lambda.push_back(solver.eigenvalues()[k]);
    s.max_abs = std::max(s.max_abs, std::abs(solver.eigenvalues()[k]));
  }
  for (const auto& l : s.lambda)
    if (s.max_abs > 0) s.max_rel_imag = std::max(s.max_rel_imag, std::fabs(l.imag()) / s.max_abs);
  return s;
}

using Matrix2c = Eigen::Matrix<std::complex<double>, 2, 2>;

/// One step of the verlet backend's scheme on the mode x'' = -w2 x - c x'
/// (verlet_integrator.hpp: half kick with the drag explicit, drift,
/// half kick with the drag implicit), as a 2x2 map of (x, v).
Matrix2c verlet_map(double h, std::complex<double> w2, double c) {
  Matrix2c g;
  for (int k = 0; k < 2; ++k) {
    const std::complex<double> x = k == 0 ? 1.0 : 0.0, v = k == 0 ? 0.0 : 1.0;
    const std::complex<double> half = v + 0.5 * h * (-w2 * x - c * v);
    const std::complex<double> x1 = x + h * half;
    const std::complex<double> v1 = (half + 0.5 * h * (-w2 * x1)) / (1.0 + 0.5 * c * h);
    g(0, k) = x1;
    g(1, k) = v1;
  }
  return g;
}

double spectral_radius(const Matrix2c& g) {
  const std::complex<double> tr = g(0, 0) + g(1, 1), det = g(0, 0) * g(1, 1) - g(0, 1) * g(1, 0);
  const std::complex<double> root = std::sqrt(tr * tr - 4.0 * det);
  return std::max(std::abs(0.5 * (tr + root)), std::abs(0.5 * (tr - root)));
}

using StepMap = Matrix2c (*)(double, std::complex<double>, double);

/// The inertial modes of the spectrum: w2 = -(b/m) lambda, damping c = b/m.
/// Modes with |lambda| below 1e-9 rho (translations, the angle columns of
/// the frictional Jacobian) are neutral and skipped.
std::vector<std::complex<double>> mode_frequencies(const Spectrum& s, const ModelParams& m) {
  std::vector<std::complex<double>> w2;
  for (const auto& l : s.lambda)
    if (std::abs(l) > 1e-9 * s.max_abs) w2.push_back(-(m.drag / m.mass) * l);
  return w2;
}

/// Largest |eigenvalue| of the step map over all modes at step h.
double worst_growth(StepMap map, double h, const std::vector<std::complex<double>>& w2, double c) {
  double worst = 0.0;
  for (const auto& w : w2) worst = std::max(worst, spectral_radius(map(h, w, c)));
  return worst;
}

/// The smallest h at which some mode grows (|eigenvalue of G| > 1 + 1e-12),
/// found on a grid of 1e-3 of 2/omega_max and refined by bisection.
double critical_step(StepMap map, const std::vector<std::complex<double>>& w2, double c) {
  double omega_max = 0.0;
  for (const auto& w : w2) omega_max = std::max(omega_max, std::sqrt(std::abs(w)));
  const double scale = 2.0 / omega_max;
  const double grid = 1e-3 * scale;
  double lo = 0.0, hi = 0.0;
  for (double h = grid; h < 10.0 * scale; h += grid) {
    if (worst_growth(map, h, w2, c) > 1.0 + 1e-12) {
      hi = h;
      break;
    }
    lo = h;
  }
  if (hi == 0.0) return kInf;
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (worst_growth(map, mid, w2, c) > 1.0 + 1e-12 ? hi : lo) = mid;
  }
  return lo;
}

/// The kick-drift (semi-implicit Euler) limit 2 / omega_max over the modes of
/// positive stiffness, Re w2 > 0. Without drag a mode with complex w2 (the
/// frictional Jacobian is not symmetric) or negative w2 (a saddle of a
/// random start) grows in the exact dynamics too, for any h; FIRE's
/// velocity control, not the step, deals with those.
double kick_drift_limit(const std::vector<std::complex<double>>& w2) {
  double omega2 = 0.0;
  for (const auto& w : w2) omega2 = std::max(omega2, w.real());
  return 2.0 / std::sqrt(omega2);
}

/// A relaxed frictional or frictionless N = 32 packing and its limits.
struct StiffScene {
  std::string name;
  double mu = 0.0;
  Packing start;    // random, overlapping
  Packing relaxed;  // erk-bdf, strict rule, force_tol 1e-9
  Spectrum modes, all_stick, at_start;
  double omega_max = 0.0;        // sqrt of the largest Re w2, actual modes
  double dt_verlet = 0.0;        // damped critical step, actual modes
  double dt_verlet_stick = 0.0;  // ... all contacts sticking
  double dt_fire = 0.0;          // FIRE kick-drift 2 / omega_max, actual modes
  double dt_fire_start = 0.0;    // ... at the random start
};

StiffScene make_stiff_scene(double mu) {
  const ModelParams model;  // m = b_n = 1: the verlet backend's drag
  StiffScene s;
  s.mu = mu;
  s.name = format("N32-phi0.86-mu%g", mu);
  s.start = random_start(32, 0.86, mu);
  BackendOptions b;  // erk-bdf
  MinimizerOptions o;
  o.force_tol = 1e-9;
  const MinimizeResult r = relax(s.start, b, o);
  if (!r.ok()) throw std::runtime_error("stiff scene " + s.name + ": relaxation " + r.reason);
  s.relaxed = r.packing;
  s.modes = jacobian_spectrum(s.relaxed, model, false);
  s.all_stick = jacobian_spectrum(s.relaxed, model, true);
  s.at_start = jacobian_spectrum(s.start, model, false);
  const double c = model.drag / model.mass;
  const auto w2 = mode_frequencies(s.modes, model);
  for (const auto& w : w2) s.omega_max = std::max(s.omega_max, std::sqrt(std::max(w.real(), 0.0)));
  s.dt_verlet = critical_step(&verlet_map, w2, c);
  s.dt_verlet_stick = critical_step(&verlet_map, mode_frequencies(s.all_stick, model), c);
  s.dt_fire = kick_drift_limit(w2);
  s.dt_fire_start = kick_drift_limit(mode_frequencies(s.at_start, model));
  return s;
}

const StiffScene& stiff_scene(double mu) {
  static std::map<double, StiffScene> cache;
  auto it = cache.find(mu);
  if (it == cache.end()) it = cache.emplace(mu, make_stiff_scene(mu)).first;
  return it->second;
}

void print_stiff_scene(const StiffScene& s) {
  std::printf(
      "  scene %s: relaxed U/N = %.4e, %zu contacts (%zu sliding); Jacobian %zux%zu, rho = %.4f "
      "(max |Im|/rho %.1e); omega_max = %.4f, 2/omega_max = %.4f\n"
      "    verlet critical dt: %.4f (modes as relaxed), %.4f (all contacts sticking: rho = %.4f); "
      "FIRE kick-drift 2/omega_max: %.4f (relaxed), %.4f (random start, rho = %.4f)\n",
      s.name.c_str(), measure(s.relaxed).energy_per_disk, s.modes.contacts, s.modes.sliding,
      s.modes.size, s.modes.size, s.modes.max_abs, s.modes.max_rel_imag, s.omega_max,
      2.0 / s.omega_max, s.dt_verlet, s.dt_verlet_stick, s.all_stick.max_abs, s.dt_fire,
      s.dt_fire_start, s.at_start.max_abs);
}

// ------------------------------------------------------------------ 1. verlet

double kinetic_energy(const DiskSystem& s) {
  const Packing& p = s.packing();
  const ModelParams& m = s.model();
  double k = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    k += 0.5 * m.mass * norm2(s.velocities()[i]);
    if (s.frictional())
      k += 0.5 * m.moment_of_inertia(p.diameters[i]) * s.spins()[i] * s.spins()[i];
  }
  return k;
}

void study_verlet(Context& ctx) {
  std::printf(
      "\n== verlet: velocity Verlet across its stability limit (inertial model, m = b_n = 1)\n");
  const auto t0 = Clock::now();
  Csv csv(ctx, "verlet",
          "scene,mu,ratio,dt,dt_crit,dt_crit_stick,two_over_omega_max,status,steps,final_U_per_N,"
          "relaxed_U_per_N,final_max_force_over_fn,max_energy_ratio,growth_measured,linear_steps,"
          "growth_predicted,growth_predicted_stick,paper_status,paper_steps,"
          "paper_max_force_over_fn,reason");
  Csv history(ctx, "verlet_history", "scene,mu,ratio,step,t,energy,max_speed");
  const std::vector<double> ratios =
      ctx.quick ? std::vector<double>{0.5, 0.95, 1.02, 1.05}
                : std::vector<double>{0.25,  0.5,   0.8,  0.9,  0.95, 0.98, 0.985, 0.99,
                                      0.995, 1.005, 1.02, 1.05, 1.1,  1.25, 1.5,   2.0};
  const std::vector<double> mus = {0.0, 0.1};
  // Converging runs take 50-200 steps here; a run that has not converged in
  // `cap` steps is not going to.
  const std::int64_t cap = ctx.quick ? 5000 : 50000;
  const ModelParams model;
  for (double mu : mus) {
    const StiffScene& s = stiff_scene(mu);
    print_stiff_scene(s);
    const Packing start = displaced(s.relaxed, 1e-5, 7);
    const double relaxed_u = measure(s.relaxed).energy_per_disk;
    // The scale of the residual: <f_n> of the relaxed state (rattler removal
    // of a state that oscillates can leave no backbone, and rel_force 0/0).
    const double fn_scale = residuals_of(DiskSystem(s.relaxed, model, {})).mean_normal_force;
    const auto w2 = mode_frequencies(s.modes, model);
    const auto w2_stick = mode_frequencies(s.all_stick, model);
    std::printf("  %6s %8s %-12s %7s %12s %11s %10s %9s %9s %9s   %-12s %7s %9s\n", "dt/dtc", "dt",
                "status", "steps", "U/N end", "max|F|/<fn>", "max E/E0", "growth", "predicted",
                "(stick)", "paper rule", "steps", "|F|/<fn>");
    bool below_ok = true, above_ok = true, growth_ok = true, paper_ok = true;
    int false_converged = 0;
    int growth_measured = 0;
    for (double ratio : ratios) {
      const double dt = ratio * s.dt_verlet;
      BackendOptions b;
      b.name = "verlet";
      b.verlet.dt = dt;
      MinimizerOptions o;
      o.max_steps = cap;
      const MinimizeResult r = relax(start, b, o, model);
      // The paper's rule (K_max < 1e-20) on the same run: it sees only the
      // speeds at the ends of steps.
      MinimizerOptions paper = o;
      paper.rule = StopRule::paper;
      const MinimizeResult rp = relax(start, b, paper, model);
      const double paper_residual = rp.residuals.max_force / fn_scale;
      // The same run again, step by step (deterministic), for the energy and
      // speed history and the growth rate of the unstable mode.
      DiskSystem system(start, model, system_options_for(b));
      VerletIntegrator verlet(b.verlet);
      verlet.initialize(system, 0.0);
      auto energy_now = [&] {
        return measure(system.packing()).energy_per_disk * static_cast<double>(start.size()) +
               kinetic_energy(system);
      };
      const double e0 = energy_now();
      double e_max = e0;
      std::vector<double> speeds;
      Sampler sampler(50, 1.08);
      const long n_hist = static_cast<long>(std::min<std::int64_t>(r.stats.steps, 20000));
      for (long k = 0; k < n_hist; ++k) {
        try {
          verlet.advance(kInf);
        } catch (const IntegrationError&) {
          break;
        }
        double vmax = 0.0;
        for (const Vec2& v : system.velocities()) vmax = std::max(vmax, norm(v));
        speeds.push_back(vmax);
        const double e = energy_now();
        e_max = std::max(e_max, e);
        if (sampler.take(k))
          history.row(format("%s,%g,%g,%ld,%.10g,%.6e,%.6e", s.name.c_str(), mu, ratio, k + 1,
                             verlet.time(), e, vmax));
      }
      // Growth per step of the fastest-growing mode, while it is still
      // linear: the slope of log max|v| from half the steps before max|v|
      // first reaches 1/10 of its maximum over the run to that step, if the
      // speed grew by more than 10x over it (the stable runs decay instead).
      double growth = NAN;
      std::size_t linear_steps = 0;
      if (!speeds.empty()) {
        const double top = *std::max_element(speeds.begin(), speeds.end());
        std::size_t kb = 0;
        while (speeds[kb] < 0.1 * top) ++kb;
        if (kb >= 4 && speeds[kb] > 10.0 * speeds[kb / 2]) {
          // The rate over the last quarter of the growth phase, where the
          // fastest mode dominates most.
          const std::size_t ka = kb - std::max<std::size_t>(2, kb / 4);
          growth = std::exp((std::log(speeds[kb]) - std::log(speeds[ka])) /
                            static_cast<double>(kb - ka));
          linear_steps = kb;
        }
      }
      const double predicted = worst_growth(&verlet_map, dt, w2, model.drag / model.mass);
      const double predicted_stick =
          worst_growth(&verlet_map, dt, w2_stick, model.drag / model.mass);
      const double residual = r.residuals.max_force / fn_scale;
      const char* status = to_string(r.status);
      std::printf(
          "  %6.3f %8.5f %-12s %7lld %12.4e %11.2e %10.3e %9.4f %9.4f %9.4f   %-12s %7lld %9.2e\n",
          ratio, dt, status, static_cast<long long>(r.stats.steps), r.residuals.energy_per_disk,
          residual, e_max / e0, growth, predicted, predicted_stick, to_string(rp.status),
          static_cast<long long>(rp.stats.steps), paper_residual);
      csv.row(format(
          "%s,%g,%g,%.8g,%.8g,%.8g,%.8g,%s,%lld,%.10e,%.10e,%.3e,%.4e,%.6g,%zu,%.6g,"
          "%.6g,%s,%lld,%.3e,%s",
          s.name.c_str(), mu, ratio, dt, s.dt_verlet, s.dt_verlet_stick, 2.0 / s.omega_max, status,
          static_cast<long long>(r.stats.steps), r.residuals.energy_per_disk, relaxed_u, residual,
          e_max / e0, growth, linear_steps, predicted, predicted_stick, to_string(rp.status),
          static_cast<long long>(rp.stats.steps), paper_residual, quoted(r.reason).c_str()));
      if (ratio <= 0.95 && r.status != MinimizeStatus::converged) below_ok = false;
      if (ratio >= 1.02 && (r.status == MinimizeStatus::converged || !(residual > 1e-2)))
        above_ok = false;
      if (ratio >= 1.0 && rp.status == MinimizeStatus::converged) {
        ++false_converged;
        if (!(paper_residual > 1e-2)) paper_ok = false;
      }
      // Frictionless, where the modes are those of the Hessian: the growth
      // of every run with a linear phase of at least 12 steps against the
      // prediction (faster growth saturates before one mode dominates).
      if (mu == 0.0 && ratio >= 1.02 && linear_steps >= 12) {
        ++growth_measured;
        if (std::fabs(growth / predicted - 1.0) > 0.01) growth_ok = false;
      }
    }
    check(ctx, below_ok, s.name + ": verlet converges (strict rule) at every dt <= 0.95 dt_crit");
    check(ctx, above_ok,
          s.name +
              ": verlet converges at no dt >= 1.02 dt_crit; each run ends with "
              "max|F| > 1e-2 <f_n>");
    check(ctx, paper_ok && false_converged > 0,
          format("%s: the paper rule (K_max < 1e-20) reports converged at %d dt above dt_crit, "
                 "every time with max|F| > 1e-2 <f_n> (a period-2 orbit at rest at the step "
                 "ends)",
                 s.name.c_str(), false_converged));
    if (mu == 0.0)
      check(ctx, growth_ok && growth_measured > 0,
            format("%s: the measured growth per step of the unstable runs with a linear phase of "
                   ">= 12 steps (%d) is within 1%% of the largest eigenvalue of the step map",
                   s.name.c_str(), growth_measured));
  }
  std::printf("  (verlet: %.1f s)\n", seconds_since(t0));
}

// ------------------------------------------------------------------ 2. erk-stall

/// The near-jammed start: the compression-jammed N = 16 packing of seed 1,
/// compressed by 1e-9 more.
struct NearJammed {
  Packing jammed, start;
  double phi_J = 0.0, jammed_u = 0.0;
};

const NearJammed& near_jammed(double mu) {
  static std::map<double, NearJammed> cache;
  if (auto it = cache.find(mu); it != cache.end()) return it->second;
  CompressionOptions c;
  c.start.n_disks = 16;
  c.start.seed = 1;
  c.start.mu = mu;
  c.start.phi = 0.5;
  c.dphi = 1e-3;
  JammingOptions j;
  j.certify = false;
  const Relaxer relaxer = Relaxer::for_backend(BackendOptions{}, MinimizerOptions{});
  const ProtocolResult r = compression_jam(c, relaxer, j);
  if (r.status != ProtocolStatus::jammed_uncertified)
    throw std::runtime_error("near-jammed scene: compression ended " +
                             std::string(to_string(r.status)) + " (" + r.reason + ")");
  NearJammed n;
  n.jammed = r.packing;
  n.phi_J = r.phi_J;
  n.jammed_u = r.energy_per_disk;
  n.start = r.packing;
  compress_to(n.start, r.phi_J + 1e-9);
  std::printf(
      "  near-jammed scene: N = 16, mu = %g, seed 1 (phi0 = 0.5, dphi = 1e-3, erk-bdf): "
      "phi_J = %.10f, U/N = %.3e (%.1f s of compression); start: phi_J + 1e-9, "
      "U/N = %.3e\n",
      mu, n.phi_J, n.jammed_u, r.wall_seconds, measure(n.start).energy_per_disk);
  return cache.emplace(mu, n).first->second;
}

/// The strict rule's tolerance on max|F| and max|tau| (minimizer.cpp).
bool strict_rule_holds(const Residuals& r, const MinimizerOptions& o) {
  if (!(r.mean_normal_force > 0.0)) return false;
  const double tol =
      std::max(o.force_tol * r.mean_normal_force, o.roundoff_factor * r.roundoff_force);
  return r.max_force < tol && r.max_torque < tol;
}

struct TracedRun {
  std::string label;
  BackendOptions backend;
  std::int64_t cap = 0;
  double stretch_margin = -1.0;  ///< >= 0: instead of system_options_for's 10 atol
};

DiskSystemOptions traced_options(const TracedRun& run) {
  DiskSystemOptions o = system_options_for(run.backend);
  if (run.stretch_margin >= 0) o.stretch_margin = run.stretch_margin;
  return o;
}

void study_erk_stall(Context& ctx) {
  std::printf("\n== erk-stall: explicit RK near jamming (overdamped model, N = 16)\n");
  const auto t0 = Clock::now();
  const double interval = real_stability_boundary(ArkodeOptions{}.table);
  std::printf("  Dormand-Prince 5(4) real stability interval: %.3f\n", interval);
  Csv csv(ctx, "erk-stall",
          "scene,mu,run,backend,atol,rtol,stretch_margin,status,steps,rhs,wall_s,t_end,"
          "final_rel_force,final_U_per_N,min_rel_force,late_h_rho_over_interval,creation,breakage,"
          "stick_to_slip,slip_to_stick,chatter_holds,switch_time,switch_reason,delta_r_to_erk_bdf,"
          "same_network_as_erk_bdf,reason");
  Csv history(ctx, "erk-stall_history",
              "scene,mu,run,step,t,h,h_mean,rho,h_rho_over_interval,rel_force,U_per_N,phase");
  const std::int64_t cap = ctx.quick ? 20000 : 200000;
  const std::vector<double> mus =
      ctx.quick ? std::vector<double>{0.1} : std::vector<double>{0.1, 0.0};
  for (double mu : mus) {
    const NearJammed& scene = near_jammed(mu);
    const std::string scene_name = format("near-jammed N16 mu%g", mu);
    std::vector<TracedRun> runs;
    {
      TracedRun r{"arkode-erk atol 1e-12", {}, cap};
      r.backend.name = "arkode-erk";
      runs.push_back(r);
      TracedRun tiny{"arkode-erk atol 1e-14", {}, cap};
      tiny.backend.name = "arkode-erk";
      tiny.backend.set_tolerances(1e-14, 0.0);
      runs.push_back(tiny);
      TracedRun rel{"arkode-erk rtol 1e-6 atol 1e-14", {}, cap};
      rel.backend.name = "arkode-erk";
      rel.backend.set_tolerances(1e-14, 1e-6);
      runs.push_back(rel);
      if (mu > 0) {
        TracedRun margin{"arkode-erk atol 1e-12 margin 1e-13", {}, cap};
        margin.backend.name = "arkode-erk";
        margin.stretch_margin = 1e-13;
        runs.push_back(margin);
      }
      runs.push_back({"erk-bdf (default)", {}, cap});
      TracedRun bdf{"cvode-bdf", {}, cap};
      bdf.backend.name = "cvode-bdf";
      runs.push_back(bdf);
    }
    const MinimizerOptions rule;  // strict, force_tol 1e-6
    std::printf("  %-36s %-10s %8s %9s %7s %9s %9s %9s %9s %9s %6s %6s %6s %6s %5s %s\n", "run",
                "status", "steps", "RHS", "wall_s", "t_end", "relF end", "relF min", "U/N end",
                "late hr/b", "create", "break", "s>slip", "slip>s", "holds", "switch");
    std::map<std::string, MinimizeResult> verdicts;
    std::map<std::string, double> late_of;
    std::vector<std::string> lines;
    for (const TracedRun& run : runs) {
      MinimizerOptions o = rule;
      o.max_steps = run.cap;
      verdicts[run.label] = minimize(scene.start, ModelParams{}, traced_options(run),
                                     make_integrator_factory(run.backend), o);
      // The traced run: the same integration, step by step, until the strict
      // rule holds or the cap (the minimizer checks the rule after every step
      // as here).
      DiskSystem system(scene.start, ModelParams{}, traced_options(run));
      std::unique_ptr<Integrator> integrator = make_integrator_factory(run.backend)();
      integrator->initialize(system, 0.0);
      const auto* hybrid = dynamic_cast<const HybridIntegrator*>(integrator.get());
      ResidualMonitor monitor;
      Sampler sampler(100, 1.05);
      double t_prev = 0.0, t_sample = 0.0, t_late = 0.0, min_rel = kInf;
      long steps = 0, since_sample = 0;
      std::vector<double> late;  // mean h rho / interval over each 100 ERK steps
      while (steps < run.cap) {
        const AdvanceResult a = integrator->advance(kInf);
        const double h = a.t - t_prev;
        t_prev = a.t;
        if (a.status != AdvanceStatus::step) continue;
        ++steps;
        ++since_sample;
        const Residuals r = monitor(system);
        min_rel = std::min(min_rel, r.rel_force);
        const bool on_erk = run.backend.name == "arkode-erk" || (hybrid && !hybrid->on_bdf());
        const bool done = strict_rule_holds(r, rule);
        if (on_erk && steps % 100 == 0) {
          late.push_back(0.01 * (a.t - t_late) * estimate_spectral_radius(system, a.t) / interval);
          t_late = a.t;
        }
        if (sampler.take(steps) || done || steps == run.cap) {
          const double rho = estimate_spectral_radius(system, a.t);
          const double h_mean = (a.t - t_sample) / static_cast<double>(since_sample);
          history.row(format("%s,%g,%s,%ld,%.10g,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%s",
                             quoted(scene_name).c_str(), mu, quoted(run.label).c_str(), steps, a.t,
                             h, h_mean, rho, h_mean * rho / interval, r.rel_force,
                             r.energy_per_disk, on_erk ? "erk" : "bdf"));
          t_sample = a.t;
          since_sample = 0;
        }
        if (done) break;
      }
      double late_mean = NAN;
      if (!late.empty()) {  // the last 20 windows: where the step of a stalled ERK sits
        const std::size_t from = late.size() > 20 ? late.size() - 20 : 0;
        late_mean = 0.0;
        for (std::size_t k = from; k < late.size(); ++k) late_mean += late[k];
        late_mean /= static_cast<double>(late.size() - from);
      }
      late_of[run.label] = late_mean;
      std::string sw = "-";
      if (hybrid)
        sw = hybrid->switched() ? format("to BDF at t=%.4g (%s)", hybrid->switch_time(),
                                         hybrid->switch_reason().c_str())
                                : "stayed on ERK";
      const MinimizeResult& v = verdicts[run.label];
      const SolverStats& st = v.stats;
      lines.push_back(format(
          "%s,%g,%s,%s,%g,%g,%g,%s,%lld,%lld,%.4f,%.6g,%.4e,%.6e,%.4e,%.4f,%lld,%lld,%lld,%lld,%"
          "lld,"
          "%.6g,%s",
          quoted(scene_name).c_str(), mu, quoted(run.label).c_str(), run.backend.name.c_str(),
          run.backend.arkode.atol, run.backend.arkode.rtol, traced_options(run).stretch_margin,
          to_string(v.status), static_cast<long long>(st.steps),
          static_cast<long long>(st.rhs_evals), st.wall_seconds, v.t_end, v.residuals.rel_force,
          v.residuals.energy_per_disk, min_rel, late_mean,
          static_cast<long long>(st.events.creation), static_cast<long long>(st.events.breakage),
          static_cast<long long>(st.events.stick_to_slip),
          static_cast<long long>(st.events.slip_to_stick),
          static_cast<long long>(st.events.chatter_holds),
          hybrid && hybrid->switched() ? hybrid->switch_time() : NAN,
          hybrid ? (hybrid->switched() ? hybrid->switch_reason().c_str() : "none") : ""));
      std::printf(
          "  %-36s %-10s %8lld %9lld %7.2f %9.4g %9.2e %9.2e %9.3e %9.3f %6lld %6lld %6lld "
          "%6lld %5lld %s\n",
          run.label.c_str(), to_string(v.status), static_cast<long long>(st.steps),
          static_cast<long long>(st.rhs_evals), st.wall_seconds, v.t_end, v.residuals.rel_force,
          min_rel, v.residuals.energy_per_disk, late_mean,
          static_cast<long long>(st.events.creation), static_cast<long long>(st.events.breakage),
          static_cast<long long>(st.events.stick_to_slip),
          static_cast<long long>(st.events.slip_to_stick),
          static_cast<long long>(st.events.chatter_holds), sw.c_str());
    }
    // Where each run ended, against the default's endpoint.
    const Packing& reference = verdicts["erk-bdf (default)"].packing;
    std::printf("  endpoints against erk-bdf's:");
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const MinimizeResult& v = verdicts[runs[k].label];
      const PackingComparison c = compare_packings(v.packing, reference, ModelParams{},
                                                   JammingOptions{}.network_resolution);
      std::printf(" %s: dr %.2e %s;", runs[k].label.c_str(), c.delta_r,
                  c.same_network ? "same network" : "OTHER NETWORK");
      csv.row(lines[k] +
              format(",%.4e,%d,%s", c.delta_r, c.same_network ? 1 : 0, quoted(v.reason).c_str()));
    }
    std::printf("\n");
    const std::string erk = runs[0].label;
    check(ctx, verdicts[erk].status == MinimizeStatus::step_cap,
          format("%s: arkode-erk (atol 1e-12) does not reach the strict rule within %lld steps",
                 scene_name.c_str(), static_cast<long long>(cap)));
    check(ctx, late_of[erk] > 0.8,
          scene_name +
              ": arkode-erk's late steps sit at the stability boundary (mean h rho > 0.8 "
              "of the interval)");
    check(ctx, verdicts["erk-bdf (default)"].status == MinimizeStatus::converged,
          scene_name + ": erk-bdf (the default) reaches the strict rule");
    check(ctx, verdicts["cvode-bdf"].status == MinimizeStatus::converged,
          scene_name + ": cvode-bdf reaches the strict rule");
  }
  std::printf("  (erk-stall: %.1f s)\n", seconds_since(t0));
}

// ------------------------------------------------------------------ 3. bdf-order

/// The longest stretch of steps over which (h, order) repeat with period p
/// (2 <= p <= 8; h to a relative 1e-3, the order exactly) without being a
/// constant step.
struct Cycle {
  int period = 0;
  long length = 0;  // steps
  long first = 0;   // index of its first step
};

Cycle longest_cycle(const std::vector<double>& h, const std::vector<int>& q) {
  const long n = static_cast<long>(h.size());
  auto same = [&](long a, long b) { return q[a] == q[b] && std::fabs(h[a] - h[b]) <= 1e-3 * h[a]; };
  Cycle best;
  for (int p = 2; p <= 8; ++p) {
    long k = 0;
    while (k + p < n) {
      if (!same(k, k + p)) {
        ++k;
        continue;
      }
      long end = k;  // same(m, m + p) for m in [k, end)
      while (end + p < n && same(end, end + p)) ++end;
      bool constant = true;  // one (h, q) repeated: a fixed step, not a cycle
      for (long m = k; m < k + p && constant; ++m) constant = same(m, m + 1);
      const long length = end - k + p;
      if (!constant && length > best.length) best = {p, length, k};
      k = end + 1;
    }
  }
  return best;
}

struct OrderRun {
  std::string scene;
  const Packing* start;
  KluOrdering ordering;
  int max_order;
  double atol, rtol;
};

void study_bdf_order(Context& ctx) {
  std::printf("\n== bdf-order: does BDF cycle at high order? (overdamped model, cvode-bdf)\n");
  const auto t0 = Clock::now();
  Csv csv(ctx, "bdf-order",
          "scene,ordering,max_order,atol,rtol,status,steps,rhs,lin_setups,jac,events,wall_s,t_end,"
          "final_rel_force,final_U_per_N,steps_at_order_1,steps_at_order_2,steps_at_order_3,"
          "steps_at_order_4,steps_at_order_5,order_changes,cycle_period,cycle_steps,"
          "cycle_t_start,cycle_order,cycle_h,longest_constant_step,reason");
  Csv history(ctx, "bdf-order_history",
              "scene,ordering,max_order,atol,rtol,step,t,h,order,rel_force");
  const Packing near = near_jammed(0.1).start;
  const Packing dense32 = random_start(32, 0.86, 0.1);
  const Packing proto = random_start(128, 0.845, 0.0);
  std::vector<OrderRun> runs;
  for (int q : {5, 2})
    runs.push_back({"near-jammed N16 mu0.1", &near, KluOrdering::amd, q, 1e-12, 0.0});
  if (!ctx.quick) {
    for (int q : {5, 2})
      runs.push_back({"N32 phi0.86 mu0.1 random", &dense32, KluOrdering::amd, q, 1e-12, 0.0});
    // The prototype's scene (RELAXATION-NOTES: a period-3 cycle at order 3
    // with COLAMD at rtol 1e-6, atol 1e-10, where the engine had kinks
    // instead of events), at jamode's tolerances and at the prototype's.
    for (int q : {5, 2})
      runs.push_back({"N128 phi0.845 mu0 random", &proto, KluOrdering::amd, q, 1e-12, 0.0});
    runs.push_back({"N128 phi0.845 mu0 random", &proto, KluOrdering::colamd, 5, 1e-12, 0.0});
    for (int q : {5, 2})
      runs.push_back({"N128 phi0.845 mu0 random", &proto, KluOrdering::colamd, q, 1e-10, 1e-6});
  }
  std::printf("  %-26s %-7s %2s %-13s %-10s %7s %8s %7s %6s %8s %9s %-26s %s\n", "scene", "order.",
              "q", "tolerances", "status", "steps", "RHS", "linset", "events", "wall_s", "relF",
              "steps at q=1..5", "longest cycle (period 2-8)");
  bool all_converged = true;
  for (const OrderRun& run : runs) {
    const char* oname = run.ordering == KluOrdering::amd ? "amd" : "colamd";
    CvodeOptions o;
    o.max_order = run.max_order;
    o.ordering = run.ordering;
    o.atol = run.atol;
    o.rtol = run.rtol;
    BackendOptions b;
    b.name = "cvode-bdf";
    b.cvode = o;
    MinimizerOptions rule;
    // A step cap only: a wall-time cap would make the verdict depend on the
    // machine's load (the slowest run here, N = 128 at order 2, takes 5e5
    // steps).
    rule.max_steps = ctx.quick ? 100000 : 2000000;
    // The minimizer's loop, with the order and step read after every step.
    DiskSystem system(*run.start, ModelParams{}, system_options_for(b));
    CvodeIntegrator bdf(o);
    const auto start = Clock::now();
    bdf.initialize(system, 0.0);
    ResidualMonitor monitor;
    std::vector<double> hs, ts, rels;
    std::vector<int> qs;
    std::string status = "step_cap", reason;
    long order_changes = 0, constant_run = 0, longest_constant = 0;
    Residuals r = monitor(system);
    try {
      for (std::int64_t k = 0;; ++k) {
        if (r.energy_per_disk < rule.energy_floor) {
          status = "unjammed";
          break;
        }
        if (strict_rule_holds(r, rule)) {
          status = "converged";
          break;
        }
        if (k >= rule.max_steps) break;
        const AdvanceResult a = bdf.advance(rule.max_time);
        r = monitor(system);
        if (a.status != AdvanceStatus::step) continue;
        const double h = bdf.last_step();
        const int q = bdf.last_order();
        if (!qs.empty()) {
          if (q != qs.back()) ++order_changes;
          const bool same = q == qs.back() && std::fabs(h - hs.back()) <= 1e-3 * h;
          constant_run = same ? constant_run + 1 : 0;
          longest_constant = std::max(longest_constant, constant_run);
        }
        hs.push_back(h);
        qs.push_back(q);
        ts.push_back(a.t);
        rels.push_back(r.rel_force);
      }
    } catch (const IntegrationError& e) {
      status = "solver_error";
      reason = e.what();
    }
    const double wall = seconds_since(start);
    const std::string tolerances =
        run.rtol > 0 ? format("%g/%g", run.atol, run.rtol) : format("%g", run.atol);
    // The file keeps steps spaced geometrically (every step of the first
    // 100, then 5% apart) and every step of the last 300, where a cycle
    // near the endpoint would show.
    const long n = static_cast<long>(hs.size());
    Sampler sampler(100, 1.05);
    for (long k = 0; k < n; ++k)
      if (sampler.take(k) || k >= n - 300)
        history.row(format("%s,%s,%d,%g,%g,%ld,%.10g,%.6e,%d,%.4e", quoted(run.scene).c_str(),
                           oname, run.max_order, run.atol, run.rtol, k + 1, ts[k], hs[k], qs[k],
                           rels[k]));
    long at_order[6] = {0, 0, 0, 0, 0, 0};
    for (int q : qs) at_order[std::clamp(q, 0, 5)]++;
    const Cycle cycle = longest_cycle(hs, qs);
    const SolverStats st = bdf.stats();
    std::string cycle_text = "none";
    double cycle_t = NAN, cycle_h = NAN;
    int cycle_q = 0;
    if (cycle.length > 0) {
      cycle_t = ts[cycle.first];
      cycle_h = hs[cycle.first];
      cycle_q = qs[cycle.first];
      cycle_text = format("period %d over %ld steps from t = %.4g (order %d, h = %.3g)",
                          cycle.period, cycle.length, cycle_t, cycle_q, cycle_h);
    }
    std::printf(
        "  %-26s %-7s %2d %-13s %-10s %7lld %8lld %7lld %6lld %8.2f %9.2e %5ld %6ld %4ld %4ld %5ld "
        "%s\n",
        run.scene.c_str(), oname, run.max_order, tolerances.c_str(), status.c_str(),
        static_cast<long long>(st.steps), static_cast<long long>(st.rhs_evals),
        static_cast<long long>(st.lin_setups), static_cast<long long>(st.events.total()), wall,
        r.rel_force, at_order[1], at_order[2], at_order[3], at_order[4], at_order[5],
        cycle_text.c_str());
    csv.row(
        format("%s,%s,%d,%g,%g,%s,%lld,%lld,%lld,%lld,%lld,%.4f,%.6g,%.4e,%.6e,%ld,%ld,%ld,%ld,"
               "%ld,%ld,%d,%ld,%.6g,%d,%.6g,%ld,%s",
               quoted(run.scene).c_str(), oname, run.max_order, run.atol, run.rtol, status.c_str(),
               static_cast<long long>(st.steps), static_cast<long long>(st.rhs_evals),
               static_cast<long long>(st.lin_setups), static_cast<long long>(st.jac_evals),
               static_cast<long long>(st.events.total()), wall, bdf.time(), r.rel_force,
               r.energy_per_disk, at_order[1], at_order[2], at_order[3], at_order[4], at_order[5],
               order_changes, cycle.period, cycle.length, cycle_t, cycle_q, cycle_h,
               longest_constant + 1, quoted(reason).c_str()));
    if (status != "converged" && status != "unjammed") {
      all_converged = false;
      std::printf("    did not converge%s%s\n", reason.empty() ? "" : ": ", reason.c_str());
    }
  }
  check(ctx, all_converged,
        "every cvode-bdf run (maximum order 5 and 2) reaches the strict rule: no cycle stalls it");
  std::printf("  (bdf-order: %.1f s)\n", seconds_since(t0));
}

// ------------------------------------------------------------------ 4. fire

void study_fire(Context& ctx) {
  std::printf(
      "\n== fire: FIRE 2.0 with dt_max across the kick-drift stability limit (inertial model, m = "
      "1)\n");
  const auto t0 = Clock::now();
  Csv csv(ctx, "fire",
          "scene,mu,start,ratio,dt_max,dt_crit,dt_crit_start,status,steps,force_evals,resets,"
          "max_dt_used,steps_above_dt_crit,final_U_per_N,rel_force,wall_s,default,reason");
  const std::vector<double> ratios =
      ctx.quick ? std::vector<double>{0.5, 1.5, 20.0}
                : std::vector<double>{0.25, 0.4, 0.55, 0.7, 0.85, 0.95,  1.05,
                                      1.2,  1.5, 2.0,  5.0, 20.0, 1000.0};
  const std::vector<double> mus =
      ctx.quick ? std::vector<double>{0.1} : std::vector<double>{0.0, 0.1};
  const std::int64_t cap = ctx.quick ? 20000 : 200000;
  for (double mu : mus)
    for (const std::string start_name : {"random", "near-minimum", "near-minimum, dt0 = dt_max"}) {
      const StiffScene& s = stiff_scene(mu);
      if (start_name == "random") print_stiff_scene(s);
      // The random start (FIRE's use: a minimizer from an arbitrary state);
      // the relaxed state with every disk displaced by 1e-5 (as for verlet);
      // and that start with FIRE's first step equal to dt_max, so that the
      // step is above the limit from the start instead of growing into it.
      // (From the random start a first step of 0.57 or more tripped the
      // runaway check within two steps: forces of order 0.5 move disks by
      // more than 0.5 sigma_s.)
      const bool first_at_max = start_name == "near-minimum, dt0 = dt_max";
      const Packing start = start_name == "random" ? s.start : displaced(s.relaxed, 1e-5, 7);
      std::printf("  start: %s\n", start_name.c_str());
      const double default_dt_max = FireOptions{}.dt_max;
      std::vector<double> rs = ratios;
      rs.push_back(default_dt_max / s.dt_fire);  // the default, as a ratio
      std::sort(rs.begin(), rs.end());
      std::printf("  %8s %8s %-12s %7s %8s %7s %8s %8s %12s %9s\n", "dtmax/dc", "dt_max", "status",
                  "steps", "F evals", "resets", "max dt", "frac>dc", "U/N end", "relF");
      for (double ratio : rs) {
        const bool is_default = std::fabs(ratio * s.dt_fire - default_dt_max) < 1e-12;
        BackendOptions b;
        b.name = "fire";
        b.fire.dt_max = is_default ? default_dt_max : ratio * s.dt_fire;
        b.fire.dt = first_at_max ? b.fire.dt_max : std::min(b.fire.dt, b.fire.dt_max);
        MinimizerOptions o;
        o.max_steps = cap;
        const MinimizeResult r = relax(start, b, o);
        // The same run step by step for FIRE's dt (deterministic).
        DiskSystem system(start, ModelParams{}, system_options_for(b));
        FireIntegrator fire(b.fire);
        fire.initialize(system, 0.0);
        double max_dt = 0.0;
        long above = 0;
        const long n_steps = r.stats.steps + (r.status == MinimizeStatus::solver_error ? 1 : 0);
        for (long k = 0; k < n_steps; ++k) {
          const double dt = fire.dt();
          max_dt = std::max(max_dt, dt);  // also the step that diverged
          if (dt > s.dt_fire) ++above;
          try {
            fire.advance(1e8);
          } catch (const IntegrationError&) {
            break;
          }
        }
        const double frac = r.stats.steps > 0
                                ? static_cast<double>(above) / static_cast<double>(r.stats.steps)
                                : 0.0;
        std::printf("  %8.3f %8.4f %-12s %7lld %8lld %7lld %8.4f %8.3f %12.4e %9.2e%s\n", ratio,
                    b.fire.dt_max, to_string(r.status), static_cast<long long>(r.stats.steps),
                    static_cast<long long>(r.stats.rhs_evals),
                    static_cast<long long>(r.stats.failed_steps), max_dt, frac,
                    r.residuals.energy_per_disk, r.residuals.rel_force,
                    is_default ? "  <- default dt_max" : "");
        if (!r.ok()) std::printf("    %s\n", r.reason.c_str());
        csv.row(format(
            "%s,%g,%s,%g,%.8g,%.8g,%.8g,%s,%lld,%lld,%lld,%.6g,%.4f,%.10e,%.3e,%.4f,%d,%s",
            s.name.c_str(), mu, quoted(start_name).c_str(), ratio, b.fire.dt_max, s.dt_fire,
            s.dt_fire_start, to_string(r.status), static_cast<long long>(r.stats.steps),
            static_cast<long long>(r.stats.rhs_evals), static_cast<long long>(r.stats.failed_steps),
            max_dt, frac, r.residuals.energy_per_disk, r.residuals.rel_force, r.stats.wall_seconds,
            is_default ? 1 : 0, quoted(r.reason).c_str()));
        if (is_default)
          check(ctx, r.status == MinimizeStatus::converged,
                s.name + " from the " + start_name +
                    " start: FIRE with the default dt_max converges (strict rule)");
      }
    }
  std::printf("  (fire: %.1f s)\n", seconds_since(t0));
}

// ------------------------------------------------------------------ 5a. chatter

// The scene of tests/integrate/test_events_chatter.cpp (copied: tests/ is
// not linked into validate/).
constexpr double kChatterR0 = 0.99;
constexpr double kChatterMu = 0.5;
constexpr double kChatterOmega = 2 * M_PI * 1e7;  // period 1e-7
double chatter_slip_rate(double t) { return 0.5 + 1.0 * std::sin(kChatterOmega * t); }
double chatter_spin(double t) { return -(2.0 / kChatterR0) * chatter_slip_rate(t); }
Vec2 at_rest(double /*t*/) { return {}; }

Packing two_disks(Vec2 r_i, Vec2 r_j, double mu) {
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {r_i, r_j};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};
  p.mu = mu;
  return p;
}

void study_chatter(Context& ctx) {
  std::printf(
      "\n== chatter: a contact driven through stick-slip at 1e7 Hz (driven pair, mu = 0.5)\n");
  const auto t0 = Clock::now();
  Csv csv(ctx, "chatter",
          "backend,holds,t_end,periods,status,events,stick_to_slip,slip_to_stick,chatter_holds,"
          "hold_bound,event_bound,advance_calls,steps,rhs,wall_s,worst_mobility,final_xi_over_cone,"
          "note");
  const std::vector<double> t_ends =
      ctx.quick ? std::vector<double>{1e-4} : std::vector<double>{1e-4, 1e-3};
  const double fn = 1.0 - kChatterR0, kt = ModelParams{}.k_tangential;
  const double cone = kChatterMu * fn / kt;
  std::printf("  %-11s %-5s %7s %7s %8s %8s %8s %6s %8s %8s %8s %9s %9s %s\n", "backend", "holds",
              "t_end", "periods", "events", "s->slip", "slip->s", "holds", "calls", "steps", "RHS",
              "wall_s", "max mob.", "(mobility: Kt|xi|/(mu f_n))");
  bool free_ok = true, held_ok = true;
  for (double t_end : t_ends)
    for (const char* name : {"arkode-erk", "erk-bdf", "cvode-bdf"})
      for (bool holds : {false, true}) {
        Packing p = two_disks({5.0, 5.0}, {5.0 - kChatterR0, 5.0}, kChatterMu);
        p.contacts = {Contact{0, 1, cone, true}};
        DiskSystemOptions options;
        if (!holds) options.chatter.max_events = 1 << 30;
        options.drives = {Drive{0, &at_rest, &chatter_spin}, Drive{1, &at_rest, nullptr}};
        BackendOptions b;
        b.name = name;
        DiskSystem system(p, ModelParams{}, system_options_for(b, options));
        std::unique_ptr<Integrator> integrator = make_integrator_factory(b)();
        const auto start = Clock::now();
        integrator->initialize(system, 0.0);
        long calls = 0;
        double worst = 0.0;
        std::string status = "ok";
        try {
          while (integrator->time() < t_end) {
            const AdvanceResult a = integrator->advance(t_end);
            ++calls;
            if (!system.contacts().empty())
              worst = std::max(worst, kt * std::fabs(system.contacts()[0].xi) / (kChatterMu * fn));
            if (a.status == AdvanceStatus::limit) break;
          }
        } catch (const IntegrationError& e) {
          status = "error";
          std::printf("    %s: %s\n", name, e.what());
        }
        const double wall = seconds_since(start);
        const EventCounts& c = system.event_counts();
        const ChatterOptions& on = system.options().chatter;
        const long periods = std::lround(t_end * kChatterOmega / (2 * M_PI));
        const int hold_bound =
            static_cast<int>(std::floor(std::log2(t_end / on.first_hold + 1.0))) + 1;
        const long event_bound = static_cast<long>(on.max_events + 1) * (hold_bound + 1);
        const SolverStats st = integrator->stats();
        const double xi_end = system.contacts().empty() ? NAN : system.contacts()[0].xi / cone;
        std::string note;
        if (const auto* hybrid = dynamic_cast<const HybridIntegrator*>(integrator.get()))
          note = hybrid->switched() ? format("to BDF at t=%.3g (%s)", hybrid->switch_time(),
                                             hybrid->switch_reason().c_str())
                                    : "stayed on ERK";
        std::printf(
            "  %-11s %-5s %7.0e %7ld %8lld %8lld %8lld %6lld %8ld %8lld %8lld %9.4f %9.6f %s\n",
            name, holds ? "on" : "off", t_end, periods, static_cast<long long>(c.total()),
            static_cast<long long>(c.stick_to_slip), static_cast<long long>(c.slip_to_stick),
            static_cast<long long>(c.chatter_holds), calls, static_cast<long long>(st.steps),
            static_cast<long long>(st.rhs_evals), wall, worst, note.c_str());
        csv.row(format(
            "%s,%d,%g,%ld,%s,%lld,%lld,%lld,%lld,%d,%ld,%ld,%lld,%lld,%.6f,%.8f,%.8f,%s", name,
            holds ? 1 : 0, t_end, periods, status.c_str(), static_cast<long long>(c.total()),
            static_cast<long long>(c.stick_to_slip), static_cast<long long>(c.slip_to_stick),
            static_cast<long long>(c.chatter_holds), holds ? hold_bound : 0,
            holds ? event_bound : 0L, calls, static_cast<long long>(st.steps),
            static_cast<long long>(st.rhs_evals), wall, worst, xi_end, quoted(note).c_str()));
        const bool reached = status == "ok" && integrator->time() == t_end;
        if (!holds && std::string(name) == "arkode-erk")
          free_ok = free_ok && reached && c.stick_to_slip >= periods - 2 &&
                    c.slip_to_stick >= periods - 2 && c.chatter_holds == 0;
        if (holds)
          held_ok = held_ok && reached && c.chatter_holds <= hold_bound && c.total() <= event_bound;
      }
  check(ctx, free_ok, "without holds arkode-erk sees both mode changes of (nearly) every period");
  check(ctx, held_ok,
        "with holds every backend reaches t_end with at most floor(log2(t/first_hold + 1)) + 1 "
        "holds and (max_events + 1)(holds + 1) events");
  std::printf("  (chatter: %.1f s)\n", seconds_since(t0));
}

// ------------------------------------------------------------------ 5b. grazing

constexpr double kGrazeSpeed = 0.1;
// Closest approach at t = sqrt(5), off any grid of round step sizes (a step
// end landing on it by construction would see every graze).
constexpr double kGrazeTime = 2.2360679774997896;
constexpr double kGrazeEnd = 4.5;
Vec2 graze_drive(double /*t*/) { return {kGrazeSpeed, 0.0}; }

struct GrazeRun {
  long creations = 0, breakages = 0;
  double h_at_graze = NAN;          // the first internal step that reached the window uncut
  bool step_end_in_window = false;  // before any creation, an internal step not cut by an
                                    // earlier event ended inside it
  double displacement = 0.0;        // of the free disk, over the run
  bool overlap_unseen = false;      // a published state with the pair overlapping but no contact
  std::string error;
};

GrazeRun run_graze(double delta, const BackendOptions& b, bool clock) {
  const double sigma = 1.0, impact = sigma - delta;
  const Vec2 free_disk{5.0, 5.0};
  Packing p;
  p.diameters = {1.0, 1.0};
  p.positions = {free_disk + Vec2{-kGrazeSpeed * kGrazeTime, impact}, free_disk};
  p.angles = {0.0, 0.0};
  if (clock) {  // a relaxing pair far from the grazing one: overlap 0.05, sigma_ij = 1.2
    p.diameters.insert(p.diameters.end(), {1.4, 1.0});
    const Vec2 c{1.5, 8.0};
    p.positions.push_back(c + Vec2{0.575, 0.0});
    p.positions.push_back(c - Vec2{0.575, 0.0});
    p.angles.insert(p.angles.end(), {0.0, 0.0});
  }
  p.box = Box{10.0, 0.0};
  p.mu = 0.0;
  DiskSystemOptions options;
  options.drives = {Drive{0, &graze_drive, nullptr}};
  DiskSystem system(p, ModelParams{}, system_options_for(b, options));
  std::unique_ptr<Integrator> integrator = make_integrator_factory(b)();
  integrator->initialize(system, 0.0);
  GrazeRun out;
  const double half_window = std::sqrt(2.0 * sigma * delta - delta * delta) / kGrazeSpeed;
  const double t_enter = kGrazeTime - half_window, t_exit = kGrazeTime + half_window;
  auto last_step = [&]() {
    if (const auto* a = dynamic_cast<const ArkodeIntegrator*>(integrator.get()))
      return a->last_step();
    if (const auto* c = dynamic_cast<const CvodeIntegrator*>(integrator.get()))
      return c->last_step();
    return std::numeric_limits<double>::quiet_NaN();
  };
  double t_prev = 0.0;
  try {
    while (integrator->time() < kGrazeEnd) {
      const bool before_detection = system.event_counts().creation == 0;
      const AdvanceResult a = integrator->advance(kGrazeEnd);
      // The internal step began where the last advance() ended and ran for
      // last_step(), also when an event cut what advance() returned.
      const double step_end = t_prev + last_step();
      // A step counts if no earlier event cut it: an event located before
      // the window ends the step there, and the next step starts afresh.
      // (The creation itself is located at t_enter, to the rounding of the
      // closed-form window: hence the slack.)
      const bool cut_earlier =
          a.status == AdvanceStatus::event && a.t < t_enter - 1e-3 * half_window;
      // The step in use at the graze: the first one that reached the window
      // and counted, the step that decided whether the contact is seen.
      if (std::isnan(out.h_at_graze) && step_end >= t_enter && !cut_earlier)
        out.h_at_graze = last_step();
      if (before_detection && step_end >= t_enter && step_end <= t_exit && !cut_earlier)
        out.step_end_in_window = true;
      t_prev = a.t;
      const Packing& q = system.packing();
      const double r = norm(q.box.separation(q.positions[0], q.positions[1]));
      bool pair_in_contact = false;
      for (const Contact& c : q.contacts) pair_in_contact |= c.i == 0 && c.j == 1;
      if (r < sigma && !pair_in_contact) out.overlap_unseen = true;
      if (a.status == AdvanceStatus::limit) break;
    }
  } catch (const std::exception& e) {
    out.error = e.what();
  }
  // Every creation and breakage is the grazing pair's: the clock pair's
  // overlap decays for ever and never breaks.
  const EventCounts& c = system.event_counts();
  out.creations = c.creation;
  out.breakages = c.breakage;
  out.displacement =
      norm(system.packing().box.separation(system.packing().positions[1], free_disk));
  return out;
}

void study_grazing(Context& ctx) {
  std::printf(
      "\n== grazing: a contact that opens and closes within one step (two unit disks, "
      "v = %.1f, mu = 0)\n",
      kGrazeSpeed);
  const auto t0 = Clock::now();
  Csv csv(ctx, "grazing",
          "variant,backend,locator,atol,max_step,delta_max,window,h_at_graze,window_over_h,seen,"
          "creations,breakages,step_end_in_window,overlap_unseen,displacement,"
          "displacement_predicted,contact_energy_max,error");
  std::vector<double> deltas;
  for (int e = -2; e >= -12; --e) deltas.push_back(std::pow(10.0, e));
  if (ctx.quick) deltas = {1e-2, 1e-6, 1e-10};
  struct Variant {
    std::string name;
    bool clock;
    double atol, max_step;
  };
  std::vector<Variant> variants;
  for (double ms : {0.0, 1.0, 0.1, 0.01, 0.001}) variants.push_back({"free", false, 1e-12, ms});
  for (double atol : {1e-6, 1e-8, 1e-10, 1e-12}) variants.push_back({"clock", true, atol, 0.0});
  if (ctx.quick) variants = {{"free", false, 1e-12, 0.01}, {"clock", true, 1e-12, 0.0}};
  std::printf("  %-6s %-10s %-8s %6s %6s %8s %9s %9s %9s %-5s %-5s %9s %9s %s\n", "scene",
              "backend", "locator", "atol", "maxh", "delta", "window", "h", "window/h", "seen",
              "end@w", "D", "D pred", "overlap unseen");
  long wide = 0, wide_seen = 0, runs = 0, runs_jamode = 0, mechanism = 0;
  long sundials_by_chance = 0, sundials_missed_with_end = 0;
  // Per setting: the range of the step in use, the smallest graze seen and
  // the largest missed (a graze narrower than the step is seen only if a
  // step happens to end inside it).
  struct Summary {
    std::string setting;
    double h_min = kInf, h_max = 0.0, smallest_seen = NAN, largest_missed = NAN;
  };
  std::vector<Summary> summaries;
  for (const Variant& v : variants)
    for (const char* name : {"arkode-erk", "cvode-bdf"})
      for (bool sundials : {false, true}) {
        Summary sum;
        sum.setting = format("%-6s %-10s %-8s atol %-6g max_step %-6g", v.name.c_str(), name,
                             sundials ? "sundials" : "jamode", v.atol, v.max_step);
        for (double delta : deltas) {
          BackendOptions b;
          b.name = name;
          b.set_tolerances(v.atol, 0.0);
          b.set_sundials_roots(sundials);
          b.arkode.max_step = b.cvode.max_step = v.max_step;
          const GrazeRun g = run_graze(delta, b, v.clock);
          const double window = 2.0 * std::sqrt(2.0 * delta - delta * delta) / kGrazeSpeed;
          // Leading order in delta (the free disk's own motion neglected).
          const double predicted = (4.0 / 3.0) * delta * 0.5 * window;
          const bool seen = g.creations > 0 && g.breakages > 0;
          const char* locator = sundials ? "sundials" : "jamode";
          std::printf(
              "  %-6s %-10s %-8s %6.0e %6g %8.0e %9.2e %9.2e %9.2e %-5s %-5s %9.2e %9.2e %s%s\n",
              v.name.c_str(), name, locator, v.atol, v.max_step, delta, window, g.h_at_graze,
              window / g.h_at_graze, seen ? "yes" : (g.creations > 0 ? "half" : "no"),
              g.step_end_in_window ? "yes" : "no", g.displacement, predicted,
              g.overlap_unseen ? "yes" : "no",
              g.error.empty() ? "" : ("  ERROR " + g.error).c_str());
          csv.row(format("%s,%s,%s,%g,%g,%g,%.6e,%.6e,%.6e,%d,%ld,%ld,%d,%d,%.6e,%.6e,%.6e,%s",
                         v.name.c_str(), name, locator, v.atol, v.max_step, delta, window,
                         g.h_at_graze, window / g.h_at_graze, seen ? 1 : 0, g.creations,
                         g.breakages, g.step_end_in_window ? 1 : 0, g.overlap_unseen ? 1 : 0,
                         g.displacement, predicted, 0.5 * delta * delta, quoted(g.error).c_str()));
          // The step-end check: jamode's locator sees a graze exactly when a
          // step ends inside it. SUNDIALS' finder evaluates every root
          // function at each iterate while it locates another root, so it
          // can also catch one that no step end saw ("by chance").
          ++runs;
          if (!sundials) {
            ++runs_jamode;
            if (seen == g.step_end_in_window) ++mechanism;
          } else {
            if (!seen && g.step_end_in_window) ++sundials_missed_with_end;
            if (seen && !g.step_end_in_window) ++sundials_by_chance;
          }
          if (window > 2.0 * g.h_at_graze) {
            ++wide;
            if (seen) ++wide_seen;
          }
          sum.h_min = std::min(sum.h_min, g.h_at_graze);
          sum.h_max = std::max(sum.h_max, g.h_at_graze);
          if (seen && !(delta >= sum.smallest_seen)) sum.smallest_seen = delta;
          if (!seen && !(delta <= sum.largest_missed)) sum.largest_missed = delta;
        }
        summaries.push_back(sum);
      }
  std::printf(
      "  summary: step in use at the graze; smallest delta_max seen; largest missed "
      "(v = %.1f: the window equals h at delta_max = v^2 h^2 / 8)\n",
      kGrazeSpeed);
  for (const Summary& sum : summaries)
    std::printf(
        "    %s  h %.3g-%.3g (v^2 h^2/8 = %.2g-%.2g)  smallest seen %-7.0e largest missed %.0e\n",
        sum.setting.c_str(), sum.h_min, sum.h_max,
        kGrazeSpeed * kGrazeSpeed * sum.h_min * sum.h_min / 8,
        kGrazeSpeed * kGrazeSpeed * sum.h_max * sum.h_max / 8, sum.smallest_seen,
        sum.largest_missed);
  std::printf(
      "  EventLocator: %ld of %ld runs saw the graze exactly when a step (not cut by an "
      "earlier event) ended inside the contact window; SUNDIALS' finder: %ld grazes seen "
      "with no such step end (caught while locating another root), %ld missed with one\n",
      mechanism, runs_jamode, sundials_by_chance, sundials_missed_with_end);
  check(ctx, mechanism == runs_jamode,
        "with jamode's EventLocator a graze is seen exactly when an internal step not cut by an "
        "earlier event ends inside its contact window");
  check(ctx, sundials_missed_with_end == 0,
        "SUNDIALS' finder misses no graze that a step end inside the window shows");
  check(
      ctx, wide > 0 && wide_seen == wide,
      format("every graze whose contact window exceeds twice the step in use is seen (%ld of %ld)",
             wide_seen, wide));
  std::printf("  (grazing: %.1f s)\n", seconds_since(t0));
}

}  // namespace

// ------------------------------------------------------------------ 7. mirror

void study_mirror(Context& ctx) {
  std::printf(
      "\n== mirror: a compression from a start and from its mirror image (N = 16, phi0 = 0.5, "
      "dphi = 1e-3)\n");
  const auto t0 = Clock::now();
  Csv csv(ctx, "mirror",
          "method,mu,seed,status,status_mirror,phi_J,phi_J_mirror,sigma_hat_xy,"
          "minus_sigma_hat_xy_mirror,max_displacement,same_network,trials,trials_mirror,wall_s");
  const std::vector<double> mus = ctx.quick ? std::vector<double>{1.0}
                                            : std::vector<double>{0.1, 1.0};
  const int seeds = ctx.quick ? 2 : 10;
  std::printf("  %-8s %4s %4s %12s %12s %10s %10s %9s %5s\n", "method", "mu", "seed", "phi_J",
              "mirror - it", "Sig_hat", "-mirror's", "max |dr|", "same");
  for (const std::string method : {"erk-bdf", "fire"})
    for (double mu : mus) {
      int ended_on_image = 0, runs = 0;
      BackendOptions b;
      b.name = method;
      const Relaxer relaxer = Relaxer::for_backend(b, MinimizerOptions{});
      const JammingOptions jamming;
      for (int seed = 1; seed <= seeds; ++seed) {
        CompressionOptions c;
        c.start.n_disks = 16;
        c.start.mu = mu;
        c.start.seed = static_cast<std::uint64_t>(seed);
        c.start.phi = 0.5;
        c.dphi = 1e-3;
        const auto t1 = Clock::now();
        auto jam = [&](const Packing& start) {
          SolverStats stats;
          const double e0 = measure(start, relaxer.model).energy_per_disk;
          return compress_with_bisection(start, e0, c.dphi, c.dphi, c.phi_max, relaxer, jamming,
                                         stats);
        };
        const Packing start = generate_packing(c.start);
        const BisectionResult<Packing> a = jam(start);
        const BisectionResult<Packing> m = jam(mirror_image(start));
        const double wall = seconds_since(t1);
        const bool both = a.stop == BisectionStop::jammed && m.stop == BisectionStop::jammed;
        const Packing image = mirror_image(a.state);
        double worst = 0.0;
        for (std::size_t i = 0; i < image.size(); ++i)
          worst = std::max(worst, norm(image.box.separation(image.positions[i],
                                                            m.state.positions[i])));
        const Measurements ma = measure(a.state), mm = measure(m.state);
        const bool same = both && compare_packings(image, m.state, ModelParams{}, 1e-4).same_network;
        ++runs;
        if (both && worst < 1e-6) ++ended_on_image;
        std::printf("  %-8s %4g %4d %12.9f %12.3e %10.6f %10.6f %9.2e %5s\n", method.c_str(), mu,
                    seed, ma.phi, mm.phi - ma.phi, ma.sigma_hat_xy, -mm.sigma_hat_xy, worst,
                    same ? "yes" : "no");
        csv.row(format("%s,%g,%d,%s,%s,%.12f,%.12f,%.8f,%.8f,%.4e,%d,%lld,%lld,%.3f",
                       method.c_str(), mu, seed, to_string(a.stop), to_string(m.stop), ma.phi,
                       mm.phi, ma.sigma_hat_xy, -mm.sigma_hat_xy, worst, same ? 1 : 0,
                       static_cast<long long>(a.counts.trials),
                       static_cast<long long>(m.counts.trials), wall));
      }
      std::printf("  %s, mu = %g: %d of %d starts end on the mirror image (every disk within "
                  "1e-6)\n",
                  method.c_str(), mu, ended_on_image, runs);
      if (method == "erk-bdf")
        check(ctx, ended_on_image == runs,
              format("mu = %g: the default compresses each of %d starts and its mirror image to "
                     "mirror images (every disk within 1e-6)",
                     mu, runs));
    }
  std::printf("  (mirror: %.1f s)\n", seconds_since(t0));
}

int main(int argc, char** argv) {
  const std::vector<std::pair<std::string, void (*)(Context&)>> studies = {
      {"verlet", &study_verlet}, {"erk-stall", &study_erk_stall}, {"bdf-order", &study_bdf_order},
      {"fire", &study_fire},     {"chatter", &study_chatter},     {"grazing", &study_grazing},
      {"mirror", &study_mirror}};
  std::string names;
  for (const auto& s : studies) names += (names.empty() ? "" : ",") + s.first;
  auto usage = [&] {
    std::fprintf(stderr,
                 "usage: failure_atlas [--quick] [--study NAME[,NAME...]] [--out DIR]\n"
                 "  studies: %s\n",
                 names.c_str());
    return 2;
  };
  Context ctx;
  ctx.study = "failure_atlas";
  std::set<std::string> wanted;
  for (int k = 1; k < argc; ++k) {
    const bool has_value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--quick")) {
      ctx.quick = true;
    } else if (!std::strcmp(argv[k], "--out") && has_value) {
      ctx.out_dir = argv[++k];
    } else if (!std::strcmp(argv[k], "--study") && has_value) {
      std::string list = argv[++k];
      for (std::size_t from = 0; from <= list.size();) {
        const std::size_t comma = std::min(list.find(',', from), list.size());
        const std::string name = list.substr(from, comma - from);
        if (std::none_of(studies.begin(), studies.end(),
                         [&](const auto& s) { return s.first == name; }))
          return usage();
        wanted.insert(name);
        from = comma + 1;
      }
    } else {
      return usage();
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress visible when redirected
  const auto start = Clock::now();
  std::printf("failure_atlas%s\n", ctx.quick ? " --quick" : "");
  try {
    for (const auto& [name, run] : studies)
      if (wanted.empty() || wanted.count(name)) run(ctx);
  } catch (const FileError& e) {
    std::fprintf(stderr, "failure_atlas: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "failure_atlas: %s\n", e.what());
    return 1;
  }
  std::printf("\n%d of %d checks held; total %.1f s\n", ctx.checks - ctx.failed_checks, ctx.checks,
              seconds_since(start));
  return ctx.failed_checks == 0 ? 0 : 3;
}
