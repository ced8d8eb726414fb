#include "jamode/analysis/compare.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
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

/// `p` without the contacts whose normal force is at most `min_fn`.
Packing resolved(const Packing& p, const ModelParams& model, double min_fn) {
  const ForceEvaluation e = evaluate_forces(p, model);
  Packing q = p;
  q.contacts.clear();
  for (std::size_t c = 0; c < p.contacts.size(); ++c)
    if (e.contacts[c].force.fn > min_fn) q.contacts.push_back(p.contacts[c]);
  return q;
}

void check_resolution(double resolution, const char* who) {
  if (!(resolution >= 0.0 && resolution < 1.0))
    throw ConfigError(std::string(who) + ": resolution must lie in [0, 1)");
}

}  // namespace

Packing resolved_contacts(const Packing& p, const ModelParams& model, double resolution,
                          double mean_normal_force) {
  check_resolution(resolution, "resolved_contacts");
  if (resolution == 0.0) return p;
  return resolved(p, model, resolution * mean_normal_force);
}

Packing resolved_contacts(const Packing& p, const ModelParams& model, double resolution) {
  return resolved_contacts(p, model, resolution,
                           resolution == 0.0 ? 0.0 : measure(p, model).mean_normal_force);
}

PackingComparison compare_packings(const Packing& a_in, const Packing& b_in,
                                   const ModelParams& model, double resolution) {
  if (a_in.size() != b_in.size() || a_in.diameters != b_in.diameters)
    throw ConfigError("compare_packings: the packings do not hold the same disks");
  check_resolution(resolution, "compare_packings");
  // Stress comes from the packings as given; networks and rattlers from the
  // contacts above the resolution (the packings themselves at resolution 0).
  const Measurements ma_in = measure(a_in, model);
  const Measurements mb_in = measure(b_in, model);
  const bool cut = resolution > 0.0;
  const Packing a = resolved_contacts(a_in, model, resolution, ma_in.mean_normal_force);
  const Packing b = resolved_contacts(b_in, model, resolution, mb_in.mean_normal_force);
  const Measurements ma = cut ? measure(a, model) : ma_in;
  const Measurements mb = cut ? measure(b, model) : mb_in;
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
  c.delta_sigma_hat_xy = std::fabs(ma_in.sigma_hat_xy - mb_in.sigma_hat_xy);
  return c;
}

}  // namespace jamode
