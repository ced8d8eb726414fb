#include "jamode/protocols/shear.hpp"

#include <cmath>
#include <deque>
#include <sstream>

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
  else if (!(dgamma > 0 && dgamma < 0.1))
    msg << "shear.dgamma must lie in (0, 0.1) (got " << dgamma << ")";
  else if (!(gamma_max > 0 && std::isfinite(gamma_max)))
    msg << "shear.gamma_max must be finite and > 0 (got " << gamma_max << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

ProtocolResult shear_from(const Packing& start, double start_energy, const ShearOptions& options,
                          const Relaxer& relaxer, const JammingOptions& jamming) {
  ProtocolResult result;
  result.protocol = "shear";
  result.rule = relaxer.minimizer.rule;
  const BisectionOptions b =
      jamming.bisection(BisectionGoal::jam, options.dgamma, start.box.gamma + options.gamma_max);
  auto trial = [&](const Packing& accepted, double, double step) {
    return relax_trial(
        accepted, [&](Packing& p) { shear_packing(p, step); }, relaxer, result.stats);
  };
  BisectionResult<Packing> s =
      advance_with_bisection(start, start.box.gamma, start_energy, trial, b);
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

namespace {

/// An accepted state of a compression run, from which it can be resumed.
struct Checkpoint {
  Packing packing;
  double phi;
  double dphi;
  double energy_per_disk;
};

}  // namespace

ProtocolResult shear_jam(const ShearOptions& options, const Relaxer& relaxer,
                         const JammingOptions& jamming) {
  options.validate();
  jamming.validate();
  const WallClock clock;
  auto finish = [&](ProtocolResult r) {
    r.wall_seconds = clock.seconds();
    return r;
  };
  ProtocolResult pre;  // what the compression stage contributes
  pre.protocol = "shear";
  pre.rule = relaxer.minimizer.rule;

  Packing start;
  try {
    start = generate_packing(options.compression.start);
  } catch (const RsaCapError& e) {
    ProtocolResult failed = rsa_cap_failure(pre.protocol, e, relaxer);
    failed.phi_t = options.phi_t;  // NaN with phi_t_offset: the seed's phi_J is unknown
    return finish(std::move(failed));
  }
  Checkpoint from{start, packing_fraction(start), options.compression.dphi,
                  measure(start, relaxer.model).energy_per_disk};
  double phi_t = options.phi_t;

  if (!std::isnan(options.phi_t_offset)) {
    // The seed's own compression phi_J. Only accepted states within
    // phi_t_offset of the current phi can be the last one at or below
    // phi_t = phi_J - offset (phi_J is at least the current phi), so a short
    // window of checkpoints is kept.
    std::deque<Checkpoint> window{from};
    const double offset = options.phi_t_offset;
    auto observer = [&](const Packing& p, double phi, double dphi) {
      window.push_back(Checkpoint{p, phi, dphi, 0.0});
      while (window.size() >= 2 && window[1].phi <= phi - offset) window.pop_front();
    };
    // The energies of the checkpoints are those the bisection saw; the
    // observer does not get them, so they are recomputed when resuming.
    BisectionResult<Packing> cj = compress_with_bisection(
        start, from.energy_per_disk, options.compression.dphi, options.compression.phi_max,
        relaxer, jamming, pre.stats, observer);
    pre.counts += cj.counts;
    if (cj.stop != BisectionStop::jammed) {
      pre.status = ProtocolStatus::failed;
      pre.packing = std::move(cj.state);
      pre.energy_per_disk = cj.energy_per_disk;
      pre.reason = "compression to phi_J: " + (cj.stop == BisectionStop::limit
                                                    ? std::string("reached phi_max unjammed")
                                                    : cj.reason);
      return finish(std::move(pre));
    }
    pre.phi_J_compression = packing_fraction(cj.state);
    phi_t = pre.phi_J_compression - offset;
    if (!(phi_t > options.compression.start.phi)) {
      std::ostringstream why;
      why << "phi_t = phi_J - phi_t_offset = " << phi_t << " is not above phi0 = "
          << options.compression.start.phi;
      pre.status = ProtocolStatus::failed;
      pre.reason = why.str();
      pre.packing = std::move(cj.state);
      return finish(std::move(pre));
    }
    while (window.size() >= 2 && window[1].phi <= phi_t) window.pop_front();
    from = std::move(window.front());
    from.energy_per_disk = measure(from.packing, relaxer.model).energy_per_disk;
  }
  pre.phi_t = phi_t;

  BisectionResult<Packing> c =
      compress_with_bisection(from.packing, from.energy_per_disk, from.dphi, phi_t, relaxer,
                              jamming, pre.stats);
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

  ProtocolResult r = shear_from(c.state, c.energy_per_disk, options, relaxer, jamming);
  r.phi_t = pre.phi_t;
  r.phi_J_compression = pre.phi_J_compression;
  r.stats += pre.stats;
  r.counts.minimizations += pre.counts.minimizations;
  r.counts.halvings += pre.counts.halvings;
  r.counts.accepted_steps += pre.counts.accepted_steps;
  return finish(std::move(r));
}

}  // namespace jamode
