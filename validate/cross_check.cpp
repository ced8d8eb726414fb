// Cross-check of the integrators on the inertial model (SPEC section 4):
//     dr_i/dt = v_i,  m dv_i/dt = F_i - b_n v_i,
//     dtheta_i/dt = omega_i,  I_i domega_i/dt = tau_i - b_t,i omega_i,
// with I_i = m sigma_i^2 / 8, b_t,i = b_n sigma_i^2 / 8 (ModelParams) and one
// tangential stretch xi per contact (SPEC section 3). Two sub-studies, each on
// the simplest scene that answers its question.
//
//   verlet   velocity Verlet (the fixed-step reference of the paper's DEM:
//            contacts follow the overlaps and the Coulomb reset is applied at
//            the end of every step, src/integrate/discrete_contacts) against
//            ARKODE (arkode-erk, Dormand-Prince 5(4), with event-located mode
//            changes) on the same inertial scene, m = b_n = 1. The simplest
//            scene that exercises the contact law with friction is one
//            oblique collision of two disks (sigma 1.4 and 1.0, so
//            sigma_ij = 1.2): the large disk starts 0.1 from contact moving
//            at 0.5 along the line of centres and 0.3 across it, the small
//            one at rest; the tangential spring spins both. Scenes:
//              collide-mu0    the collision without friction, t in [0, 3.5]
//                             (contact creation and breakage);
//              collide        mu = 0.3: the contact is created sticking,
//                             slips, sticks again; t in [0, T], T half-way
//                             through the second sticking phase (so the
//                             contact, and xi, exist at the end);
//              collide-slide  mu = 0.1: the cone opens more slowly than the
//                             spring stretches, so the contact is created
//                             sliding and slides; t up to half-way to the
//                             breakage;
//              stick          a segment of `collide` with no mode change, from
//                             a fifth to four fifths of the way from the
//                             creation to the first stick -> slip, starting
//                             from the reference state there;
//              stick-slip     from the same start to T: stick -> slip and
//                             slip -> stick, no creation or breakage.
//            Each scene is run by verlet over dt = 0.1 / 2^k (k = 0..9) and by
//            arkode-erk over atol 1e-6 ... 1e-13, against arkode-erk at atol
//            1e-14 (itself checked against atol 1e-13); errors at the scene's
//            end time in positions, angles, velocities, spins and stretches
//            (max over disks, or contacts); fitted slope of log error
//            against log dt over dt <= 0.025. Why a mode change matters:
//            verlet applies it at the end of the step in which it happened.
//            A kink in the force (creation and breakage: f_n = K (1 - r /
//            sigma_ij) is continuous with a jump in its slope; the Coulomb
//            projection, continuous in xi) costs O(h^2) in that one step, the
//            order of the accumulated error. But a contact created sticking
//            starts at xi = 0 at the step's end, where the continuous model
//            has already stretched it by |w| (t_{n+1} - t_c), w the slip rate
//            at creation: an O(h) offset that the sticking spring keeps, so
//            the collision that creates a sticking contact is first order.
//            Its error then depends on where in a step the creation falls, so
//            `collide` is also run at dt = t_c / (n + 1/2), which puts it in
//            mid-step (offset dt / 2) at every dt; and the study checks that
//            the final error is proportional to the offset. (A contact
//            created sliding is projected onto its cone at the next step end:
//            an O(h) force error for one step, O(h^2) in the state.)
//   mass     the overdamped model as the m -> 0 limit of the inertial one.
//            N = 16 disks at phi = 0.86, mu = 0.1, a random overlapping start
//            (generate, seed 3) relaxing for t in [0, 10]: the inertial model
//            at m = 1, 0.1, 0.01, 1e-3, 1e-4, 1e-5 (I = m sigma^2 / 8 through
//            ModelParams::mass) from rest, and the overdamped model, both by
//            arkode-erk at atol 1e-12, sampled at 230 common times (log-spaced
//            through the initial layer, then even). Reported: the largest
//            |r_inertial - r_overdamped| over disks and sample times, the
//            same at the end, the same for the angles, and the cost; slopes
//            fitted over m <= 1e-2. Expected O(m): past the initial layer
//            (width m / b_n; the inertial disks start at rest) v = F / b_n +
//            O(m), and events are continuous maps of the state. Why this
//            scene: the overdamped model has no velocities, so it cannot start
//            with the collision's; a small relaxing packing is the simplest
//            start both models share, and it has mode changes of every kind.
//            Stiffness: the inertial Jacobian has eigenvalues near -b_n / m,
//            so an explicit method's step is bounded by about 3.3 m / b_n
//            (Dormand-Prince's real stability interval) and its cost grows as
//            1 / m once that bound, not accuracy, sets the step. The implicit
//            backends (arkode-dirk, cvode-bdf) take the overdamped model only
//            (system/jacobian has no inertial Jacobian), so ERK is the method
//            here, and its steps, mean step / m and wall time are reported.
//            A rerun of the smallest mass at atol 1e-13 shows the measured
//            difference is not integration error.
//
// Usage: cross_check [--quick] [--study verlet|mass] [--out DIR]
// --quick: the mass study at m = 1e-2, 1e-3, 1e-4 only, over t in [0, 2]
// (the verlet study is whole: it takes a fraction of a second). The ctest
// smoke run, a few seconds. --out DIR writes DIR/cross_check_<table>.csv;
// validate/plot_cross_check.py draws them.
// Exit codes: 0 when every checked claim held, 3 when one failed (named in
// the output), 1 if a file cannot be written or a run fails, 2 on bad usage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/packing/generate.hpp"

