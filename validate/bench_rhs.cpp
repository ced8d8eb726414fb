// Cost of one right-hand-side evaluation per disk, N = 128 ... 8192.
//
// Overdamped frictional model (mu = 0.1) and frictionless (mu = 0) at
// phi = 0.86 from random overlapping starts (the contact count of a dense
// packing). Prints microseconds per evaluation and per disk; the aim is at
// most 0.05 us per disk. Usage: bench_rhs [repeat_seconds]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "jamode/packing/generate.hpp"
#include "jamode/system/disk_system.hpp"

using namespace jamode;

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 0.5;
  std::printf("%6s %5s %8s %12s %12s %12s\n", "N", "mu", "contacts", "us/rhs", "us/disk",
              "ns/contact");
  for (double mu : {0.0, 0.1})
    for (int n : {128, 512, 2048, 8192}) {
      GenerateOptions g;
      g.n_disks = n;
      g.phi = 0.86;
      g.seed = 1;
      g.mu = mu;
      g.placement = Placement::random;
      DiskSystem system(generate_packing(g), ModelParams{}, DiskSystemOptions{});
      std::vector<double> y(system.size()), ydot(system.size());
      system.pack_state(y.data());
      long calls = 0;
      const auto start = std::chrono::steady_clock::now();
      double elapsed = 0.0;
      do {
        for (int k = 0; k < 100; ++k) system.rhs(0.0, y.data(), ydot.data());
        calls += 100;
        elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      } while (elapsed < seconds);
      const double us = 1e6 * elapsed / static_cast<double>(calls);
      std::printf("%6d %5.2f %8zu %12.3f %12.4f %12.2f\n", n, mu, system.contacts().size(), us,
                  us / n, 1e3 * us / static_cast<double>(system.contacts().size()));
    }
}
