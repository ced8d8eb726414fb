#include "jamode/analysis/compare.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "jamode/analysis/measurements.hpp"
#include "jamode/core/error.hpp"

namespace jamode {

namespace {

std::set<std::pair<int, int>> network(const Packing& p, const Measurements& m,
                                      const std::vector<bool>& excluded) {
  std::set<std::pair<int, int>> s;
  const ForceEvaluation e = evaluate_forces(p, ModelParams{});
  for (std::size_t c = 0; c < p.contacts.size(); ++c) {
    const Contact& k = p.contacts[c];
    if (e.contacts[c].force.fn > 0.0 && !m.rattler[k.i] && !m.rattler[k.j] && !excluded[k.i] &&
        !excluded[k.j])
      s.insert({k.i, k.j});
  }
  return s;
}

}  // namespace

PackingComparison compare_packings(const Packing& a, const Packing& b, const ModelParams& model) {
  if (a.size() != b.size() || a.diameters != b.diameters)
    throw ConfigError("compare_packings: the packings do not hold the same disks");
  const Measurements ma = measure(a, model);
  const Measurements mb = measure(b, model);
  PackingComparison c;
  const std::vector<bool> none(a.size(), false);
  const auto na = network(a, ma, mb.rattler);
  const auto nb = network(b, mb, ma.rattler);
  c.network_a = static_cast<int>(network(a, ma, none).size());
  c.network_b = static_cast<int>(network(b, mb, none).size());
  std::vector<std::pair<int, int>> both;
  std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(both));
  c.common = static_cast<int>(both.size());
  c.same_network = ma.rattler == mb.rattler && na == nb;

  double sum_all = 0.0, sum_backbone = 0.0;
  int n_backbone = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d2 = norm2(a.box.separation(a.positions[i], b.positions[i]));
    sum_all += d2;
    if (!ma.rattler[i] && !mb.rattler[i]) {
      sum_backbone += d2;
      ++n_backbone;
    }
  }
  c.delta_r = std::sqrt(sum_all / static_cast<double>(a.size()));
  c.delta_r_backbone = n_backbone > 0 ? std::sqrt(sum_backbone / n_backbone) : 0.0;
  c.delta_sigma_hat_xy = std::fabs(ma.sigma_hat_xy - mb.sigma_hat_xy);
  return c;
}

}  // namespace jamode