#include "study.hpp"

using namespace jamode;

namespace {

using namespace study;  // Context, check, format, Csv, Clock (validate/study.hpp)

/// Least-squares slope of log y against log x over the points with
/// x_lo <= x <= x_hi and y finite and positive; NaN with fewer than 3.
struct Fit {
  double slope = NAN;
  int points = 0;
};
Fit log_slope(const std::vector<double>& x, const std::vector<double>& y, double x_lo,
              double x_hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    if (!(x[k] >= x_lo && x[k] <= x_hi && y[k] > 0 && std::isfinite(y[k]))) continue;
    const double lx = std::log(x[k]), ly = std::log(y[k]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
    ++n;
  }
  Fit f;
  f.points = n;
  if (n >= 3) f.slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return f;
}

// ------------------------------------------------------------------ runs

/// The state of the inertial model at one time (the overdamped model leaves
/// the velocities at zero).
struct State {
  Packing packing;  // positions, angles, contacts with xi and stick/slip
  std::vector<Vec2> velocity;
  std::vector<double> spin;
};

State snapshot(const DiskSystem& s) { return {s.packing(), s.velocities(), s.spins()}; }

struct SeenEvent {
  std::string kind;
  double t;
};

/// How to integrate: a backend of the registry and its accuracy knob (dt for
/// verlet, atol for the adaptive ones), the model and its mass.
struct Method {
  std::string backend;
  double knob;
  Dynamics dynamics = Dynamics::inertial;
  double mass = 1.0;
  std::string label() const {
    return backend + (backend == "verlet" ? format(" dt=%g", knob) : format(" atol=%g", knob));
  }
};

struct Run {
  State end;
  SolverStats stats;
  std::vector<SeenEvent> events;
  double wall = 0.0;             // seconds, from building the system to the end
  std::size_t dof_per_disk = 0;  // 6 for the frictional inertial model
  /// The end of the first step at which the pair was in contact (verlet:
  /// the step that created the contact).
  double first_contact_step_end = NAN;
};

void append_events(const EventCounts& before, const EventCounts& after, double t,
                   std::vector<SeenEvent>& out) {
  auto add = [&](std::int64_t n, const char* kind) {
    for (std::int64_t k = 0; k < n; ++k) out.push_back({kind, t});
  };
  add(after.creation - before.creation, "creation");
  add(after.breakage - before.breakage, "breakage");
  add(after.stick_to_slip - before.stick_to_slip, "stick_to_slip");
  add(after.slip_to_stick - before.slip_to_stick, "slip_to_stick");
  add(after.chatter_holds - before.chatter_holds, "hold");
}

constexpr long kMaxCalls = 50'000'000;

/// Integrates `start` from t0 through every time of `samples` (ascending, the
/// last one the end), calling on_sample(t, system) at each.
Run integrate(const State& start, double t0, const std::vector<double>& samples,
              const Method& method,
              const std::function<void(double, const DiskSystem&)>& on_sample = nullptr) {
  BackendOptions b;
  b.name = method.backend;
  if (method.backend == "verlet")
    b.set_time_step(method.knob);
  else
    b.set_tolerances(method.knob, 0.0);
  // The registry's options for the backend (for ARKODE: a re-stick margin of
  // 10 atol), with the model asked for: system_options_for() gives arkode-erk
  // the overdamped model, which is what the command line runs, but
  // ArkodeIntegrator integrates whichever model the DiskSystem has.
  DiskSystemOptions o = system_options_for(b);
  o.dynamics = method.dynamics;
  // No chatter holds: a held mode is not the dynamics being compared. (The
  // scenes here have a handful of mode changes; a hold would be reported.)
  o.chatter.max_events = 1'000'000;
  ModelParams model;
  model.mass = method.mass;
  const auto t_start = Clock::now();
  DiskSystem system(start.packing, model, o);
  if (method.dynamics == Dynamics::inertial) system.set_velocities(start.velocity, start.spin);
  std::unique_ptr<Integrator> integrator = make_integrator_factory(b)();
  integrator->initialize(system, t0);
  Run run;
  run.dof_per_disk = system.dof_per_disk();
  EventCounts before = integrator->stats().events;
  long calls = 0;
  for (double t_stop : samples) {
    while (integrator->time() < t_stop) {
      const AdvanceResult a = integrator->advance(t_stop);
      if (++calls > kMaxCalls)
        throw std::runtime_error(method.label() + ": more than " + std::to_string(kMaxCalls) +
                                 " advance() calls");
      const EventCounts now = integrator->stats().events;
      append_events(before, now, a.t, run.events);
      before = now;
      if (std::isnan(run.first_contact_step_end) && !system.contacts().empty())
        run.first_contact_step_end = a.t;
      if (a.status == AdvanceStatus::limit) break;
    }
    if (on_sample) on_sample(t_stop, system);
  }
  run.end = snapshot(system);
  run.stats = integrator->stats();
  run.wall = seconds_since(t_start);
  return run;
}

Run integrate_to(const State& start, double t0, double t1, const Method& method) {
  return integrate(start, t0, std::vector<double>{t1}, method);
}

/// Largest differences between two states of the same disks.
struct Errors {
  double position = NAN, angle = NAN, velocity = NAN, spin = NAN, xi = NAN;
  bool same_contacts = true;
};

Errors compare(const State& a, const State& b, bool frictional) {
  Errors e;
  e.position = e.velocity = 0.0;
  if (frictional) e.angle = e.spin = 0.0;
  const Packing& p = a.packing;
  for (std::size_t i = 0; i < p.size(); ++i) {
    e.position =
        std::max(e.position, norm(p.box.separation(p.positions[i], b.packing.positions[i])));
    e.velocity = std::max(e.velocity, norm(a.velocity[i] - b.velocity[i]));
    if (frictional) {
      e.angle = std::max(e.angle, std::fabs(p.angles[i] - b.packing.angles[i]));
      e.spin = std::max(e.spin, std::fabs(a.spin[i] - b.spin[i]));
    }
  }
  const auto& ca = p.contacts;
  const auto& cb = b.packing.contacts;
  e.same_contacts = ca.size() == cb.size();
  for (std::size_t c = 0; e.same_contacts && c < ca.size(); ++c)
    e.same_contacts = ca[c].i == cb[c].i && ca[c].j == cb[c].j;
  if (frictional && e.same_contacts && !ca.empty()) {
    e.xi = 0.0;
    for (std::size_t c = 0; c < ca.size(); ++c)
      e.xi = std::max(e.xi, std::fabs(ca[c].xi - cb[c].xi));
  }
  return e;
}

std::string event_list(const std::vector<SeenEvent>& events) {
  std::string s;
  for (const SeenEvent& e : events)
    s += format("%s%s@%.6f", s.empty() ? "" : " ", e.kind.c_str(), e.t);
  return s.empty() ? "none" : s;
}

// ------------------------------------------------------------------ verlet study

constexpr double kReferenceAtol = 1e-14;
constexpr double kCollideMu = 0.3;

/// The collision's start: disk 0 (sigma 1.4) moving towards disk 1 (sigma
/// 1.0, at rest), 0.1 from contact, at 0.5 along the line of centres (tilted
/// by 0.3 rad, so no component is special) and 0.3 across it.
State collision_start(double mu) {
  const double angle = 0.3, sigma_ij = 1.2, gap = 0.1;
  const Vec2 n{std::cos(angle), std::sin(angle)};  // from disk 0 to disk 1
  const Vec2 t{-n.y, n.x};
  State s;
  s.packing.diameters = {1.4, 1.0};
  const Vec2 c{5.0, 5.0};
  s.packing.positions = {c, c + (sigma_ij + gap) * n};
  s.packing.angles = {0.0, 0.0};
  s.packing.box = Box{10.0, 0.0};  // far from the edges: no image crosses
  s.packing.mu = mu;
  s.velocity = {0.5 * n + 0.3 * t, Vec2{}};
  s.spin = {0.0, 0.0};
  return s;
}

struct Scene {
  std::string name;
  std::string what;
  State start;
  double t0, t1;
  bool frictional;
  /// Creation time and |w| there (the creation offset), if the scene creates
  /// a sticking contact.
  double t_creation = NAN, w_creation = NAN;
};

/// One series of verlet runs of a scene: its dt values and errors.
struct Series {
  std::string name;  // "sweep" (dt = 0.1 / 2^k) or "mid-step"
  std::vector<double> dt, position, angle, velocity, spin, xi, offset;
};

/// w = (v_i - v_j).t - (r/2)(omega_i + omega_j) of the pair (0, 1).
double slip_rate(const State& s) {
  const Packing& p = s.packing;
  const Vec2 d = p.box.separation(p.positions[0], p.positions[1]);
  const double r = norm(d);
  const Vec2 n = (1.0 / r) * d;
  const Vec2 t{-n.y, n.x};
  return dot(s.velocity[0] - s.velocity[1], t) - 0.5 * r * (s.spin[0] + s.spin[1]);
}

/// The first event of `kind` after time `after`; NaN if none.
double next_time(const std::vector<SeenEvent>& events, const std::string& kind, double after) {
  for (const SeenEvent& e : events)
    if (e.kind == kind && e.t > after) return e.t;
  return NAN;
}

void study_verlet(Context& ctx) {
  std::printf("\n== verlet: velocity Verlet against ARKODE on the inertial model (m = b_n = 1)\n");
  const auto t_start = Clock::now();
  const Method reference{"arkode-erk", kReferenceAtol};
  const Method second{"arkode-erk", 10 * kReferenceAtol};

  // The collision with friction, once past its end, to place the segments
  // at its reference events.
  const State start = collision_start(kCollideMu);
  const double t_probe = 4.0;
  const Run probe = integrate_to(start, 0.0, t_probe, reference);
  std::printf("  collide (mu = %.1f) reference events to t = %g: %s\n", kCollideMu, t_probe,
              event_list(probe.events).c_str());
  const double t_c = next_time(probe.events, "creation", 0.0);
  const double t_s1 = next_time(probe.events, "stick_to_slip", t_c);
  const double t_k1 = next_time(probe.events, "slip_to_stick", t_s1);
  const double t_s2 = next_time(probe.events, "stick_to_slip", t_k1);
  const double t_b = next_time(probe.events, "breakage", t_c);
  if (!(t_c < t_s1 && t_s1 < t_k1 && t_k1 < t_s2 && t_s2 < t_b))
    throw std::runtime_error(
        "collide: expected creation, stick -> slip, slip -> stick, stick -> slip, breakage");
  // The collision ends half-way through its second sticking phase: after a
  // stick -> slip and a slip -> stick, with the contact (and xi) still there.
  const double t_end = 0.5 * (t_k1 + t_s2);
  const double t_a = t_c + 0.2 * (t_s1 - t_c), t_stick_end = t_c + 0.8 * (t_s1 - t_c);
  // Just past the root, so the creation event is certainly applied.
  const Run at_creation = integrate_to(start, 0.0, t_c + 1e-9, reference);
  const double w_c = slip_rate(at_creation.end);
  const State segment_start = integrate_to(start, 0.0, t_a, reference).end;
  const bool created_sticking =
      at_creation.end.packing.contacts.size() == 1 && !at_creation.end.packing.contacts[0].sliding;
  std::printf(
      "  creation at t_c = %.6f (%s, slip rate w = %.4f); stick -> slip %.6f, "
      "slip -> stick %.6f, stick -> slip %.6f, breakage %.6f\n",
      t_c, created_sticking ? "sticking" : "sliding", w_c, t_s1, t_k1, t_s2, t_b);
  if (!created_sticking)
    throw std::runtime_error("collide: the contact was expected to be created sticking");
  check(ctx, probe.stats.events.chatter_holds == 0 && probe.dof_per_disk == 6,
        format("arkode-erk integrates the inertial model: 6 state entries per disk (x, y, theta, "
               "v_x, v_y, omega; got %zu), no chatter hold",
               probe.dof_per_disk));

  // The same collision at mu = 0.1: the cone opens more slowly than the
  // spring stretches (mu df_n/dt < Kt |w|), so the contact is created sliding.
  const double slide_mu = 0.1;
  const State slide_start = collision_start(slide_mu);
  const Run slide_probe = integrate_to(slide_start, 0.0, t_probe, reference);
  const double t_c_slide = next_time(slide_probe.events, "creation", 0.0);
  const double t_b_slide = next_time(slide_probe.events, "breakage", t_c_slide);
  std::printf("  collide-slide (mu = %.1f) reference events to t = %g: %s\n", slide_mu, t_probe,
              event_list(slide_probe.events).c_str());
  if (!(t_c_slide < t_b_slide) || slide_probe.stats.events.stick_to_slip > 0)
    throw std::runtime_error("collide-slide: expected a contact created sliding, then breakage");
  const double t_end_slide = 0.5 * (t_c_slide + t_b_slide);

  std::vector<Scene> scenes;
  scenes.push_back({"collide-mu0",
                    "oblique collision, mu = 0: creation and breakage, t in [0, 3.5]",
                    collision_start(0.0), 0.0, 3.5, false});
  scenes.push_back({"collide",
                    format("oblique collision, mu = %.1f: creation (sticking), stick -> slip, "
                           "slip -> stick, t in [0, %.4f]",
                           kCollideMu, t_end),
                    start, 0.0, t_end, true, t_c, std::fabs(w_c)});
  scenes.push_back({"collide-slide",
                    format("oblique collision, mu = %.1f: creation (sliding), t in [0, %.4f]",
                           slide_mu, t_end_slide),
                    slide_start, 0.0, t_end_slide, true});
  scenes.push_back(
      {"stick",
       format("segment of collide, t in [%.4f, %.4f]: sticking, no mode change", t_a, t_stick_end),
       segment_start, t_a, t_stick_end, true});
  scenes.push_back({"stick-slip",
                    format("segment of collide, t in [%.4f, %.4f]: stick -> slip and slip -> "
                           "stick, no creation or breakage",
                           t_a, t_end),
                    segment_start, t_a, t_end, true});

  // The whole sweep takes a fraction of a second (two disks), so --quick
  // runs it too.
  std::vector<double> dts;
  for (int k = 0; k <= 9; ++k) dts.push_back(0.1 * std::ldexp(1.0, -k));  // 0.1 ... 2e-4
  const std::vector<double> atols = {1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13};
  // Fits over dt <= 0.025: the larger steps are a sizeable fraction of the
  // shortest phase (the first sticking phase lasts 0.69, the stick segment 0.41).
  const double fit_dt_max = 0.0251;

  Csv runs(ctx, "verlet",
           "scene,t0,t1,series,method,backend,knob,value,err_position,err_angle,err_velocity,"
           "err_spin,err_xi,same_contacts,creation_offset,steps,rhs,wall_s,creations,breakages,"
           "stick_to_slip,slip_to_stick,events");
  Csv fits(ctx, "verlet_fits", "scene,series,quantity,slope,points,dt_min,dt_max");
  Csv events_csv(ctx, "verlet_events", "scene,kind,t");

  for (const Scene& scene : scenes) {
    std::printf("\n  scene %s: %s\n", scene.name.c_str(), scene.what.c_str());
    const Run ref = integrate_to(scene.start, scene.t0, scene.t1, reference);
    const Run ref2 = integrate_to(scene.start, scene.t0, scene.t1, second);
    const Errors ref_error = compare(ref2.end, ref.end, scene.frictional);
    std::printf("    reference arkode-erk atol %g: %lld steps, %lld RHS; events %s\n",
                kReferenceAtol, static_cast<long long>(ref.stats.steps),
                static_cast<long long>(ref.stats.rhs_evals), event_list(ref.events).c_str());
    std::printf("    reference error estimate (atol %g against %g): position %.2e velocity %.2e\n",
                10 * kReferenceAtol, kReferenceAtol, ref_error.position, ref_error.velocity);
    for (const SeenEvent& e : ref.events)
      events_csv.row(format("%s,%s,%.17g", scene.name.c_str(), e.kind.c_str(), e.t));
    std::printf("    %-26s %9s %9s %9s %9s %9s %9s %7s %7s %s\n", "method", "position", "angle",
                "velocity", "spin", "xi", "offset", "steps", "RHS", "events");

    // The runs: verlet over the dt sweep; on a scene that creates a sticking
    // contact also over steps that put the creation in the middle of a step,
    // dt = t_c / (n + 1/2), so that the offset is dt / 2 for every dt; then
    // arkode-erk over its atol sweep.
    struct Planned {
      Method method;
      std::string series;
    };
    std::vector<Planned> plan;
    for (double dt : dts) plan.push_back({{"verlet", dt}, "sweep"});
    if (std::isfinite(scene.t_creation))
      for (double dt : dts) {
        const double n = std::max(0.0, std::round(scene.t_creation / dt - 0.5));
        plan.push_back({{"verlet", scene.t_creation / (n + 0.5)}, "mid-step"});
      }
    for (double atol : atols) plan.push_back({{"arkode-erk", atol}, "atol"});

    std::vector<Series> series;
    double smallest_verlet_error = std::numeric_limits<double>::infinity();
    std::vector<double> arkode_error, arkode_atol;
    for (const Planned& p : plan) {
      const Method& m = p.method;
      const Run run = integrate_to(scene.start, scene.t0, scene.t1, m);
      const Errors e = compare(run.end, ref.end, scene.frictional);
      // The stretch that a contact created sticking has at the end of the
      // step that created it in the continuous model, |w| (t_{n+1} - t_c),
      // and that verlet, starting it at 0 there, lacks.
      double offset = NAN;
      if (m.backend == "verlet" && std::isfinite(scene.t_creation))
        offset = scene.w_creation * (run.first_contact_step_end - scene.t_creation);
      const EventCounts& ev = run.stats.events;
      std::printf(
          "    %-26s %9.2e %9.2e %9.2e %9.2e %9.2e %9.2e %7lld %7lld %s%s\n",
          (m.label() + (p.series == "mid-step" ? " mid" : "")).c_str(), e.position, e.angle,
          e.velocity, e.spin, e.xi, offset, static_cast<long long>(run.stats.steps),
          static_cast<long long>(run.stats.rhs_evals),
          format("c%lld b%lld ss%lld sk%lld", static_cast<long long>(ev.creation),
                 static_cast<long long>(ev.breakage), static_cast<long long>(ev.stick_to_slip),
                 static_cast<long long>(ev.slip_to_stick))
              .c_str(),
          e.same_contacts ? "" : "  (other contacts at the end)");
      runs.row(format(
          "%s,%.17g,%.17g,%s,%s,%s,%s,%.17g,%.6e,%.6e,%.6e,%.6e,%.6e,%d,%.6e,%lld,%lld,"
          "%.6e,%lld,%lld,%lld,%lld,\"%s\"",
          scene.name.c_str(), scene.t0, scene.t1, p.series.c_str(), m.label().c_str(),
          m.backend.c_str(), m.backend == "verlet" ? "dt" : "atol", m.knob, e.position, e.angle,
          e.velocity, e.spin, e.xi, e.same_contacts ? 1 : 0, offset,
          static_cast<long long>(run.stats.steps), static_cast<long long>(run.stats.rhs_evals),
          run.wall, static_cast<long long>(ev.creation), static_cast<long long>(ev.breakage),
          static_cast<long long>(ev.stick_to_slip), static_cast<long long>(ev.slip_to_stick),
          event_list(run.events).c_str()));
      if (m.backend == "verlet") {
        if (series.empty() || series.back().name != p.series)
          series.push_back({p.series, {}, {}, {}, {}, {}, {}, {}});
        Series& s = series.back();
        s.dt.push_back(m.knob);
        s.position.push_back(e.position);
        s.angle.push_back(e.angle);
        s.velocity.push_back(e.velocity);
        s.spin.push_back(e.spin);
        s.xi.push_back(e.xi);
        s.offset.push_back(offset);
        smallest_verlet_error = std::min(smallest_verlet_error, e.position);
      } else {
        arkode_error.push_back(e.position);
        arkode_atol.push_back(m.knob);
      }
    }

    check(ctx, ref_error.position < 1e-3 * smallest_verlet_error,
          format("%s: the reference's own error (%.1e, atol %g against %g) is below 1e-3 of the "
                 "smallest verlet error (%.1e)",
                 scene.name.c_str(), ref_error.position, 10 * kReferenceAtol, kReferenceAtol,
                 smallest_verlet_error));
    bool within = true;
    for (std::size_t k = 0; k < arkode_error.size(); ++k)
      within = within && arkode_error[k] < 10 * arkode_atol[k];
    check(ctx, within && arkode_error.back() < 0.1 * arkode_error.front(),
          format("%s: arkode-erk's position error stays below 10 atol at every atol and falls "
                 "from %.1e (atol %g) to %.1e (atol %g)",
                 scene.name.c_str(), arkode_error.front(), arkode_atol.front(), arkode_error.back(),
                 arkode_atol.back()));

    for (const Series& s : series) {
      const std::vector<std::pair<const char*, const std::vector<double>*>> quantities = {
          {"position", &s.position},
          {"angle", &s.angle},
          {"velocity", &s.velocity},
          {"spin", &s.spin},
          {"xi", &s.xi}};
      std::vector<double> slopes;
      std::string fitted;
      double lo = 1e300, hi = 0;
      for (double dt : s.dt)
        if (dt <= fit_dt_max) lo = std::min(lo, dt), hi = std::max(hi, dt);
      for (const auto& [name, values] : quantities) {
        const Fit f = log_slope(s.dt, *values, 0.0, fit_dt_max);
        if (f.points == 0) continue;
        slopes.push_back(f.slope);
        fitted += format(" %s %.3f", name, f.slope);
        fits.row(format("%s,%s,%s,%.6f,%d,%g,%g", scene.name.c_str(), s.name.c_str(), name, f.slope,
                        f.points, lo, hi));
      }
      std::printf("    verlet (%s) fitted order, dt in [%.3g, %.3g]:%s\n", s.name.c_str(), lo, hi,
                  fitted.c_str());
      auto all_in = [&](double a, double b) {
        return !slopes.empty() && std::all_of(slopes.begin(), slopes.end(),
                                              [&](double x) { return x >= a && x <= b; });
      };
      if (!std::isfinite(scene.t_creation)) {
        check(
            ctx, all_in(1.8, 2.2),
            format("%s: verlet is second order in every quantity (fitted slopes in [1.8, 2.2]:%s)",
                   scene.name.c_str(), fitted.c_str()));
      } else if (s.name == "mid-step") {
        check(ctx, all_in(0.8, 1.2),
              format("%s: with the contact created sticking in mid-step, verlet is first order "
                     "in every quantity (fitted slopes in [0.8, 1.2]:%s)",
                     scene.name.c_str(), fitted.c_str()));
      }
    }
    if (std::isfinite(scene.t_creation)) {
      // The final error is the creation offset carried to the end: the ratio
      // stays nearly constant over both series, whatever fraction of a step
      // the creation falls in.
      double lo = 1e300, hi = 0;
      for (const Series& s : series)
        for (std::size_t k = 0; k < s.dt.size(); ++k)
          if (s.dt[k] <= fit_dt_max && s.offset[k] > 0) {
            const double ratio = s.position[k] / s.offset[k];
            lo = std::min(lo, ratio);
            hi = std::max(hi, ratio);
          }
      std::printf("    final position error / creation offset, dt <= %g: %.4g ... %.4g\n",
                  fit_dt_max, lo, hi);
      check(ctx, hi > 0 && hi < 1.25 * lo,
            format("%s: the final position error is the creation offset |w| (t_{n+1} - t_c) "
                   "carried to the end (error / offset %.3g ... %.3g over both series, within "
                   "25%%)",
                   scene.name.c_str(), lo, hi));
    }
  }
  std::printf("  (verlet: %.1f s)\n", seconds_since(t_start));
}

// ------------------------------------------------------------------ mass study

void study_mass(Context& ctx) {
  std::printf("\n== mass: the overdamped model as the m -> 0 limit of the inertial model\n");
  const auto t_start = Clock::now();
  GenerateOptions g;
  g.n_disks = 16;
  g.phi = 0.86;
  g.seed = 3;
  g.mu = 0.1;
  g.placement = Placement::random;
  State start;
  start.packing = generate_packing(g);
  start.velocity.assign(start.packing.size(), Vec2{});
  start.spin.assign(start.packing.size(), 0.0);
  const double t_end = ctx.quick ? 2.0 : 10.0;
  const double atol = 1e-12;
  const std::vector<double> masses = ctx.quick
                                         ? std::vector<double>{1e-2, 1e-3, 1e-4}
                                         : std::vector<double>{1, 0.1, 1e-2, 1e-3, 1e-4, 1e-5};
  // Sample times: the initial layer (width m / b_n) on a log scale, then even.
  std::vector<double> samples;
  for (int k = 0; k <= 30; ++k) samples.push_back(1e-6 * std::pow(10.0, 5.0 * k / 30.0));  // to 0.1
  const int even = ctx.quick ? 40 : 200;
  for (int k = 1; k <= even; ++k) {
    const double t = t_end * k / even;
    if (t > samples.back()) samples.push_back(t);
  }
  std::printf(
      "  N = %d, phi = %.2f, mu = %.1f, random start (seed %llu), t in [0, %g], %zu "
      "sample times; arkode-erk, atol %g\n",
      g.n_disks, g.phi, g.mu, static_cast<unsigned long long>(g.seed), t_end, samples.size(), atol);

  struct Track {
    std::vector<std::vector<Vec2>> positions;
    std::vector<std::vector<double>> angles;
  };
  auto record = [](Track& track) {
    return [&track](double, const DiskSystem& s) {
      track.positions.push_back(s.packing().positions);
      track.angles.push_back(s.packing().angles);
    };
  };
  const Box box = start.packing.box;
  auto max_distance = [&](const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, norm(box.separation(a[i], b[i])));
    return d;
  };
  auto max_angle = [](const std::vector<double>& a, const std::vector<double>& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
    return d;
  };

