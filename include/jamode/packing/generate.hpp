// Bidisperse packing generation from a seeded, portable random generator.
//
// N disks (N even): N/2 small (sigma = 1) then N/2 large (sigma = 1.4), all
// with angle 0. The box side follows from phi: L = sqrt(sum pi sigma^2/4 / phi).
// Placement:
//   random: uniform independent positions; overlaps allowed (a start for
//           relaxation or a jammed-state search from above);
//   rsa:    random sequential addition without overlaps (SPEC section 6:
//           compression starts from RSA at phi0 = 0.3), large disks first.
// Draws come from jamode::Random only, so the same seed gives the same bits
// with any compiler.
#pragma once

#include <cstdint>

#include "jamode/packing/packing.hpp"

namespace jamode {

enum class Placement { random, rsa };

struct GenerateOptions {
  int n_disks = 16;
  double phi = 0.3;
  std::uint64_t seed = 1;
  double mu = 0.1;
  double gamma = 0.0;
  Placement placement = Placement::rsa;
  double size_ratio = 1.4;                   ///< sigma_large / sigma_small
  std::int64_t rsa_max_attempts = 1000000;   ///< per disk, before giving up

  /// Throws ConfigError naming the bad field and its value.
  void validate() const;
};

/// Generates a packing; contacts are synced to the overlaps (xi = 0, sticking).
Packing generate_packing(const GenerateOptions& options);

}  // namespace jamode
