// Isotropic compression at fixed gamma (SPEC 6.1, compression jamming "CJ").
//
// One step dphi scales the box and the positions affinely with diameters
// fixed, L' = L sqrt(phi / phi'), phi' = phi + dphi (SPEC 2; the paper grows
// the diameters instead, which is the same up to the length unit); angles
// and tangential stretches are left as they are. Each step is followed by a
// minimization and judged by the shared bisection (bisection.hpp): accept
// below U_tol, revert and halve above 2 U_tol, stop in between at phi_J.
// The start is random sequential addition at phi0 = 0.3 (no overlaps, U = 0).
#pragma once

#include <functional>
#include <limits>

#include "jamode/packing/generate.hpp"
#include "jamode/protocols/checkpoint.hpp"
#include "jamode/protocols/protocol.hpp"

namespace jamode {

/// The affine compression (or decompression) at fixed gamma to packing
/// fraction `phi_target`.
void compress_to(Packing& packing, double phi_target);

struct CompressionOptions {
  GenerateOptions start = rsa_start();  ///< N, mu, seed; phi = phi0 = 0.3, placement rsa
  double dphi = 1e-4;                   ///< initial step
  /// Compression that reaches this unjammed is a failure (no bidisperse disk
  /// packing stays unjammed there).
  double phi_max = 0.95;
  void validate() const;
  static GenerateOptions rsa_start() {
    GenerateOptions g;
    g.phi = 0.3;
    g.placement = Placement::rsa;
    return g;
  }
};

/// Called with a compression run after every accepted trial (control: phi;
/// step: the dphi it applies next).
using CompressionObserver = std::function<void(const BisectionResult<Packing>&)>;

/// The bisection run of a compression from `start` (accepted: U/N <= U_tol),
/// stopping at jamming or at `phi_limit` (landed on exactly). `dphi` is its
/// first step and `max_dphi` the protocol's initial one (the cap of
/// JammingOptions::regrow_step).
BisectionResult<Packing> compress_with_bisection(const Packing& start, double start_energy,
                                                 double dphi, double max_dphi, double phi_limit,
                                                 const Relaxer& relaxer,
                                                 const JammingOptions& options,
                                                 SolverStats& stats,
                                                 const CompressionObserver& observer = {});

/// Goes on with a compression run from `from`, as an observer saw it
/// (`max_dphi` as for compress_with_bisection).
BisectionResult<Packing> resume_compression(BisectionResult<Packing> from, double max_dphi,
                                            double phi_limit,
                                            const Relaxer& relaxer, const JammingOptions& options,
                                            SolverStats& stats,
                                            const CompressionObserver& observer = {});

/// Compression jamming of one seed: RSA at phi0, compress to phi_J, certify.
/// With `checkpoints`, the run offers a checkpoint (stage "compress") after
/// accepted trials and goes on from the one resume() holds (checkpoint.hpp).
ProtocolResult compression_jam(const CompressionOptions& options, const Relaxer& relaxer,
                               const JammingOptions& jamming,
                               Checkpointer* checkpoints = nullptr);

}  // namespace jamode