  Track over;
  const Run overdamped =
      integrate(start, 0.0, samples, {"arkode-erk", atol, Dynamics::overdamped, 1.0}, record(over));
  std::printf("  overdamped: %lld steps, %lld RHS, %.3f s, events c%lld b%lld ss%lld sk%lld\n",
              static_cast<long long>(overdamped.stats.steps),
              static_cast<long long>(overdamped.stats.rhs_evals), overdamped.wall,
              static_cast<long long>(overdamped.stats.events.creation),
              static_cast<long long>(overdamped.stats.events.breakage),
              static_cast<long long>(overdamped.stats.events.stick_to_slip),
              static_cast<long long>(overdamped.stats.events.slip_to_stick));

  Csv runs(ctx, "mass",
           "model,mass,atol,max_dr,end_dr,max_dtheta,end_dtheta,t_of_max_dr,steps,rhs,wall_s,"
           "mean_step,mean_step_over_m,"
           "creations,breakages,stick_to_slip,slip_to_stick,holds,end_contacts,same_end_network");
  Csv history(ctx, "mass_history", "mass,t,dr,dtheta");
  Csv fits(ctx, "mass_fits", "quantity,slope,points,m_min,m_max");
  auto network = [](const Packing& p) {
    std::vector<std::pair<int, int>> pairs;
    for (const Contact& c : p.contacts) pairs.emplace_back(c.i, c.j);
    return pairs;
  };
  auto stat_row = [&](const char* model, double m, double a, double max_dr, double end_dr,
                      double max_dth, double end_dth, double t_max, const Run& r) {
    const EventCounts& ev = r.stats.events;
    const double mean_step = t_end / static_cast<double>(r.stats.steps);
    runs.row(format(
        "%s,%g,%g,%.6e,%.6e,%.6e,%.6e,%.6e,%lld,%lld,%.6e,%.6e,%.6e,%lld,%lld,%lld,%lld,"
        "%lld,%zu,%d",
        model, m, a, max_dr, end_dr, max_dth, end_dth, t_max, static_cast<long long>(r.stats.steps),
        static_cast<long long>(r.stats.rhs_evals), r.wall, mean_step, m > 0 ? mean_step / m : NAN,
        static_cast<long long>(ev.creation), static_cast<long long>(ev.breakage),
        static_cast<long long>(ev.stick_to_slip), static_cast<long long>(ev.slip_to_stick),
        static_cast<long long>(ev.chatter_holds), r.end.packing.contacts.size(),
        network(r.end.packing) == network(overdamped.end.packing) ? 1 : 0));
  };
  stat_row("overdamped", 0.0, atol, 0, 0, 0, 0, 0, overdamped);

