// Work-precision on two-disk event scenes with closed-form answers (the
// validation issue's charts, scene 1 of 3): every overdamped backend over a
// sweep of its accuracy knob, each run against the exact event times and the
// exact state.
//
// Scenes (the physics of tests/integrate/test_events_pair.cpp; its drive
// functions are copied here because tests/ is not linked into validate/).
// Conventions of contact_law.hpp: d = r_i - r_j, n = d / r, t = perp(n),
// f_n = K (1 - r / sigma_ij), w = (v_i - v_j).t - (r/2)(omega_i + omega_j);
// K = b_n = 1, Kt = 1/3, time in b_n sigma_s / K.
//   relax       sigma 1.4 and 1.0 (sigma_ij = 1.2), overlap delta0 = 0.05, both
//               free: delta(t) = delta0 exp(-2 K t / (b_n sigma)). No event;
//               the only scene euler can run (it rejects kinematic drives).
//   pull        the same pair (mu = 0.5), delta0 = 0.02, disk j driven away
//               along -n at u = 0.02: with a = K / (b_n sigma),
//               d delta/dt = -a delta - u,
//               delta(t) = (delta0 + u/a) exp(-a t) - u/a, and the contact
//               breaks at t* = ln(1 + a delta0 / u) / a = 0.7274. Disk i then
//               rests, so r(t) = sigma + u (t - t*) after the break. With
//               mu > 0 the scene is degenerate: the cone mu f_n / Kt shrinks
//               to 0 with the overlap, so a stretch holding roundoff instead
//               of 0 can slip just before the break (an extra event).
//   pull-mu0    the same without friction.
//   touch       sigma 1.0 and 1.4, r0 = 2.95, each disk driven at 0.1 towards
//               the other (v_rel = 0.2): neighbour rebuilds each time a disk
//               has moved skin/2 = 0.15 (t = 1.5, 3, 4.5, 6, 7.5), contact at
//               t* = (r0 - sigma) / v_rel = 8.75, then overlap v_rel (t - t*).
//   slip-spin   two unit disks held at r0 = 0.99 (f_n = 0.01), mu = 0.5, so the
//               cone is xi_c = mu f_n / Kt = 0.015; an imposed slip rate w = +w0
//               (w0 = 0.01) until t_rev = 3, -w0 after. xi = w0 t sticks until
//               t_s = mu f_n / (Kt w0) = 1.5, slides on the cone, re-sticks at
//               t_rev at xi_0 = xi_c (1 - cone_margin) - stretch_margin and
//               slips again at t_rev + (xi_0 + xi_c) / w0 (about 6; the
//               stretch margin is 10 atol, so this time moves with atol: the
//               closed form uses the margin each run had). Here disk i spins.
//   slip-orbit  the same, with disk i carried around j on the circle r = r0
//               instead (a quadrature of a prescribed velocity, so the radial
//               error, and with it f_n and the cone, carries integration error).
//
// Each run goes to a fixed end time and reports every event's time against
// the closed form, one state error at a checkpoint and one at the end, wall
// time per run (the run repeated for about a second: median and fastest
// repetition, from building the DiskSystem to the end time), RHS and root
// evaluations, steps. A run whose events (kinds, in order) differ from the
// expected ones is listed as failed with the reason, and so is one that
// throws; a backend that refuses the scene (ConfigError) is listed as n/a. The SUNDIALS backends run twice,
// with jamode's EventLocator (the default) and with SUNDIALS' root finder
// (sundials_roots = true, docs/ENGINE.md "Event location"). verlet and fire
// are listed as not applicable.
//
// Usage: wp_events [--quick] [--scene NAME] [--csv FILE]
// --quick: atol 1e-6 and 1e-10, dt 0.1 and 0.01, one timed repetition (the
// ctest smoke run, well under a second).
// Figures, not a test (the smoke test only checks the exit code): exit 0 when
// the study ran, whatever the runs gave; 1 if the CSV cannot be written;
// 2 on bad usage.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/integrate/backends.hpp"

