// Comparing two packings of the same disks (SPEC section 7).
//
// Same contact network: the sets of load-bearing contact pairs among
// non-rattlers are equal (rattlers of either packing are excluded from both).
// Delta r = sqrt(mean_i |r_i^a - r_i^b|^2) with the minimum image of the
// displacement in packing a's box, over every disk, or over the non-rattlers
// of both when `nonrattlers_only`; Delta Sigma_hat_xy = |Sigma_hat^a - Sigma_hat^b|.
#pragma once

#include "jamode/packing/packing.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

struct PackingComparison {
  bool same_network = false;
  int network_a = 0;           ///< contacts among non-rattlers in a
  int network_b = 0;
  int common = 0;              ///< contacts present in both networks
  double delta_r = 0;          ///< rms displacement over all disks
  double delta_r_backbone = 0; ///< rms displacement over disks that are non-rattlers in both
  double delta_sigma_hat_xy = 0;
};

/// Throws ConfigError if the packings do not hold the same disks.
PackingComparison compare_packings(const Packing& a, const Packing& b,
                                   const ModelParams& model = {});

}  // namespace jamode