  std::printf("  %-8s %10s %10s %10s %10s %8s %9s %10s %6s %8s %s\n", "m", "max|dr|", "end|dr|",
              "max|dth|", "end|dth|", "t(max)", "steps", "RHS", "h/m", "wall_s", "events");
  std::vector<double> max_dr, end_dr, max_dth, end_dth;
  for (double m : masses) {
    Track in;
    const Run run =
        integrate(start, 0.0, samples, {"arkode-erk", atol, Dynamics::inertial, m}, record(in));
    double worst = 0, worst_th = 0, t_worst = 0;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const double d = max_distance(in.positions[k], over.positions[k]);
      const double th = max_angle(in.angles[k], over.angles[k]);
      if (d > worst) worst = d, t_worst = samples[k];
      worst_th = std::max(worst_th, th);
      history.row(format("%g,%.6e,%.6e,%.6e", m, samples[k], d, th));
    }
    const double end = max_distance(in.positions.back(), over.positions.back());
    const double end_th = max_angle(in.angles.back(), over.angles.back());
    max_dr.push_back(worst);
    end_dr.push_back(end);
    max_dth.push_back(worst_th);
    end_dth.push_back(end_th);
    const EventCounts& ev = run.stats.events;
    std::printf(
        "  %-8g %10.3e %10.3e %10.3e %10.3e %8.3g %9lld %10lld %6.3f %8.3f c%lld b%lld "
        "ss%lld sk%lld%s\n",
        m, worst, end, worst_th, end_th, t_worst, static_cast<long long>(run.stats.steps),
        static_cast<long long>(run.stats.rhs_evals),
        t_end / static_cast<double>(run.stats.steps) / m, run.wall,
        static_cast<long long>(ev.creation), static_cast<long long>(ev.breakage),
        static_cast<long long>(ev.stick_to_slip), static_cast<long long>(ev.slip_to_stick),
        network(run.end.packing) == network(overdamped.end.packing)
            ? ""
            : "  (another contact network at the end)");
    stat_row("inertial", m, atol, worst, end, worst_th, end_th, t_worst, run);
    if (ev.chatter_holds > 0)
      std::printf("    (%lld chatter holds)\n", static_cast<long long>(ev.chatter_holds));
  }
  // Fit over m <= 1e-2, where the O(m) term dominates (at m = 1 and 0.1 the
  // inertial relaxation is a different trajectory, not a perturbation).
  const double fit_m_max = 1.01e-2;
  std::string fitted, fitted_all;
  std::vector<double> slopes;
  const std::vector<std::pair<const char*, const std::vector<double>*>> quantities = {
      {"max_dr", &max_dr}, {"end_dr", &end_dr}, {"max_dtheta", &max_dth}, {"end_dtheta", &end_dth}};
  for (const auto& [name, values] : quantities) {
    const Fit f = log_slope(masses, *values, 0.0, fit_m_max);
    slopes.push_back(f.slope);
    fitted += format(" %s %.3f", name, f.slope);
    fits.row(format("%s,%.6f,%d,%g,%g", name, f.slope, f.points, masses.back(), 1e-2));
    const Fit all = log_slope(masses, *values, 0.0, 10.0);
    if (all.points > f.points) {
      fits.row(
          format("%s,%.6f,%d,%g,%g", name, all.slope, all.points, masses.back(), masses.front()));
      fitted_all += format(" %s %.3f", name, all.slope);
    }
  }
  std::printf("  fitted slope of log difference against log m (m <= 1e-2):%s\n", fitted.c_str());
  if (!fitted_all.empty()) std::printf("  (over every m, for comparison:%s)\n", fitted_all.c_str());
  check(ctx,
        std::all_of(slopes.begin(), slopes.end(), [](double s) { return s >= 0.8 && s <= 1.2; }),
        format("the inertial trajectory tends to the overdamped one as O(m) (slopes in [0.8, "
               "1.2]:%s)",
               fitted.c_str()));

  // The integration error at the smallest mass, against the difference.
  const double m_small = masses.back();
  const Method tight_in{"arkode-erk", 0.1 * atol, Dynamics::inertial, m_small};
  const Method tight_over{"arkode-erk", 0.1 * atol, Dynamics::overdamped, 1.0};
  const Run in_tight = integrate_to(start, 0.0, t_end, tight_in);
  const Run over_tight = integrate_to(start, 0.0, t_end, tight_over);
  const double end_tight =
      max_distance(in_tight.end.packing.positions, over_tight.end.packing.positions);
  const double change = std::fabs(end_tight - end_dr.back());
  std::printf(
      "  at m = %g and atol %g: end |dr| %.4e (atol %g: %.4e); inertial %lld steps, %.3f s\n",
      m_small, 0.1 * atol, end_tight, atol, end_dr.back(),
      static_cast<long long>(in_tight.stats.steps), in_tight.wall);
  stat_row("inertial", m_small, 0.1 * atol, NAN, end_tight, NAN, NAN, NAN, in_tight);
  stat_row("overdamped", 0.0, 0.1 * atol, 0, 0, 0, 0, 0, over_tight);
  check(ctx, change < 1e-2 * end_dr.back(),
        format("the difference at m = %g is not integration error: it moves by %.1e (%.2g%%) "
               "when atol falls tenfold",
               m_small, change, 100 * change / end_dr.back()));
  std::printf("  (mass: %.1f s)\n", seconds_since(t_start));
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::pair<std::string, void (*)(Context&)>> studies = {
      {"verlet", &study_verlet}, {"mass", &study_mass}};
  auto usage = [] {
    std::fprintf(stderr, "usage: cross_check [--quick] [--study verlet|mass] [--out DIR]\n");
    return 2;
  };
  Context ctx;
  ctx.study = "cross_check";
  std::string wanted;
  for (int k = 1; k < argc; ++k) {
    const bool has_value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--quick")) {
      ctx.quick = true;
    } else if (!std::strcmp(argv[k], "--out") && has_value) {
      ctx.out_dir = argv[++k];
    } else if (!std::strcmp(argv[k], "--study") && has_value) {
      wanted = argv[++k];
      if (wanted != "verlet" && wanted != "mass") return usage();
    } else {
      return usage();
    }
  }
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress visible when redirected
  const auto start = Clock::now();
  std::printf("cross_check%s\n", ctx.quick ? " --quick" : "");
  try {
    for (const auto& [name, run] : studies)
      if (wanted.empty() || wanted == name) run(ctx);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cross_check: %s\n", e.what());
    return 1;
  }
  std::printf("\n%d of %d checks held; total %.1f s\n", ctx.checks - ctx.failed_checks, ctx.checks,
              seconds_since(start));
  return ctx.failed_checks == 0 ? 0 : 3;
}
