// What every jamming protocol shares (SPEC 5, 6): how a packing is minimized,
// the tolerances of the jamming test, certification, and the result of one
// packing.
//
// Protocols never name an integrator: a Relaxer carries the model, the
// DiskSystem options, an integrator factory and the minimizer's options, so
// the same protocol runs on arkode-erk, arkode-dirk, cvode-bdf, verlet or fire.
//
// Certification (SPEC 5): a packing reported jammed is relaxed further under a
// rule 100x stricter than the one that stopped it (strict: force_tol / 100;
// paper: kinetic_tol / 100). It is certified if U/N keeps at least 90% of its
// value and the contact network among non-rattlers is unchanged; otherwise it
// is a false jam. Networks are compared over the contacts whose forces the
// rule resolves: those carrying at most network_resolution <f_n> are left out
// (measured: a disk held by two contacts of 2.8e-6 <f_n>, three times the
// rule's residual bound, left the network under the stricter rule while
// every other force kept 2 digits and U/N kept 99.998%). The reported packing stays the one the protocol's own rule
// stopped (what the protocol produced, and what protocols A and B start
// from); the certification's endpoint is recorded by its U/N and network.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "jamode/analysis/compare.hpp"
#include "jamode/integrate/backends.hpp"
#include "jamode/minimize/minimizer.hpp"
#include "jamode/packing/generate.hpp"
#include "jamode/packing/packing.hpp"
#include "jamode/protocols/bisection.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

/// Everything minimize() needs besides the packing.
struct Relaxer {
  ModelParams model;
  DiskSystemOptions system_options;
  IntegratorFactory make_integrator;
  MinimizerOptions minimizer;

  /// The registry's integrator and DiskSystem options for `backend`.
  static Relaxer for_backend(const BackendOptions& backend, const MinimizerOptions& minimizer,
                             const ModelParams& model = {});
  MinimizeResult operator()(const Packing& packing) const {
    return minimize(packing, model, system_options, make_integrator, minimizer);
  }
  /// The same relaxer with a rule 100x stricter (SPEC 5 certification).
  Relaxer stricter(double factor = 100.0) const;
};

/// Tolerances and caps of the jamming test, shared by every protocol.
struct JammingOptions {
  double u_tol = 1e-16;              ///< jammed: U_tol < U/N < 2 U_tol
  double min_relative_step = 1e-14;  ///< see BisectionOptions
  std::int64_t max_minimizations = 1'000'000;  ///< per bisection run
  bool certify = true;
  double certify_factor = 100.0;     ///< the certification rule is this much stricter
  double certify_energy_ratio = 0.9; ///< U/N must keep this fraction of its value
  /// Networks (certification, A and B) are compared over contacts carrying
  /// more than this fraction of <f_n>: forces the strict rule (balance to
  /// 1e-6 <f_n>) resolves to 1%. See analysis/compare.hpp.
  double network_resolution = 1e-4;
  /// Not SPEC (6.1 never lets the step grow): after each accepted trial the
  /// step doubles back up to the protocol's initial step (BisectionOptions::
  /// max_step). For studies of the step rule; off by default.
  bool regrow_step = false;
  void validate() const;
  /// The stepping loop's options under these tolerances and caps; `max_step`
  /// is the protocol's initial step, which regrow_step lets the step regain.
  BisectionOptions bisection(BisectionGoal goal, double initial_step, double limit,
                             double max_step = 0.0) const {
    BisectionOptions b;
    b.max_step = regrow_step ? std::fabs(max_step) : 0.0;
    b.goal = goal;
    b.u_tol = u_tol;
    b.initial_step = initial_step;
    b.min_relative_step = min_relative_step;
    b.limit = limit;
    b.max_trials = max_minimizations;
    return b;
  }
};

