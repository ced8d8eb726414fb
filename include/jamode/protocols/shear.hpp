// Simple shear at fixed phi (SPEC 6.2, shear jamming "SJ").
//
// A seed is first compressed (protocol 1, the same stepping and bisection)
// to a target phi_t below its jamming point, the last step clipped to land on
// phi_t exactly. phi_t is given absolutely, or as an offset below the seed's
// own compression phi_J (the paper's Fig. 3 series); then the compression
// run to phi_J is done first on the same seed, and the run to phi_t resumes
// from its last accepted state at or below phi_t (the path is deterministic,
// so this is the same as compressing afresh, without doing it twice).
// Then affine strain steps dgamma, x_i += dgamma (y_i - L/2), each followed
// by a minimization and the same bisection, until jammed at gamma_J. A run
// reaching gamma_max unjammed is reported as unjammed, never dropped; a seed
// that jams before reaching phi_t is reported as jammed_before_phi_t with its
// phi_J.
#pragma once

#include <limits>

#include "jamode/protocols/compression.hpp"

namespace jamode {

/// The affine simple-shear step dgamma (x_i += dgamma (y_i - L/2)).
void shear_packing(Packing& packing, double dgamma);

struct ShearOptions {
  CompressionOptions compression;  ///< the start and the compression to phi_t
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double phi_t = nan;         ///< absolute target; or
  double phi_t_offset = nan;  ///< phi_t = (the seed's CJ phi_J) - phi_t_offset
  double dgamma = 1e-4;       ///< initial strain step
  double gamma_max = 1.0;     ///< unjammed at this strain: status unjammed
  /// With phi_t_offset: the seed's compression phi_J when it is already known
  /// (a compress run of the same seed and options). The compression to phi_J
  /// then stops at its first accepted state past phi_J - phi_t_offset instead
  /// of going on to phi_J: the same trajectory up to there, so the same shear
  /// packing, without the run's most expensive part (the halvings near phi_J,
  /// and a creep if there is one). NaN: not known.
  double phi_J_known = nan;
  /// Exactly one of phi_t and phi_t_offset must be set.
  void validate() const;
};

/// Shears `start` (accepted at fixed phi) with bisection until jammed or
/// gamma_max; the returned result has protocol "shear", status and
/// certification set, but phi_t fields left to the caller.
ProtocolResult shear_from(const Packing& start, double start_energy, const ShearOptions& options,
                          const Relaxer& relaxer, const JammingOptions& jamming);

/// Shear jamming of one seed: RSA, compress to phi_t, shear to gamma_J, certify.
/// With `checkpoints`, each stage's run (to_phi_J, to_phi_t, shear) offers a
/// checkpoint after accepted trials, and the run goes on from the one
/// resume() holds (checkpoint.hpp).
ProtocolResult shear_jam(const ShearOptions& options, const Relaxer& relaxer,
                         const JammingOptions& jamming, Checkpointer* checkpoints = nullptr);

}  // namespace jamode
