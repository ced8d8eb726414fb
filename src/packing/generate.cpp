#include "jamode/packing/generate.hpp"

#include <cmath>
#include <sstream>
#include <vector>

#include "jamode/core/error.hpp"
#include "jamode/core/random.hpp"

namespace jamode {

namespace {
template <class T>
[[noreturn]] void bad(const char* field, const char* rule, T value) {
  std::ostringstream msg;
  msg << field << " " << rule << " (got " << value << ")";
  throw ConfigError(msg.str());
}
}  // namespace

RsaCapError::RsaCapError(const std::string& message, Packing start, int placed)
    : ConfigError(message),
      start_(std::make_shared<const Packing>(std::move(start))),
      placed_(placed) {}

void GenerateOptions::validate() const {
  if (n_disks < 2) bad("N", "must be at least 2", n_disks);
  if (n_disks % 2 != 0) bad("N", "must be even (N/2 small and N/2 large disks)", n_disks);
  if (!(phi > 0.0 && phi < 1.0)) bad("phi", "must lie in (0, 1)", phi);
  if (!(mu >= 0.0 && std::isfinite(mu))) bad("mu", "must be finite and >= 0", mu);
  if (!std::isfinite(gamma)) bad("gamma", "must be finite", gamma);
  if (!(size_ratio >= 1.0 && std::isfinite(size_ratio)))
    bad("size_ratio", "must be finite and >= 1", size_ratio);
  if (rsa_max_attempts < 1) bad("rsa_max_attempts", "must be >= 1", rsa_max_attempts);
  if (placement == Placement::rsa && phi > 0.7)
    bad("phi", "must be <= 0.7 for random sequential addition (RSA jams near 0.55)", phi);
}

namespace {

// N/2 small disks (sigma = 1), then the large ones (sigma = size_ratio).
std::vector<double> bidisperse_diameters(const GenerateOptions& o) {
  const auto n = static_cast<std::size_t>(o.n_disks);
  std::vector<double> d(n, 1.0);
  for (std::size_t i = n / 2; i < n; ++i) d[i] = o.size_ratio;
  return d;
}

}  // namespace

double box_side(const GenerateOptions& o, double phi) {
  return std::sqrt(disk_area(bidisperse_diameters(o)) / phi);
}

Packing generate_packing(const GenerateOptions& o) {
  o.validate();
  Packing p;
  const auto n = static_cast<std::size_t>(o.n_disks);
  p.diameters = bidisperse_diameters(o);
  p.angles.assign(n, 0.0);
  p.positions.resize(n);
  p.mu = o.mu;
  p.box.gamma = o.gamma;
  p.box.L = box_side(o, o.phi);

  Random rng(o.seed);
  const double L = p.box.L;
  auto finish = [&p] {
    for (auto& r : p.positions) r = p.box.wrap(r);
    sync_contacts(p);
  };
  if (o.placement == Placement::random) {
    for (auto& r : p.positions) {
      r.x = rng.uniform() * L;
      r.y = rng.uniform() * L;
    }
  } else {
    // Large disks first: they are the hardest to fit. O(N^2) overall, which is
    // negligible next to a jamming run at the N jamode targets.
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = n - 1 - k;
      std::int64_t attempt = 0;
      for (;; ++attempt) {
        if (attempt >= o.rsa_max_attempts) {
          std::ostringstream msg;
          msg << "random sequential addition could not place disk " << k + 1 << " of " << n
              << " at phi = " << o.phi << " within its cap of " << o.rsa_max_attempts
              << " attempts per disk";
          // A protocol records the start as far as RSA got, so every disk
          // needs a position: the rest take one draw each.
          for (std::size_t m = k; m < n; ++m)
            p.positions[n - 1 - m] = {rng.uniform() * L, rng.uniform() * L};
          finish();
          throw RsaCapError(msg.str(), std::move(p), static_cast<int>(k));
        }
        const Vec2 trial{rng.uniform() * L, rng.uniform() * L};
        bool free = true;
        for (std::size_t m = 0; m < k && free; ++m) {
          const std::size_t j = n - 1 - m;
          const double s = 0.5 * (p.diameters[i] + p.diameters[j]);
          free = norm2(p.box.separation(trial, p.positions[j])) >= s * s;
        }
        if (free) {
          p.positions[i] = trial;
          break;
        }
      }
    }
  }
  finish();
  return p;
}

}  // namespace jamode