using namespace jamode;

namespace {

// ------------------------------------------------------------- drives and constants
// (copied from tests/integrate/test_events_pair.cpp)

constexpr double kRelaxAngle = 0.3;  // line of centres tilted so no component is special
constexpr double kRelaxSigma = 1.2;
constexpr double kPullSpeed = 0.02;  // u
Vec2 relax_normal() { return {std::cos(kRelaxAngle), std::sin(kRelaxAngle)}; }
Vec2 pull_away(double /*t*/) { return -kPullSpeed * relax_normal(); }

constexpr double kApproachSpeed = 0.1;  // each disk, so v_rel = 0.2
constexpr double kApproachAngle = -1.1;
Vec2 approach_normal() { return {std::cos(kApproachAngle), std::sin(kApproachAngle)}; }
Vec2 approach_i(double /*t*/) { return -kApproachSpeed * approach_normal(); }
Vec2 approach_j(double /*t*/) { return kApproachSpeed * approach_normal(); }

constexpr double kSlipR0 = 0.99;
constexpr double kSlipMu = 0.5;
constexpr double kSlipRate = 0.01;  // w0
constexpr double kReverse = 3.0;    // t_rev
double imposed_slip_rate(double t) { return t < kReverse ? kSlipRate : -kSlipRate; }
Vec2 at_rest(double /*t*/) { return {}; }
double spin_i(double t) { return -(2.0 / kSlipR0) * imposed_slip_rate(t); }  // w = -(r/2) omega_i
Vec2 orbit_i(double t) {
  const double phi = (kSlipRate / kSlipR0) * (t < kReverse ? t : 2.0 * kReverse - t);
  return imposed_slip_rate(t) * Vec2{-std::sin(phi), std::cos(phi)};
}

Packing pair_packing(double sigma_i, double sigma_j, Vec2 r_i, Vec2 r_j, double mu) {
  Packing p;
  p.diameters = {sigma_i, sigma_j};
  p.positions = {r_i, r_j};
  p.angles = {0.0, 0.0};
  p.box = Box{10.0, 0.0};  // far from the edges: the minimum image is the plain difference
  p.mu = mu;
  return p;
}

double distance(const DiskSystem& s) {
  const Packing& p = s.packing();
  return norm(p.box.separation(p.positions[0], p.positions[1]));
}
double first_xi(const DiskSystem& s) {
  return s.contacts().empty() ? std::numeric_limits<double>::quiet_NaN() : s.contacts()[0].xi;
}

// ------------------------------------------------------------- scenes

struct ExpectedEvent {
  std::string kind;  // creation, breakage, stick_to_slip, slip_to_stick, rebuild
  double t;
};

/// One observable: `measure` on the system at time t, against `exact`.
struct Probe {
  std::string name;  // empty: none
  double t = 0.0;
  std::function<double(const DiskSystem&)> measure;
  double exact = 0.0;
};

struct ClosedForm {
  std::vector<ExpectedEvent> events;
  Probe check;  // before the end (e.g. the overlap before a break)
  Probe end;    // at t_end
};

struct Scene {
  std::string name;
  Packing packing;
  std::vector<Drive> drives;
  double t_end;
  /// The closed form, given the system options of the run (the re-stick
  /// margin enters the slip scenes' second slip time).
  std::function<ClosedForm(const DiskSystemOptions&)> closed_form;
};

std::vector<Scene> make_scenes() {
  std::vector<Scene> scenes;
  {  // relax
    const double delta0 = 0.05, rate = 2.0 / kRelaxSigma;
    const Vec2 c{5.0, 5.0};
    Scene s{"relax",
            pair_packing(1.4, 1.0, c + 0.5 * (kRelaxSigma - delta0) * relax_normal(),
                         c - 0.5 * (kRelaxSigma - delta0) * relax_normal(), 0.5),
            {}, 4.0, nullptr};
    s.closed_form = [=](const DiskSystemOptions&) {
      auto overlap = [](const DiskSystem& sys) { return kRelaxSigma - distance(sys); };
      return ClosedForm{{},
                        {"delta(1)", 1.0, overlap, delta0 * std::exp(-rate * 1.0)},
                        {"delta(4)", 4.0, overlap, delta0 * std::exp(-rate * 4.0)}};
    };
    scenes.push_back(s);
  }
  for (double mu : {0.5, 0.0}) {  // pull
    const double delta0 = 0.02, a = 1.0 / kRelaxSigma, u = kPullSpeed;
    const double t_break = std::log1p(a * delta0 / u) / a;
    const Vec2 r_j0{5.0, 5.0};
    Scene s{mu > 0 ? "pull" : "pull-mu0",
            pair_packing(1.4, 1.0, r_j0 + (kRelaxSigma - delta0) * relax_normal(), r_j0, mu),
            {Drive{1, &pull_away, nullptr}}, 2.0, nullptr};
    s.closed_form = [=](const DiskSystemOptions&) {
      const double t_check = 0.5 * t_break;
      return ClosedForm{
          {{"breakage", t_break}},
          {"delta(t*/2)", t_check, [](const DiskSystem& sys) { return kRelaxSigma - distance(sys); },
           (delta0 + u / a) * std::exp(-a * t_check) - u / a},
          {"r(2)", 2.0, [](const DiskSystem& sys) { return distance(sys); },
           kRelaxSigma + u * (2.0 - t_break)}};
    };
    scenes.push_back(s);
  }
  {  // touch
    const double r0 = 2.95, sigma = 1.2, v_rel = 2.0 * kApproachSpeed;
    const double t_touch = (r0 - sigma) / v_rel, t_end = t_touch + 0.2;
    const Vec2 r_j0{4.0, 6.0};
    Scene s{"touch", pair_packing(1.0, 1.4, r_j0 + r0 * approach_normal(), r_j0, 0.5),
            {Drive{0, &approach_i, nullptr}, Drive{1, &approach_j, nullptr}}, t_end, nullptr};
    s.closed_form = [=](const DiskSystemOptions& o) {
      ClosedForm c;
      const double every = 0.5 * o.skin / kApproachSpeed;  // 1.5
      for (int k = 1; k * every < t_touch; ++k) c.events.push_back({"rebuild", k * every});
      c.events.push_back({"creation", t_touch});
      auto gap = [](const DiskSystem& sys) { return distance(sys) - 1.2; };
      c.check = {"r-sigma(4)", 4.0, gap, r0 - sigma - v_rel * 4.0};
      c.end = {"r-sigma(t*+0.2)", t_end, gap, -v_rel * (t_end - t_touch)};
      return c;
    };
    scenes.push_back(s);
  }
  for (const char* variant : {"slip-spin", "slip-orbit"}) {
    const Vec2 r_j0{5.0, 5.0};
    const bool spin = !std::strcmp(variant, "slip-spin");
    Scene s{variant, pair_packing(1.0, 1.0, r_j0 + Vec2{kSlipR0, 0.0}, r_j0, kSlipMu),
            spin ? std::vector<Drive>{Drive{0, &at_rest, &spin_i}, Drive{1, &at_rest, nullptr}}
                 : std::vector<Drive>{Drive{0, &orbit_i, nullptr}, Drive{1, &at_rest, nullptr}},
            7.0, nullptr};
    s.closed_form = [](const DiskSystemOptions& o) {
      const double fn = 1.0 - kSlipR0;
      const double cone = kSlipMu * fn / ModelParams{}.k_tangential;  // 0.015
      const double w0 = kSlipRate;
      const double restuck = cone * (1.0 - o.cone_margin) - o.stretch_margin;
      const double t_slip2 = kReverse + (restuck + cone) / w0;
      return ClosedForm{{{"stick_to_slip", cone / w0},
                         {"slip_to_stick", kReverse},
                         {"stick_to_slip", t_slip2}},
                        {"xi(5)", 5.0, first_xi, restuck - w0 * (5.0 - kReverse)},
                        {"xi(7)", 7.0, first_xi, -cone}};
    };
    scenes.push_back(s);
  }
  return scenes;
}

// ------------------------------------------------------------- one run

struct Method {
  std::string backend;  // backend name
  bool sundials_roots;
  std::string knob;     // "atol" or "dt"
  double value;
  std::string label() const { return sundials_roots ? backend + "+sundials-roots" : backend; }
};

struct SeenEvent {
  std::string kind;
  double t;
};

struct Outcome {
  std::string status = "ok";  // ok, failed, n/a
  std::string reason;
  std::vector<SeenEvent> events;
  double check_error = NAN, end_error = NAN;
  SolverStats stats;
  std::string note;  // erk-bdf: whether and when it switched to BDF
};

BackendOptions backend_options(const Method& m) {
  BackendOptions b;
  b.name = m.backend;
  if (m.knob == "atol") b.set_tolerances(m.value, 0.0);
  else b.set_time_step(m.value);
  b.set_sundials_roots(m.sundials_roots);
  return b;
}

DiskSystemOptions system_options(const Scene& scene, const BackendOptions& b) {
  DiskSystemOptions base;
  base.drives = scene.drives;
  return system_options_for(b, base);
}

void append_kinds(const EventCounts& before, const EventCounts& after, double t,
                  std::vector<SeenEvent>& out) {
  auto add = [&](std::int64_t n, const char* kind) {
    for (std::int64_t k = 0; k < n; ++k) out.push_back({kind, t});
  };
  add(after.creation - before.creation, "creation");
  add(after.breakage - before.breakage, "breakage");
  add(after.stick_to_slip - before.stick_to_slip, "stick_to_slip");
  add(after.slip_to_stick - before.slip_to_stick, "slip_to_stick");
  add(after.neighbour_rebuilds - before.neighbour_rebuilds, "rebuild");
  add(after.chatter_holds - before.chatter_holds, "hold");
}

constexpr long kMaxCalls = 2'000'000;  // advance() calls per run before it counts as stuck

/// What one (scene, method) pair needs; built once, outside the timed runs
/// (as minimize() gets its factory once per protocol).
struct Setup {
  const Scene& scene;
  DiskSystemOptions system;
  IntegratorFactory factory;
  ClosedForm exact;
};

/// One full run from t = 0 to the scene's end: the system built, the
/// integrator made and initialised, then advanced. `record` false skips the
/// bookkeeping that the timing repetitions do not need (they repeat the
/// recorded run, which is deterministic).
Outcome run_once(const Setup& setup, bool record) {
  Outcome out;
  const Scene& scene = setup.scene;
  const ClosedForm& exact = setup.exact;
  DiskSystem system(scene.packing, ModelParams{}, setup.system);
  std::unique_ptr<Integrator> integrator = setup.factory();
  integrator->initialize(system, 0.0);
  // From the backend's statistics: fixed-step backends count their contact
  // updates there without stopping at them.
  EventCounts before = integrator->stats().events;
  long calls = 0;
  for (const Probe* probe : {&exact.check, &exact.end}) {
    const double t_stop = probe->name.empty() ? (probe == &exact.end ? scene.t_end : -1.0) : probe->t;
    while (integrator->time() < t_stop) {
      const AdvanceResult a = integrator->advance(t_stop);
      if (++calls > kMaxCalls) {
        out.status = "failed";
        out.reason = "more than " + std::to_string(kMaxCalls) + " advance() calls";
        out.stats = integrator->stats();
        return out;
      }
      if (record) {
        const EventCounts now = integrator->stats().events;
        append_kinds(before, now, a.t, out.events);
        before = now;
      }
      if (a.status == AdvanceStatus::limit) break;
    }
    if (record && !probe->name.empty()) {
      const double error = probe->measure(system) - probe->exact;
      (probe == &exact.check ? out.check_error : out.end_error) = error;
    }
  }
  out.stats = integrator->stats();
  if (record) {
    if (const auto* hybrid = dynamic_cast<const HybridIntegrator*>(integrator.get())) {
      char buf[96];
      if (hybrid->switched())
        std::snprintf(buf, sizeof buf, "to BDF at t=%.4g (%s)", hybrid->switch_time(),
                      hybrid->switch_reason().c_str());
      else
        std::snprintf(buf, sizeof buf, "stayed on ERK");
      out.note = buf;
    }
  }
  return out;
}

std::string event_list(const std::vector<SeenEvent>& seen) {
  std::string s;
  char buf[64];
  for (const SeenEvent& e : seen) {
    std::snprintf(buf, sizeof buf, "%s%s@%.10g", s.empty() ? "" : " ", e.kind.c_str(), e.t);
    s += buf;
  }
  return s.empty() ? "none" : s;
}
std::string event_list(const std::vector<ExpectedEvent>& expected) {
  std::vector<SeenEvent> seen;
  for (const ExpectedEvent& e : expected) seen.push_back({e.kind, e.t});
  return event_list(seen);
}

/// Checks the events against the closed form: the same kinds in the same
/// order, nothing more. Returns each expected event's time error, matched to
/// the next seen event of its kind (so a failed run with an extra event still
/// has errors to plot); empty if some expected event was never seen.
std::vector<double> judge(const ClosedForm& exact, Outcome& out) {
  std::vector<double> errors;
  std::size_t next = 0;
  for (const ExpectedEvent& e : exact.events) {
    while (next < out.events.size() && out.events[next].kind != e.kind) ++next;
    if (next == out.events.size()) {
      errors.clear();
      break;
    }
    errors.push_back(out.events[next++].t - e.t);
  }
  if (out.status != "ok") return errors;
  bool same = out.events.size() == exact.events.size();
  for (std::size_t k = 0; same && k < out.events.size(); ++k)
    same = out.events[k].kind == exact.events[k].kind;
  if (!same) {
    out.status = "failed";
    out.reason = "events " + event_list(out.events) + "; expected " + event_list(exact.events);
  }
  return errors;
}

struct Timing {
  double median = 0.0;      // seconds per run
  double fastest = 0.0;     // the quickest repetition (least disturbed by other jobs)
  double rel_spread = 0.0;  // (p75 - p25) / (2 median)
  int reps = 0;
};

/// Wall time per run: the run repeated until `min_seconds` have passed and at
/// least `min_reps` times; median, fastest and interquartile spread of the
/// repetitions. On a shared machine other jobs only add time, so the
/// fastest repetition is the better estimate of the cost and the median an
/// upper bound; the spread flags runs that were disturbed.
Timing time_runs(const Setup& setup, double min_seconds, int min_reps) {
  std::vector<double> t;
  double total = 0.0;
  while ((total < min_seconds || static_cast<int>(t.size()) < min_reps) && t.size() < 100000) {
    const auto start = std::chrono::steady_clock::now();
    run_once(setup, false);
    const double dt =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    t.push_back(dt);
    total += dt;
  }
  std::sort(t.begin(), t.end());
  auto quantile = [&](double q) { return t[static_cast<std::size_t>(q * static_cast<double>(t.size() - 1) + 0.5)]; };
  Timing r;
  r.reps = static_cast<int>(t.size());
  r.median = quantile(0.5);
  r.fastest = t.front();
  r.rel_spread = r.median > 0 ? (quantile(0.75) - quantile(0.25)) / (2.0 * r.median) : 0.0;
  return r;
}

std::string csv_quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string only_scene;
  const char* csv_path = nullptr;
  std::vector<Scene> scenes = make_scenes();
  std::string names;
  for (const Scene& s : scenes) names += (names.empty() ? "" : "|") + s.name;
  auto usage = [&] {
    std::fprintf(stderr, "usage: wp_events [--quick] [--scene %s] [--csv FILE]\n", names.c_str());
    return 2;
  };
  for (int k = 1; k < argc; ++k) {
    const bool has_value = k + 1 < argc;
    if (!std::strcmp(argv[k], "--quick")) quick = true;
    else if (!std::strcmp(argv[k], "--csv") && has_value) csv_path = argv[++k];
    else if (!std::strcmp(argv[k], "--scene") && has_value) only_scene = argv[++k];
    else return usage();
  }
  if (!only_scene.empty()) {
    scenes.erase(std::remove_if(scenes.begin(), scenes.end(),
                                [&](const Scene& s) { return s.name != only_scene; }),
                 scenes.end());
    if (scenes.empty()) return usage();
  }
  FILE* csv = csv_path ? std::fopen(csv_path, "w") : nullptr;
  if (csv_path && !csv) {
    std::fprintf(stderr, "wp_events: cannot write %s\n", csv_path);
    return 1;
  }

