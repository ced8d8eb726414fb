#include "support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "jamode/cli/cli.hpp"
#include "jamode/core/random.hpp"

namespace jamode::test {

void nudge_pair_together(Packing& p, int ulps) {
  for (int k = 0; k < ulps; ++k) {
    p.positions[0].x = std::nextafter(p.positions[0].x, -INFINITY);
    p.positions[1].x = std::nextafter(p.positions[1].x, INFINITY);
  }
  sync_contacts(p);
}

Packing lattice_with_weak_disk() {
  const double delta = 1e-3, a = 1.0 - delta;
  Packing p;
  p.box = Box{4 * a, 0.0};
  p.mu = 0.1;
  for (int i = 0; i < 16; ++i) {
    p.positions.push_back(Vec2{(i % 4 + 0.5) * a, (i / 4 + 0.5) * a});
    p.diameters.push_back(1.0);
    p.angles.push_back(0.0);
  }
  p.diameters[5] = 1.0 - 2 * delta + 2e-6 * delta;
  sync_contacts(p);
  return p;
}

double unit_pair_overlap(const Packing& p) {
  return 1.0 - norm(p.box.separation(p.positions[0], p.positions[1]));
}

CliRun jamode_cli(std::vector<std::string> args) {
  args.insert(args.begin(), "jamode");
  std::vector<const char*> argv;
  for (const auto& a : args) argv.push_back(a.c_str());
  std::ostringstream out, err;
  const int code = run_cli(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

std::string temp_path(const std::string& name) {
  const std::string path = std::string(JAMODE_TEST_TMP) + "/" + name;
  std::remove(path.c_str());
  return path;
}

Packing random_packing(int n_disks, double phi, std::uint64_t seed, double mu, double gamma) {
  GenerateOptions o;
  o.n_disks = n_disks;
  o.phi = phi;
  o.seed = seed;
  o.mu = mu;
  o.gamma = gamma;
  o.placement = Placement::random;
  Packing p = generate_packing(o);
  Random rng(seed ^ 0x5bd1e995u);
  for (auto& a : p.angles) a = rng.uniform(-M_PI, M_PI);
  for (auto& c : p.contacts) {
    const double r = norm(p.box.separation(p.positions[c.i], p.positions[c.j]));
    const double fn = 1.0 - r / p.mean_diameter(c.i, c.j);
    c.xi = rng.uniform(-1.0, 1.0) * mu * fn * 3.0;  // |Kt xi| <= mu fn with Kt = 1/3
  }
  return p;
}

CompressionOptions small_compression(std::uint64_t seed, double mu) {
  CompressionOptions c;
  c.start.n_disks = 16;
  c.start.mu = mu;
  c.start.seed = seed;
  c.start.phi = 0.5;
  c.dphi = 1e-3;
  return c;
}

double max_displacement(const Packing& a, const Packing& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, norm(a.box.separation(a.positions[i], b.positions[i])));
  return d;
}

Relaxer relaxer_for(const std::string& backend) {
  BackendOptions b;
  b.name = backend;
  return Relaxer::for_backend(b, MinimizerOptions{});
}

}  // namespace jamode::test
