// Measurements of a packing (SPEC section 7): pure functions of a Packing.
//
// Rattlers: disks with fewer than 2 load-bearing contacts (mu > 0) or fewer
// than 3 (mu = 0) are removed recursively; N' disks remain, with N_c contacts
// among them, and z = 2 N_c / N' (each contact counted once). A contact bears
// load when it overlaps (f_n > 0).
// Stress: Sigma_ab = (1/L^2) sum_contacts f_a d_b with f the total force on i
// from j and d = r_i - r_j; P = (Sigma_xx + Sigma_yy)/2 (positive when
// compressed); Sigma_hat_xy = -Sigma_xy / P (positive for shear-jammed states
// reached by positive strain). Mobility Kt|xi| / (mu f_n) per contact, in
// [0, 1]; it is 0 for mu = 0, where no tangential spring exists.
// Residuals: the largest |F_i| and |tau_i| over non-rattlers, absolute and
// relative to the mean normal force <f_n> (torques also over sigma_s = 1).
#pragma once

#include <array>
#include <vector>

#include "jamode/packing/packing.hpp"
#include "jamode/system/force_field.hpp"
#include "jamode/system/model.hpp"

namespace jamode {

enum class RattlerRule {
  automatic,     ///< frictional if mu > 0, frictionless if mu = 0
  frictional,    ///< fewer than 2 contacts
  frictionless,  ///< fewer than 3 contacts
};

/// Minimum number of load-bearing contacts a non-rattler needs under `rule`.
int min_contacts_for(RattlerRule rule, double mu);

/// Recursive rattler removal. `pairs` are the load-bearing contacts.
/// Returns true for each disk that is a rattler.
std::vector<bool> find_rattlers(std::size_t n_disks, const std::vector<std::array<int, 2>>& pairs,
                                int min_contacts);

struct StressTensor {
  double xx = 0, xy = 0, yx = 0, yy = 0;
  double pressure() const { return 0.5 * (xx + yy); }
  /// -Sigma_xy / P, or 0 when P = 0.
  double anisotropy() const { return pressure() != 0.0 ? -xy / pressure() : 0.0; }
};

StressTensor stress_tensor(const Packing& p, const ForceEvaluation& e);

struct Measurements {
  double phi = 0;
  double energy = 0;             ///< U = U_n + U_t
  double energy_normal = 0;
  double energy_tangential = 0;
  double energy_per_disk = 0;    ///< U / N
  int n_nonrattlers = 0;         ///< N'
  int n_contacts = 0;            ///< N_c, load-bearing contacts among non-rattlers
  int n_contacts_total = 0;      ///< every contact in the list
  double z = 0;                  ///< 2 N_c / N'
  StressTensor stress;
  double pressure = 0;
  double sigma_hat_xy = 0;
  int n_sliding = 0;             ///< contacts in the sliding state
  double mean_normal_force = 0;  ///< <f_n> over load-bearing non-rattler contacts
  double max_force_residual = 0;     ///< max |F_i| over non-rattlers
  double max_torque_residual = 0;    ///< max |tau_i| over non-rattlers
  double rel_force_residual = 0;     ///< max |F_i| / <f_n>
  double rel_torque_residual = 0;    ///< max |tau_i| / (<f_n> sigma_s)
  double max_coulomb_excess = 0;     ///< max(0, Kt|xi| - mu f_n) over contacts
  double max_kinetic = 0;            ///< K_max under the overdamped relations (SPEC 4)
  std::vector<bool> rattler;         ///< per disk
  std::vector<double> mobility;      ///< per contact
};

Measurements measure(const Packing& p, const ModelParams& model = {},
                     RattlerRule rule = RattlerRule::automatic);

}  // namespace jamode