  const std::vector<double> atols =
      quick ? std::vector<double>{1e-6, 1e-10} : std::vector<double>{1e-6, 1e-8, 1e-10, 1e-12};
  const std::vector<double> dts =
      quick ? std::vector<double>{0.1, 0.01} : std::vector<double>{0.1, 0.03, 0.01, 0.003, 0.001};
  // Timing: about a second of repetitions per run (a few percent spread on an
  // idle core); the quick run times one repetition.
  const double min_seconds = quick ? 0.0 : 1.0;
  const int min_reps = quick ? 1 : 5;
  std::vector<Method> methods;
  for (bool sundials : {false, true})
    for (const char* name : {"arkode-erk", "arkode-dirk", "cvode-bdf", "erk-bdf"})
      for (double atol : atols) methods.push_back({name, sundials, "atol", atol});
  for (double dt : dts) methods.push_back({"euler", false, "dt", dt});
  const char* not_applicable[][2] = {
      {"verlet", "integrates the inertial model (m dv/dt = F - b_n v) with contacts updated each "
                 "step, not the overdamped ODE of these closed forms; no event location"},
      {"fire", "a minimizer (FIRE 2.0), not the dynamics: no trajectory to compare"}};

  if (csv)
    std::fprintf(csv,
                 "scene,method,backend,locator,knob,value,status,reason,events,expected_events,"
                 "event_kinds,event_times,event_errors,max_abs_event_error,check_quantity,check_t,"
                 "check_error,end_quantity,end_t,end_error,wall_s,wall_min_s,wall_rel_spread,reps,rhs,roots,"
                 "steps,failed_steps,jac,lin_setups,restarts,resizes,stretch_margin,note\n");
  std::printf("%-10s %-26s %-8s %-7s %3s %10s %11s %11s %9s %9s %5s %6s %7s %7s %6s %s\n",
              "scene", "method", "setting", "status", "ev", "max|dt_ev|", "check_err", "end_err",
              "wall_ms", "min_ms", "+-%", "reps", "RHS", "roots", "steps", "note");
  int failed = 0, ran = 0;
  for (const Scene& scene : scenes) {
    for (const Method& m : methods) {
      const BackendOptions b = backend_options(m);
      const DiskSystemOptions sys = system_options(scene, b);
      const ClosedForm exact = scene.closed_form(sys);
      Outcome out;
      Timing timing;
      std::vector<double> errors;  // event-time errors, in the closed form's order
      try {
        const Setup setup{scene, sys, make_integrator_factory(b), exact};
        out = run_once(setup, true);
        errors = judge(exact, out);
        // Failed runs that reached the end are timed too: they are plotted.
        if (out.reason.empty() || out.reason.rfind("events ", 0) == 0)
          timing = time_runs(setup, min_seconds, min_reps);
      } catch (const ConfigError& e) {
        out = Outcome{};
        out.status = "n/a";  // the backend refuses the scene (euler: drives)
        out.reason = e.what();
      } catch (const std::exception& e) {
        out.status = "failed";
        out.reason = e.what();
      }
      if (out.status == "ok") ++ran;
      if (out.status == "failed") ++failed;
      double max_error = errors.empty() ? NAN : 0.0;
      for (double e : errors) max_error = std::max(max_error, std::fabs(e));
      const SolverStats& s = out.stats;
      char setting[32];
      std::snprintf(setting, sizeof setting, "%s=%g", m.knob.c_str(), m.value);
      if (out.status == "n/a") {
        std::printf("%-10s %-26s %-8s %-7s\n", scene.name.c_str(), m.label().c_str(), setting,
                    out.status.c_str());
      } else {
        std::printf("%-10s %-26s %-8s %-7s %3zu %10.2e %11.2e %11.2e %9.4f %9.4f %5.1f %6d %7lld "
                    "%7lld %6lld %s\n",
                    scene.name.c_str(), m.label().c_str(), setting, out.status.c_str(),
                    out.events.size(), max_error, out.check_error, out.end_error,
                    1e3 * timing.median, 1e3 * timing.fastest, 100 * timing.rel_spread, timing.reps,
                    static_cast<long long>(s.rhs_evals), static_cast<long long>(s.root_evals),
                    static_cast<long long>(s.steps), out.note.c_str());
      }
      if (!out.reason.empty()) std::printf("    %s: %s\n", out.status.c_str(), out.reason.c_str());
      std::fflush(stdout);
      if (csv) {
        std::string kinds, times, errs;
        char buf[40];
        for (std::size_t k = 0; k < out.events.size(); ++k) {
          kinds += (k ? ";" : "") + out.events[k].kind;
          std::snprintf(buf, sizeof buf, "%s%.17g", k ? ";" : "", out.events[k].t);
          times += buf;
        }
        for (std::size_t k = 0; k < errors.size(); ++k) {
          std::snprintf(buf, sizeof buf, "%s%.3e", k ? ";" : "", errors[k]);
          errs += buf;
        }
        std::fprintf(csv,
                     "%s,%s,%s,%s,%s,%g,%s,%s,%zu,%zu,%s,%s,%s,%.3e,%s,%g,%.3e,%s,%g,%.3e,%.6e,%.6e,"
                     "%.3f,%d,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%lld,%g,%s\n",
                     scene.name.c_str(), m.label().c_str(), m.backend.c_str(),
                     m.backend == "euler" ? "none" : (m.sundials_roots ? "sundials" : "jamode"),
                     m.knob.c_str(), m.value, out.status.c_str(), csv_quote(out.reason).c_str(),
                     out.events.size(), exact.events.size(), kinds.c_str(), times.c_str(),
                     errs.c_str(), max_error, exact.check.name.c_str(), exact.check.t,
                     out.check_error, exact.end.name.c_str(), exact.end.t, out.end_error,
                     timing.median, timing.fastest, timing.rel_spread, timing.reps,
                     static_cast<long long>(s.rhs_evals), static_cast<long long>(s.root_evals),
                     static_cast<long long>(s.steps), static_cast<long long>(s.failed_steps),
                     static_cast<long long>(s.jac_evals), static_cast<long long>(s.lin_setups),
                     static_cast<long long>(s.restarts), static_cast<long long>(s.resizes),
                     sys.stretch_margin, csv_quote(out.note).c_str());
        std::fflush(csv);
      }
    }
    for (const auto& na : not_applicable) {
      std::printf("%-10s %-26s %-8s %-7s\n    n/a: %s\n", scene.name.c_str(), na[0], "-", "n/a",
                  na[1]);
      if (csv)
        std::fprintf(csv, "%s,%s,%s,none,-,nan,n/a,%s,0,0,,,,nan,,nan,nan,,nan,nan,nan,nan,nan,0,0,0,"
                          "0,0,0,0,0,0,nan,\"\"\n",
                     scene.name.c_str(), na[0], na[0], csv_quote(na[1]).c_str());
    }
  }
  std::printf("# %d runs ok, %d failed (listed above with the reason)\n", ran, failed);
  if (csv) std::fclose(csv);
  return 0;
}
