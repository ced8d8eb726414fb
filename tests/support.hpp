// Shared helpers for the test suite.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamode/packing/generate.hpp"
#include "jamode/protocols/compression.hpp"

namespace jamode::test {

/// A fresh path inside the build's test scratch folder (the file is removed
/// if it exists).
std::string temp_path(const std::string& name);

/// A small random bidisperse packing with overlaps (placement random), with
/// random angles and random tangential stretches inside the Coulomb cone, so
/// that every force term is exercised.
Packing random_packing(int n_disks, double phi, std::uint64_t seed, double mu = 0.5,
                       double gamma = 0.0);

/// Moves disk 0 of a pair on the x axis (disk 0 on the right) `ulps`
/// representable steps toward -x and disk 1 as many toward +x, then syncs
/// the contacts: a pair pushed into an overlap of a few ulps of x, where a
/// fixed step's drift falls below what a position can hold.
void nudge_pair_together(Packing& p, int ulps);

/// A 4 x 4 square lattice of unit disks (mu 0.1, box 4 (1 - delta)), every
/// contact overlapping by delta = 1e-3, except disk 5, shrunk so that its
/// four contacts overlap by 1e-6 delta: z = 4, and at a force resolution
/// above 1e-6 <f_n> disk 5 is a rattler (z = 56/15).
Packing lattice_with_weak_disk();

/// Largest distance between disk i of `a` and disk i of `b`, across the
/// periodic boundaries (a's box).
double max_displacement(const Packing& a, const Packing& b);

/// sigma - r of disks 0 and 1 of unit diameter (negative: a gap).
double unit_pair_overlap(const Packing& p);

/// A compression scene of seconds: N = 16 from phi0 = 0.5 in steps dphi =
/// 1e-3 (SPEC's are 0.3 and 1e-4); the bisection still ends in SPEC's window.
CompressionOptions small_compression(std::uint64_t seed, double mu = 0.1);

/// The registry's relaxer for `backend` under the default minimizer options.
Relaxer relaxer_for(const std::string& backend);

/// What `jamode ARGS...` returned and printed, run in-process.
struct CliRun {
  int code;
  std::string out;
  std::string err;
};
CliRun jamode_cli(std::vector<std::string> args);

}  // namespace jamode::test