/// Wall time of one protocol run, from construction.
class WallClock {
 public:
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

enum class ProtocolStatus {
  jammed_certified,     ///< jammed, and certification confirmed it
  jammed_uncertified,   ///< jammed; certification was not asked for (--no-certify)
  false_jam,            ///< jammed by the rule, but it unjams or rearranges when relaxed further
  unjammed,             ///< shear reached gamma_max, or A/B ended with U/N < U_tol
  jammed_before_phi_t,  ///< shear: the seed jammed while compressing to phi_t
  failed,               ///< a minimization failed, the step underflowed or a cap was hit
};

const char* to_string(ProtocolStatus status);

struct Certification {
  bool done = false;
  bool failed = false;           ///< the stricter relaxation did not finish (its reason)
  bool certified = false;
  double energy_per_disk = 0.0;  ///< U/N after the stricter relaxation
  double energy_ratio = 0.0;     ///< that over the jammed U/N
  bool same_network = false;
  std::string reason;            ///< why not certified, or the minimizer's failure
  SolverStats stats;
};

struct ProtocolCounts {
  std::int64_t minimizations = 0;
  std::int64_t halvings = 0;
  std::int64_t accepted_steps = 0;
  ProtocolCounts& operator+=(const BisectionCounts& c) {
    minimizations += c.trials;
    halvings += c.halvings;
    accepted_steps += c.accepted;
    return *this;
  }
};

/// The outcome of one packing of one protocol.
struct ProtocolResult {
  std::string protocol;  ///< "compress", "shear", "A", "B"
  ProtocolStatus status = ProtocolStatus::failed;
  std::string reason;    ///< how the run ended, or why it failed
  StopRule rule = StopRule::strict;
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double phi_J = nan;            ///< phi of the jammed packing (CJ: phi_J; SJ: phi_t)
  double gamma_J = nan;          ///< gamma of the jammed packing
  double phi_t = nan;            ///< shear: the target packing fraction
  double phi_J_compression = nan;  ///< shear: the seed's own CJ phi_J, when it was computed
  double energy_per_disk = 0.0;  ///< U/N of `packing`
  ProtocolCounts counts;
  SolverStats stats;             ///< accumulated over every minimization, certification included
  double wall_seconds = 0.0;
  Certification certification;
  Packing packing;               ///< the final packing
  // Protocols A and B only.
  bool has_comparison = false;
  PackingComparison comparison;  ///< source versus result
  double delta = nan;            ///< A: dphi of the decompression; B: accumulated strain
};

/// Certifies `jammed` (U/N `energy_per_disk`, stopped by `relaxer`'s rule).
Certification certify(const Packing& jammed, double energy_per_disk, const Relaxer& relaxer,
                      const JammingOptions& options);

/// Sets `result.status` from `jammed`'s certification (runs it if asked for)
/// and adds its statistics. `status_if_certified` is the status kept when
/// the certification passes (jammed_certified, or jammed_before_phi_t).
void certify_into(ProtocolResult& result, const Relaxer& relaxer, const JammingOptions& options,
                  ProtocolStatus status_if_certified = ProtocolStatus::jammed_certified);

/// A seed whose random sequential addition start could not be made: a
/// failed result (the seed's record, not the run's end) with the reason
/// "rsa_cap: <why>" and the start as far as RSA got.
ProtocolResult rsa_cap_failure(const std::string& protocol, const RsaCapError& error,
                               const Relaxer& relaxer);

/// One bisection trial on a packing: apply `deform` to a copy of `accepted`,
/// minimize it, and account the statistics into `stats`.
template <class Deform>
BisectionTrial<Packing> relax_trial(const Packing& accepted, Deform&& deform,
                                    const Relaxer& relaxer, SolverStats& stats) {
  Packing copy = accepted;
  deform(copy);
  MinimizeResult m = relaxer(copy);
  stats += m.stats;
  BisectionTrial<Packing> t;
  t.ok = m.ok();
  t.reason = t.ok ? std::string() : std::string(to_string(m.status)) + ": " + m.reason;
  t.energy_per_disk = m.residuals.energy_per_disk;
  t.state = std::move(m.packing);
  return t;
}

}  // namespace jamode
