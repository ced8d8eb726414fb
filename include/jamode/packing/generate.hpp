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
#include <memory>
#include <string>

#include "jamode/core/error.hpp"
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

/// Random sequential addition reached its attempt cap (rsa_max_attempts)
/// for one disk: at this phi the disks do not fit by RSA. A ConfigError, so
/// that `jamode generate` reports it as bad usage; a protocol instead
/// records the seed as a failed packing, with start() as its state.
class RsaCapError : public ConfigError {
 public:
  RsaCapError(const std::string& message, Packing start, int placed);
  /// The disks RSA placed where it placed them, the others at uniform random
  /// positions (overlapping); contacts synced as generate_packing's are.
  const Packing& start() const { return *start_; }
  int placed() const { return placed_; }  ///< disks placed before the cap

 private:
  std::shared_ptr<const Packing> start_;  // shared: exceptions are copied
  int placed_;
};

/// Generates a packing; contacts are synced to the overlaps (xi = 0, sticking).
/// Throws ConfigError for invalid options, RsaCapError (rsa only) when a
/// disk cannot be placed.
Packing generate_packing(const GenerateOptions& options);

/// The side of the box that options.n_disks disks of generate_packing's
/// sizes fill to packing fraction `phi`.
double box_side(const GenerateOptions& options, double phi);

}  // namespace jamode
