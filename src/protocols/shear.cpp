#include "jamode/protocols/shear.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <optional>
#include <sstream>
#include <variant>
#include <vector>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/geometry/affine.hpp"

namespace jamode {

void shear_packing(Packing& packing, double dgamma) {
  affine_shear(packing.box, packing.positions, dgamma);
}

void ShearOptions::validate() const {
  compression.validate();
  std::ostringstream msg;
  const bool absolute = !std::isnan(phi_t);
  const bool offset = !std::isnan(phi_t_offset);
  if (absolute == offset)
    msg << "shear: give exactly one of phi_t and phi_t_offset";
  else if (absolute && !(phi_t > compression.start.phi && phi_t < compression.phi_max))
    msg << "shear.phi_t must lie in (phi0, phi_max) = (" << compression.start.phi << ", "
        << compression.phi_max << ") (got " << phi_t << ")";
  else if (offset && !(phi_t_offset > 0 && phi_t_offset < 0.5))
    msg << "shear.phi_t_offset must lie in (0, 0.5) (got " << phi_t_offset << ")";
  else if (!std::isnan(phi_J_known) && !(phi_J_known > 0 && phi_J_known < 1))
    msg << "shear.phi_J_known must lie in (0, 1) (got " << phi_J_known << ")";
  else if (!(dgamma > 0 && dgamma < 0.1))
    msg << "shear.dgamma must lie in (0, 0.1) (got " << dgamma << ")";
  else if (!(gamma_max > 0 && std::isfinite(gamma_max)))
    msg << "shear.gamma_max must be finite and > 0 (got " << gamma_max << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

namespace {

using RunObserver = std::function<void(const BisectionResult<Packing>&, const SolverStats&)>;

/// The shear stage from `from` (a fresh start, or a resumed run) up to
/// `gamma_limit`; `result` comes in with the statistics already spent on the
/// stage, and `observer` sees the run and them after every accepted trial.
ProtocolResult shear_run(BisectionResult<Packing> from, double gamma_limit,
                         const ShearOptions& options, const Relaxer& relaxer,
                         const JammingOptions& jamming, ProtocolResult result,
                         const RunObserver& observer = {}) {
  result.protocol = "shear";
  result.rule = relaxer.minimizer.rule;
  const BisectionOptions b =
      jamming.bisection(BisectionGoal::jam, from.step, gamma_limit, options.dgamma);
  auto trial = [&](const Packing& accepted, double, double step) {
    return relax_trial(
        accepted, [&](Packing& p) { shear_packing(p, step); }, relaxer, result.stats);
  };
  auto on_accept = [&](const BisectionResult<Packing>& run) {
    if (observer) observer(run, result.stats);
  };
  BisectionResult<Packing> s = resume_bisection(std::move(from), trial, b, on_accept);
  result.counts += s.counts;
  result.packing = std::move(s.state);
  result.energy_per_disk = s.energy_per_disk;
  result.phi_J = packing_fraction(result.packing);
  result.reason = s.reason;
  switch (s.stop) {
    case BisectionStop::jammed:
      result.gamma_J = result.packing.box.gamma;
      certify_into(result, relaxer, jamming);
      break;
    case BisectionStop::limit: {
      std::ostringstream why;
      why << "reached gamma_max = " << options.gamma_max << " unjammed";
      result.status = ProtocolStatus::unjammed;
      result.reason = why.str();
      result.phi_J = ProtocolResult::nan;
      break;
    }
    default:
      result.status = ProtocolStatus::failed;
      result.reason = "shear: " + s.reason;
      result.phi_J = ProtocolResult::nan;
      break;
  }
  return result;
}

/// At most `most` (>= 2) of the window's states, evenly spaced, the first and
/// the last always among them: what a checkpoint keeps of a long window (a
/// compression whose step has been halved many times accepts thousands of
/// states within phi_t_offset). The states left out are made again from
/// the one before them when needed (replay_to).
std::vector<BisectionResult<Packing>> thinned(const std::deque<BisectionResult<Packing>>& window,
                                              std::size_t most) {
  most = std::max<std::size_t>(most, 2);
  if (window.size() <= most) return {window.begin(), window.end()};
  std::vector<BisectionResult<Packing>> kept;
  kept.reserve(most);
  for (std::size_t k = 0; k < most; ++k)
    kept.push_back(window[k * (window.size() - 1) / (most - 1)]);
  return kept;
}

/// The last accepted state at or below phi_t of the compression run that
/// went on from `from` (an accepted state of it, at or below phi_t): the
/// run's trials made again from there, which give the same states to the
/// bit, until one passes phi_t. Their statistics are not counted: the run
/// made them once already.
BisectionResult<Packing> replay_to(BisectionResult<Packing> from, double phi_t, double phi_max,
                                   double max_dphi, const Relaxer& relaxer,
                                   const JammingOptions& jamming) {
  struct Passed {};
  BisectionResult<Packing> last = from;
  SolverStats ignored;
  try {
    resume_compression(std::move(from), max_dphi, phi_max, relaxer, jamming, ignored,
                       [&](const BisectionResult<Packing>& run) {
                         if (run.control > phi_t) throw Passed{};
                         last = run;
                       });
  } catch (const Passed&) {
  }
  return last;
}

using Window = std::deque<BisectionResult<Packing>>;
/// Offers a checkpoint of a shear run in progress: (stage, run, limit, the
/// statistics before the stage, those of the stage, the to_phi_J window).
using Offer = std::function<void(const char*, const BisectionResult<Packing>&, double,
                                 const SolverStats&, const SolverStats&, const Window*)>;

/// Stage to_phi_J of a shear run by offset: the seed's own compression to
/// phi_J from `from` (or from the checkpoint `resumed`, at this stage), or
/// with options.phi_J_known only up to its first accepted state past
/// phi_J_known - offset. Only accepted states within phi_t_offset of the
/// current phi can be the last one at or below phi_t = phi_J - offset (phi_J
/// is at least the current phi), so a short window of them is kept. Sets
/// pre.phi_J_compression, pre.phi_t and pre.counts, and returns that last state; or a
/// failed result (pre, with its status and reason) when the compression did
/// not jam, jammed elsewhere than a known phi_J, or phi_t is not above phi0.
std::variant<BisectionResult<Packing>, ProtocolResult> compress_to_phi_J(
    BisectionResult<Packing> from, ProtocolCheckpoint* resumed, const ShearOptions& options,
    const Relaxer& relaxer, const JammingOptions& jamming, ProtocolResult& pre,
    const Offer& offer) {
  const double offset = options.phi_t_offset;
  Window window;
  if (resumed)
    window.assign(resumed->window.begin(), resumed->window.end());
  else
    window.push_back(from);
  // A known phi_J: the run stops at its first accepted state past phi_t.
  const bool known = !std::isnan(options.phi_J_known);
  const double phi_t_known = options.phi_J_known - offset;
  struct PassedPhiT {};
  BisectionCounts counts_at_stop;
  auto observer = [&](const BisectionResult<Packing>& run) {
    window.push_back(run);
    while (window.size() >= 2 && window[1].control <= run.control - offset) window.pop_front();
    offer("to_phi_J", run, options.compression.phi_max, {}, pre.stats, &window);
    if (known && run.control > phi_t_known) {
      counts_at_stop = run.counts;
      throw PassedPhiT{};
    }
  };
  // The energies of the window's states are recomputed when resuming from one.
  BisectionResult<Packing> cj;
  bool passed = false;
  try {
    cj = resumed ? resume_compression(std::move(resumed->run), options.compression.dphi,
                                      resumed->limit, relaxer, jamming, pre.stats, observer)
                 : compress_with_bisection(from.state, from.energy_per_disk, from.step,
                                           options.compression.dphi,
                                           options.compression.phi_max, relaxer, jamming,
                                           pre.stats, observer);
  } catch (const PassedPhiT&) {
    passed = true;
  }
  if (passed) {
    pre.counts += counts_at_stop;
    pre.phi_J_compression = options.phi_J_known;
  } else {
    pre.counts += cj.counts;
  }
  if (!passed && cj.stop == BisectionStop::jammed && known &&
      packing_fraction(cj.state) != options.phi_J_known) {
    std::ostringstream why;
    why.precision(17);
    why << "the known compression phi_J " << options.phi_J_known
        << " is not this run's: it jammed at " << packing_fraction(cj.state)
        << " (the file of phi_J values was made with other options)";
    pre.status = ProtocolStatus::failed;
    pre.reason = why.str();
    pre.packing = std::move(cj.state);
    pre.energy_per_disk = cj.energy_per_disk;
    return std::move(pre);
  }
  if (!passed && cj.stop != BisectionStop::jammed) {
    pre.status = ProtocolStatus::failed;
    pre.packing = std::move(cj.state);
    pre.energy_per_disk = cj.energy_per_disk;
    pre.reason = "compression to phi_J: " + (cj.stop == BisectionStop::limit
                                                  ? std::string("reached phi_max unjammed")
                                                  : cj.reason);
    return std::move(pre);
  }
  if (!passed) pre.phi_J_compression = packing_fraction(cj.state);
  const double phi_t = pre.phi_J_compression - offset;
  if (!(phi_t > options.compression.start.phi)) {
    std::ostringstream why;
    why << "phi_t = phi_J - phi_t_offset = " << phi_t << " is not above phi0 = "
        << options.compression.start.phi;
    pre.status = ProtocolStatus::failed;
    pre.reason = why.str();
    pre.packing = passed ? window.back().state : std::move(cj.state);
    return std::move(pre);
  }
  while (window.size() >= 2 && window[1].control <= phi_t) window.pop_front();
  // The next accepted state after the front, as far as the window knows; a
  // gap before it (a window thinned in a checkpoint) may hide the real last
  // state at or below phi_t, which is then made again.
  // (Stopped past phi_t, the window holds the state that passed it.)
  const std::int64_t next = window.size() >= 2 ? window[1].counts.accepted : cj.counts.accepted;
  from = window.front().counts.accepted + 1 == next
             ? std::move(window.front())
             : replay_to(std::move(window.front()), phi_t, options.compression.phi_max,
                         options.compression.dphi, relaxer, jamming);
  from.energy_per_disk = measure(from.state, relaxer.model).energy_per_disk;
  pre.phi_t = phi_t;
  return from;
}

}  // namespace

ProtocolResult shear_from(const Packing& start, double start_energy, const ShearOptions& options,
                          const Relaxer& relaxer, const JammingOptions& jamming) {
  return shear_run(bisection_start(start, start.box.gamma, start_energy, options.dgamma),
                   start.box.gamma + options.gamma_max, options, relaxer, jamming, {});
}

ProtocolResult shear_jam(const ShearOptions& options, const Relaxer& relaxer,
                         const JammingOptions& jamming, Checkpointer* checkpoints) {
  options.validate();
  jamming.validate();
  const WallClock clock;
  std::optional<ProtocolCheckpoint> resumed =
      checkpoint_to_resume(checkpoints, "shear", {"to_phi_J", "to_phi_t", "shear"});
  const std::string resumed_stage = resumed ? resumed->stage : std::string();
  const double wall_before = resumed ? resumed->wall_seconds : 0.0;
  auto finish = [&](ProtocolResult r) {
    r.wall_seconds = wall_before + clock.seconds();
    return r;
  };
  ProtocolResult pre;  // what the compression stages contribute
  pre.protocol = "shear";
  pre.rule = relaxer.minimizer.rule;
  double phi_t = options.phi_t;
  const bool by_offset = !std::isnan(options.phi_t_offset);
  if (!std::isnan(options.phi_J_known) && !by_offset)
    throw ConfigError("shear: phi_J_known is for phi_t_offset runs");

  // Offers a checkpoint of the run in progress at `stage`.
  const Offer offer = [&](const char* stage, const BisectionResult<Packing>& run, double limit,
                          const SolverStats& stats_before, const SolverStats& stats,
                          const Window* window) {
    if (!checkpoints || !checkpoints->due()) return;
    ProtocolCheckpoint c;
    c.protocol = "shear";
    c.stage = stage;
    c.run = run;
    c.limit = limit;
    if (window) c.window = thinned(*window, checkpoints->max_window());
    c.counts_before = pre.counts;
    c.stats_before = stats_before;
    c.stats = stats;
    c.phi_t = phi_t;
    c.phi_J_compression = pre.phi_J_compression;
    c.wall_seconds = wall_before + clock.seconds();
    checkpoints->save(c);
  };
  if (resumed_stage == "to_phi_J" && !by_offset)
    throw Error("a checkpoint at stage to_phi_J cannot resume a shear run with an absolute phi_t");
  if (resumed) {
    pre.counts = resumed->counts_before;
    pre.phi_J_compression = resumed->phi_J_compression;
    if (resumed_stage != "to_phi_J") phi_t = resumed->phi_t;
  }

  // The start of the compression to phi_t (stage to_phi_t), unless resumed
  // later than that.
  BisectionResult<Packing> from;
  if (resumed_stage.empty() || resumed_stage == "to_phi_J") {
    if (resumed) {
      pre.stats = resumed->stats;
    } else {
      Packing start;
      try {
        start = generate_packing(options.compression.start);
      } catch (const RsaCapError& e) {
        ProtocolResult failed = rsa_cap_failure(pre.protocol, e, relaxer);
        failed.phi_t = options.phi_t;  // NaN with phi_t_offset: the seed's phi_J is unknown
        return finish(std::move(failed));
      }
      const double phi0 = packing_fraction(start);
      const double e0 = measure(start, relaxer.model).energy_per_disk;
      from = bisection_start(std::move(start), phi0, e0, options.compression.dphi);
    }
  }

  // Stage to_phi_J (by offset): the seed's own phi_J, and the accepted state
  // the compression to phi_t = phi_J - offset starts from.
  if (by_offset && (resumed_stage.empty() || resumed_stage == "to_phi_J")) {
    auto stage = compress_to_phi_J(std::move(from), resumed ? &*resumed : nullptr, options,
                                   relaxer, jamming, pre, offer);
    if (auto* failed = std::get_if<ProtocolResult>(&stage)) return finish(std::move(*failed));
    from = std::move(std::get<BisectionResult<Packing>>(stage));
    phi_t = pre.phi_t;
  }
  pre.phi_t = phi_t;

  BisectionResult<Packing> c;
  if (resumed_stage != "shear") {
    auto observer = [&](const BisectionResult<Packing>& run) {
      offer("to_phi_t", run, phi_t, {}, pre.stats, nullptr);
    };
    if (resumed_stage == "to_phi_t") {
      pre.stats = resumed->stats;
      c = resume_compression(std::move(resumed->run), options.compression.dphi, resumed->limit,
                             relaxer, jamming, pre.stats, observer);
    } else {
      // A fresh run from the state: its control is the state's own phi.
      c = compress_with_bisection(from.state, from.energy_per_disk, from.step,
                                  options.compression.dphi, phi_t, relaxer, jamming, pre.stats,
                                  observer);
    }
    pre.counts += c.counts;
    if (c.stop == BisectionStop::jammed) {
      pre.packing = std::move(c.state);
      pre.energy_per_disk = c.energy_per_disk;
      pre.phi_J = packing_fraction(pre.packing);
      pre.gamma_J = pre.packing.box.gamma;
      pre.reason = "the seed jammed at phi_J below phi_t";
      certify_into(pre, relaxer, jamming, ProtocolStatus::jammed_before_phi_t);
      return finish(std::move(pre));
    }
    if (c.stop != BisectionStop::limit) {
      pre.status = ProtocolStatus::failed;
      pre.packing = std::move(c.state);
      pre.energy_per_disk = c.energy_per_disk;
      pre.reason = "compression to phi_t: " + c.reason;
      return finish(std::move(pre));
    }
  }

  ProtocolResult shear_stats;  // the shear stage's statistics so far
  BisectionResult<Packing> shear_start;
  double gamma_limit = 0.0;
  if (resumed_stage == "shear") {
    pre.stats = resumed->stats_before;
    shear_stats.stats = resumed->stats;
    shear_start = std::move(resumed->run);
    gamma_limit = resumed->limit;
  } else {
    const double gamma0 = c.state.box.gamma;
    gamma_limit = gamma0 + options.gamma_max;
    shear_start = bisection_start(std::move(c.state), gamma0, c.energy_per_disk, options.dgamma);
  }
  auto observer = [&](const BisectionResult<Packing>& run, const SolverStats& stats) {
    offer("shear", run, gamma_limit, pre.stats, stats, nullptr);
  };
  ProtocolResult r = shear_run(std::move(shear_start), gamma_limit, options, relaxer, jamming,
                               std::move(shear_stats), observer);
  r.phi_t = pre.phi_t;
  r.phi_J_compression = pre.phi_J_compression;
  r.stats += pre.stats;
  r.counts.minimizations += pre.counts.minimizations;
  r.counts.halvings += pre.counts.halvings;
  r.counts.accepted_steps += pre.counts.accepted_steps;
  return finish(std::move(r));
}

}  // namespace jamode
