// Comparing two packings of the same disks (SPEC section 7).
//
// Same contact network: the sets of load-bearing contact pairs among
// non-rattlers are equal (rattlers of either packing are excluded from both).
// Delta r = sqrt(mean_i |r_i^a - r_i^b|^2) with the minimum image of the
// displacement in packing a's box, over every disk, or over the non-rattlers
// of both when `nonrattlers_only`; Delta Sigma_hat_xy = |Sigma_hat^a - Sigma_hat^b|.
//
// `resolution` > 0 compares the networks a stopping rule can resolve: a
// contact whose normal force is at most resolution * <f_n> of its packing is
// left out (of the network and of the rattler analysis), because a rule that
// balances forces to force_tol <f_n> cannot tell it from no contact, or
// determine it well when it is only a few times that. Measured (N = 16,
// mu = 0.1): disks held by contacts of 5e-7 and of 2.8e-6 <f_n> became
// rattlers under certification's 100x stricter rule while the other contacts
// kept their forces to 2-4 digits; at resolution 0 those were "false jams".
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

/// `p` without the contacts whose normal force is at most resolution * <f_n>
/// (<f_n> of `p` itself, over its load-bearing non-rattler contacts): the
/// network a stopping rule can resolve, as compare_packings uses it. Its
/// measure() gives z, N' and the rattlers of that network. Throws
/// ConfigError unless 0 <= resolution < 1.
Packing resolved_contacts(const Packing& p, const ModelParams& model, double resolution);
/// The same with p's <f_n> already measured (`mean_normal_force`).
Packing resolved_contacts(const Packing& p, const ModelParams& model, double resolution,
                          double mean_normal_force);

/// Throws ConfigError if the packings do not hold the same disks.
PackingComparison compare_packings(const Packing& a, const Packing& b,
                                   const ModelParams& model = {}, double resolution = 0.0);

}  // namespace jamode
