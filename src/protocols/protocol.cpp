#include "jamode/protocols/protocol.hpp"

#include <sstream>

#include "jamode/analysis/compare.hpp"
#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

const char* to_string(BisectionStop stop) {
  switch (stop) {
    case BisectionStop::jammed:
      return "jammed";
    case BisectionStop::unjammed:
      return "unjammed";
    case BisectionStop::limit:
      return "limit";
    case BisectionStop::failed:
      return "failed";
    case BisectionStop::step_underflow:
      return "step_underflow";
    case BisectionStop::trial_cap:
      return "trial_cap";
  }
  return "unknown";
}

void BisectionOptions::validate(const std::string& prefix) const {
  std::ostringstream msg;
  if (!(u_tol > 0 && std::isfinite(u_tol)))
    msg << prefix << "u_tol must be finite and > 0 (got " << u_tol << ")";
  else if (!(std::isfinite(initial_step) && initial_step != 0.0))
    msg << prefix << "initial_step must be finite and nonzero (got " << initial_step << ")";
  else if (!(min_relative_step > 0 && min_relative_step < 1))
    msg << prefix << "min_relative_step must lie in (0, 1) (got " << min_relative_step << ")";
  else if (std::isnan(limit))
    msg << prefix << "limit must not be NaN";
  else if (!(max_step >= 0 && std::isfinite(max_step)))
    msg << prefix << "max_step must be finite and >= 0 (got " << max_step << ")";
  else if (max_trials < 1)
    msg << prefix << "max_trials must be >= 1 (got " << max_trials << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

Relaxer Relaxer::for_backend(const BackendOptions& backend, const MinimizerOptions& minimizer,
                             const ModelParams& model) {
  minimizer.validate();
  Relaxer r;
  r.model = model;
  r.system_options = system_options_for(backend);
  r.make_integrator = make_integrator_factory(backend);
  r.minimizer = minimizer;
  return r;
}

Relaxer Relaxer::stricter(double factor) const {
  Relaxer r = *this;
  if (minimizer.rule == StopRule::strict)
    r.minimizer.force_tol /= factor;
  else
    r.minimizer.kinetic_tol /= factor;
  return r;
}

void JammingOptions::validate() const {
  std::ostringstream msg;
  if (!(u_tol > 0 && std::isfinite(u_tol)))
    msg << "u_tol must be finite and > 0 (got " << u_tol << ")";
  else if (!(min_relative_step > 0 && min_relative_step < 1))
    msg << "min_relative_step must lie in (0, 1) (got " << min_relative_step << ")";
  else if (max_minimizations < 1)
    msg << "max_minimizations must be >= 1 (got " << max_minimizations << ")";
  else if (!(certify_factor >= 1 && std::isfinite(certify_factor)))
    msg << "certify_factor must be finite and >= 1 (got " << certify_factor << ")";
  else if (!(certify_energy_ratio > 0 && certify_energy_ratio <= 1))
    msg << "certify_energy_ratio must lie in (0, 1] (got " << certify_energy_ratio << ")";
  else if (!(network_resolution >= 0 && network_resolution < 1))
    msg << "network_resolution must lie in [0, 1) (got " << network_resolution << ")";
  if (!msg.str().empty()) throw ConfigError(msg.str());
}

const char* to_string(ProtocolStatus status) {
  switch (status) {
    case ProtocolStatus::jammed_certified:
      return "jammed_certified";
    case ProtocolStatus::jammed_uncertified:
      return "jammed_uncertified";
    case ProtocolStatus::false_jam:
      return "false_jam";
    case ProtocolStatus::unjammed:
      return "unjammed";
    case ProtocolStatus::jammed_before_phi_t:
      return "jammed_before_phi_t";
    case ProtocolStatus::failed:
      return "failed";
  }
  return "unknown";
}

Certification certify(const Packing& jammed, double energy_per_disk, const Relaxer& relaxer,
                      const JammingOptions& options) {
  Certification c;
  const MinimizeResult m = relaxer.stricter(options.certify_factor)(jammed);
  c.done = true;
  c.stats = m.stats;
  c.energy_per_disk = m.residuals.energy_per_disk;
  c.energy_ratio = energy_per_disk > 0 ? c.energy_per_disk / energy_per_disk : 0.0;
  if (!m.ok()) {
    c.failed = true;
    c.reason = std::string("the stricter relaxation failed: ") + to_string(m.status) + ": " +
               m.reason;
    return c;
  }
  c.same_network =
      compare_packings(jammed, m.packing, relaxer.model, options.network_resolution)
          .same_network;
  std::ostringstream why;
  if (c.energy_ratio < options.certify_energy_ratio)
    why << "U/N fell to " << c.energy_ratio << " of its value under the stricter rule";
  if (!c.same_network)
    why << (why.str().empty() ? "" : "; ") << "the non-rattler contact network changed";
  c.reason = why.str();
  c.certified = c.reason.empty();
  return c;
}

void certify_into(ProtocolResult& result, const Relaxer& relaxer, const JammingOptions& options,
                  ProtocolStatus status_if_certified) {
  if (!options.certify) {
    result.status = status_if_certified == ProtocolStatus::jammed_certified
                        ? ProtocolStatus::jammed_uncertified
                        : status_if_certified;
    return;
  }
  result.certification = certify(result.packing, result.energy_per_disk, relaxer, options);
  result.stats += result.certification.stats;
  ++result.counts.minimizations;
  const Certification& c = result.certification;
  if (c.certified) {
    result.status = status_if_certified;
  } else if (c.failed) {
    result.status = ProtocolStatus::failed;
    result.reason = "certification: " + c.reason;
  } else {
    result.status = ProtocolStatus::false_jam;
    result.reason = "certification: " + c.reason;
  }
}

ProtocolResult rsa_cap_failure(const std::string& protocol, const RsaCapError& error,
                               const Relaxer& relaxer) {
  ProtocolResult r;
  r.protocol = protocol;
  r.rule = relaxer.minimizer.rule;
  r.status = ProtocolStatus::failed;
  r.reason = std::string("rsa_cap: ") + error.what();
  r.packing = error.start();
  r.energy_per_disk = measure(r.packing, relaxer.model).energy_per_disk;
  return r;
}

}  // namespace jamode
