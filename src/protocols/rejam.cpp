#include "jamode/protocols/rejam.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"
#include "jamode/geometry/affine.hpp"
#include "jamode/protocols/shear.hpp"

namespace jamode {

void zero_stretches(Packing& packing) {
  for (Contact& c : packing.contacts) {
    c.xi = 0.0;
    c.sliding = false;
  }
}

void zero_nascent_stretches(Packing& packing, const Packing& source) {
  // Both contact lists are sorted by (i, j).
  std::size_t k = 0;
  for (Contact& c : packing.contacts) {
    const auto before = [&](const Contact& s) { return s.i < c.i || (s.i == c.i && s.j < c.j); };
    while (k < source.contacts.size() && before(source.contacts[k])) ++k;
    const bool persists =
        k < source.contacts.size() && source.contacts[k].i == c.i && source.contacts[k].j == c.j;
    if (persists) continue;
    c.xi = 0.0;
    c.sliding = false;
  }
}

double overlap_removal_factor(const Packing& packing) {
  double factor = 1.0;
  for (const Contact& c : packing.contacts) {
    const double r = norm(packing.box.separation(packing.positions[c.i], packing.positions[c.j]));
    const double sigma = packing.mean_diameter(c.i, c.j);
    if (r < sigma) factor = std::max(factor, sigma / r);
  }
  return factor;
}

void ProtocolBOptions::validate() const {
  std::ostringstream msg;
  if (!(delta_gamma > 0 && delta_gamma < 1e-3))
    msg << "B.delta_gamma must lie in (0, 1e-3) (got " << delta_gamma << ")";
  else if (!(max_strain >= delta_gamma && max_strain < 1))
    msg << "B.max_strain must lie in [delta_gamma, 1) (got " << max_strain << ")";
  else if (keep_stretches && reset_nascent_only)
    msg << "B: keep_stretches and reset_nascent_only exclude each other";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

double unjamming_direction(double sigma_hat_xy) { return sigma_hat_xy > 0 ? -1.0 : 1.0; }

namespace {

/// The start of an A or B result from `source`.
ProtocolResult start_result(const char* protocol, const Packing& source, const Relaxer& relaxer,
                            const JammingOptions& jamming) {
  jamming.validate();
  validate_packing(source);
  ProtocolResult r;
  r.protocol = protocol;
  r.rule = relaxer.minimizer.rule;
  return r;
}

/// The common end of A and B: minimize the rejammed start, classify it,
/// certify a jammed one and compare it with its source.
void rejam_and_compare(ProtocolResult& r, const Packing& source, const Packing& rejam_start,
                       const Relaxer& relaxer, const JammingOptions& jamming) {
  MinimizeResult m = relaxer(rejam_start);
  r.stats += m.stats;
  ++r.counts.minimizations;
  r.packing = std::move(m.packing);
  r.energy_per_disk = m.residuals.energy_per_disk;
  if (!m.ok()) {
    r.status = ProtocolStatus::failed;
    r.reason = std::string("rejamming minimization: ") + to_string(m.status) + ": " + m.reason;
    return;
  }
  r.comparison =
      compare_packings(source, r.packing, relaxer.model, jamming.network_resolution);
  r.has_comparison = true;
  if (r.energy_per_disk <= jamming.u_tol) {
    r.status = ProtocolStatus::unjammed;
    r.reason = "U/N <= U_tol after rejamming";
    return;
  }
  r.phi_J = packing_fraction(r.packing);
  r.gamma_J = r.packing.box.gamma;
  r.reason = r.energy_per_disk < 2 * jamming.u_tol ? "rejammed, U_tol < U/N < 2 U_tol"
                                                   : "rejammed, U/N >= 2 U_tol";
  certify_into(r, relaxer, jamming);
}

}  // namespace

ProtocolResult protocol_a(const Packing& source, const Relaxer& relaxer,
                          const JammingOptions& jamming) {
  const WallClock clock;
  ProtocolResult r = start_result("A", source, relaxer, jamming);
  const double phi = packing_fraction(source);
  const double s = overlap_removal_factor(source);
  r.delta = phi - phi / (s * s);

  Packing p = source;
  affine_scale(p.box, p.positions, s);  // decompress by dphi: no overlap remains
  sync_contacts(p);                     // (the largest one lands on r = sigma_ij)
  zero_stretches(p);
  affine_scale(p.box, p.positions, 1.0 / s);  // recompress by the same dphi, one step
  rejam_and_compare(r, source, p, relaxer, jamming);
  r.wall_seconds = clock.seconds();
  return r;
}

ProtocolResult protocol_b(const Packing& source, const ProtocolBOptions& options,
                          const Relaxer& relaxer, const JammingOptions& jamming) {
  options.validate();
  const WallClock clock;
  ProtocolResult r = start_result("B", source, relaxer, jamming);
  const Measurements m0 = measure(source, relaxer.model);
  const double direction = unjamming_direction(m0.sigma_hat_xy);
  const BisectionOptions b =
      jamming.bisection(BisectionGoal::unjam, direction * options.delta_gamma,
                        source.box.gamma + direction * options.max_strain);
  auto trial = [&](const Packing& accepted, double, double step) {
    return relax_trial(
        accepted, [&](Packing& p) { shear_packing(p, step); }, relaxer, r.stats);
  };
  BisectionResult<Packing> u =
      advance_with_bisection(source, source.box.gamma, m0.energy_per_disk, trial, b);
  r.counts += u.counts;
  r.delta = u.state.box.gamma - source.box.gamma;
  if (u.stop != BisectionStop::unjammed) {
    r.status = ProtocolStatus::failed;
    r.packing = std::move(u.state);
    r.energy_per_disk = u.energy_per_disk;
    std::ostringstream why;
    why << "shear unjamming: ";
    if (u.stop == BisectionStop::limit)
      why << "still jammed (U/N " << u.energy_per_disk << ") after max_strain "
          << options.max_strain;
    else
      why << u.reason;
    r.reason = why.str();
    r.wall_seconds = clock.seconds();
    return r;
  }
  Packing p = std::move(u.state);
  if (options.keep_stretches) {
    // the experiment without the reset: every stretch as the unjamming left it
  } else if (options.reset_nascent_only) {
    zero_nascent_stretches(p, source);
  } else {
    zero_stretches(p);
  }
  // Back by the accumulated strain in one step, to the source's gamma.
  shear_packing(p, source.box.gamma - p.box.gamma);
  rejam_and_compare(r, source, p, relaxer, jamming);
  r.wall_seconds = clock.seconds();
  return r;
}

}  // namespace jamode
