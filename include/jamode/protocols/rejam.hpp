// Unjam, erase the frictional memory, rejam (SPEC 6.3, 6.4; paper Sec. III C).
//
// Protocol A (for shear-jammed packings): at fixed gamma, decompress affinely
// by the dphi that removes the largest overlap (the scale factor
// s = max_contacts sigma_ij / r_ij, phi' = phi / s^2), set every tangential
// stretch to zero, recompress by the same dphi in one step (factor 1/s) and
// minimize.
// Protocol B (for compression-jammed packings): shear in the unjamming
// direction, sign(dphi_J/dgamma) = -sign(Sigma_hat_xy), in increments
// delta_gamma = 1e-12, minimizing after each, until U/N < U_tol (the shared
// stepping loop with goal unjam); set the stretch of every remaining contact
// to zero; apply the accumulated strain back in one step and minimize.
// Either ends jammed (U/N > U_tol: certified or false jam) or unjammed, and is
// compared with its source: same non-rattler network, Delta r,
// Delta Sigma_hat_xy (compare.hpp). U/N above 2 U_tol after rejamming still
// counts as jammed (the rejamming is one step, not a bisection); the result
// records U/N so that such packings can be told apart.
#pragma once

#include "jamode/protocols/protocol.hpp"

namespace jamode {

/// Every stretch set to zero and every contact sticking.
void zero_stretches(Packing& packing);

/// The stretches of the contacts that `source` does not have set to zero
/// (those sticking); the others keep theirs.
void zero_nascent_stretches(Packing& packing, const Packing& source);

/// The decompression factor s >= 1 that brings every contact to r >= sigma_ij
/// (1 if nothing overlaps).
double overlap_removal_factor(const Packing& packing);

/// The shear direction that unjams a packing: sign(dphi_J/dgamma) =
/// -sign(Sigma_hat_xy), the direction in which an affine strain lowers U.
double unjamming_direction(double sigma_hat_xy);

ProtocolResult protocol_a(const Packing& source, const Relaxer& relaxer,
                          const JammingOptions& jamming);

struct ProtocolBOptions {
  double delta_gamma = 1e-12;  ///< unjamming increment (magnitude)
  /// The unjamming loop gives up (status failed) past this accumulated strain.
  double max_strain = 1e-5;
  /// Which stretches are zeroed after unjamming: every remaining contact's
  /// (SPEC 6.4, the default), or only those of contacts the source packing
  /// did not have ("nascent": the paper's words read literally; the
  /// contacts that persist keep their stretch). Not SPEC: an experiment.
  bool reset_nascent_only = false;
  /// Zero no stretch at all: B without the reset, to measure what the reset
  /// itself changes. Not SPEC: an experiment; excludes reset_nascent_only.
  bool keep_stretches = false;
  void validate() const;
};

ProtocolResult protocol_b(const Packing& source, const ProtocolBOptions& options,
                          const Relaxer& relaxer, const JammingOptions& jamming);

}  // namespace jamode
