#include "jamode/protocols/compression.hpp"

#include <cmath>
#include <sstream>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/geometry/affine.hpp"

namespace jamode {

void compress_to(Packing& packing, double phi_target) {
  if (!(phi_target > 0 && phi_target < 1))
    throw ConfigError("compress_to: the target phi must lie in (0, 1) (got " +
                      std::to_string(phi_target) + ")");
  affine_scale(packing.box, packing.positions, std::sqrt(packing_fraction(packing) / phi_target));
}

void CompressionOptions::validate() const {
  start.validate();
  std::ostringstream msg;
  if (start.placement != Placement::rsa)
    msg << "compression.start.placement must be rsa (a start without overlaps)";
  else if (!(dphi > 0 && dphi < 0.1))
    msg << "compression.dphi must lie in (0, 0.1) (got " << dphi << ")";
  else if (!(phi_max > start.phi && phi_max < 1))
    msg << "compression.phi_max must lie in (phi0, 1) (got " << phi_max << " with phi0 "
        << start.phi << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

BisectionResult<Packing> resume_compression(BisectionResult<Packing> from, double max_dphi,
                                            double phi_limit,
                                            const Relaxer& relaxer, const JammingOptions& options,
                                            SolverStats& stats,
                                            const CompressionObserver& observer) {
  const BisectionOptions b =
      options.bisection(BisectionGoal::jam, from.step, phi_limit, max_dphi);
  // The step goes from the control value, not from the packing's measured phi,
  // so that phi follows the control without accumulating roundoff.
  auto trial = [&](const Packing& accepted, double phi, double step) {
    return relax_trial(
        accepted, [&](Packing& p) { compress_to(p, phi + step); }, relaxer, stats);
  };
  auto on_accept = [&](const BisectionResult<Packing>& run) {
    if (observer) observer(run);
  };
  return resume_bisection(std::move(from), trial, b, on_accept);
}

BisectionResult<Packing> compress_with_bisection(const Packing& start, double start_energy,
                                                 double dphi, double max_dphi, double phi_limit,
                                                 const Relaxer& relaxer,
                                                 const JammingOptions& options,
                                                 SolverStats& stats,
                                                 const CompressionObserver& observer) {
  return resume_compression(bisection_start(start, packing_fraction(start), start_energy, dphi),
                            max_dphi, phi_limit, relaxer, options, stats, observer);
}

ProtocolResult compression_jam(const CompressionOptions& options, const Relaxer& relaxer,
                               const JammingOptions& jamming, Checkpointer* checkpoints) {
  options.validate();
  jamming.validate();
  const WallClock clock;
  ProtocolResult result;
  result.protocol = "compress";
  result.rule = relaxer.minimizer.rule;
  std::optional<ProtocolCheckpoint> resumed =
      checkpoint_to_resume(checkpoints, result.protocol, {"compress"});
  const double wall_before = resumed ? resumed->wall_seconds : 0.0;
  auto offer = [&](const BisectionResult<Packing>& run) {
    if (!checkpoints || !checkpoints->due()) return;
    ProtocolCheckpoint c;
    c.protocol = result.protocol;
    c.stage = "compress";
    c.run = run;
    c.limit = options.phi_max;
    c.stats = result.stats;
    c.wall_seconds = wall_before + clock.seconds();
    checkpoints->save(c);
  };
  BisectionResult<Packing> b;
  if (resumed) {
    result.stats = resumed->stats;
    b = resume_compression(std::move(resumed->run), options.dphi, resumed->limit, relaxer, jamming,
                           result.stats, offer);
  } else {
    Packing start;
    try {
      start = generate_packing(options.start);
    } catch (const RsaCapError& e) {
      ProtocolResult failed = rsa_cap_failure(result.protocol, e, relaxer);
      failed.wall_seconds = clock.seconds();
      return failed;
    }
    const double start_energy = measure(start, relaxer.model).energy_per_disk;
    b = compress_with_bisection(start, start_energy, options.dphi, options.dphi, options.phi_max,
                                relaxer,
                                jamming, result.stats, offer);
  }
  result.counts += b.counts;
  result.packing = std::move(b.state);
  result.energy_per_disk = b.energy_per_disk;
  result.phi_J = packing_fraction(result.packing);
  result.gamma_J = result.packing.box.gamma;
  result.reason = b.reason;
  switch (b.stop) {
    case BisectionStop::jammed:
      certify_into(result, relaxer, jamming);
      break;
    case BisectionStop::limit: {
      std::ostringstream why;
      why << "reached phi_max = " << options.phi_max << " unjammed";
      result.status = ProtocolStatus::failed;
      result.reason = why.str();
      break;
    }
    default:
      result.status = ProtocolStatus::failed;
      break;
  }
  if (result.status == ProtocolStatus::failed) result.phi_J = ProtocolResult::nan;
  result.wall_seconds = wall_before + clock.seconds();
  return result;
}

}  // namespace jamode
