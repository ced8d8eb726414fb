// Fixed-step forward Euler on the overdamped model ("euler"), with the
// paper's discrete contact updates: the classic overdamped DEM (bubble-model
// style), one of the fixed-step baselines the faithful default is measured
// against (engine issue 2's benchmark).
//
// One step of length h, all rates at the start of the step:
//     v_i = F_i / b_n,   omega_i = tau_i / b_t,i
//     x_i += h v_i   (wrapped),   theta_i += h omega_i
//     xi  += h w,    w = (v_i - v_j).t - (r/2)(omega_i + omega_j) at the old geometry
//     contacts := pairs with r < sigma_ij at the new x   (new ones xi = 0)
//     if Kt|xi| > mu f_n:  xi = sign(xi) mu f_n / Kt, sliding; else sticking
//     F, tau at the new x and xi
// First order in h; stable for h < 2 / lambda_max, with lambda_max ~ 4-5 for
// the dense packings of the benchmark (estimate_spectral_radius), so the
// default dt = 0.1 leaves a factor of 4 or more. Like verlet it does not stop
// at mode changes: the contact set lags the geometry by up to one step.
//
// Divergence (a non-finite force, or a disk moving more than half a small
// diameter in one step) throws IntegrationError naming "euler", the time, the
// step and dt; the DiskSystem then still holds the last finite state.
// Another backend taking over the same DiskSystem must call normalize_modes().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamode/contact/contact_law.hpp"
#include "jamode/geometry/cell_list.hpp"
#include "jamode/integrate/integrator.hpp"

namespace jamode {

struct EulerOptions {
  double dt = 0.1;    ///< fixed time step, in units of b_n sigma_s / K
  double skin = 0.3;  ///< neighbour-list skin, in small diameters
  /// Kahan-compensated drift, as VerletOptions::compensated: plain drift
  /// rounds away moves h |F| / b_n below half an ulp of a position, so near
  /// jamming the disks stop with forces unbalanced. Off by default.
  bool compensated = false;
  void validate() const;
};

class EulerIntegrator final : public Integrator {
 public:
  explicit EulerIntegrator(const EulerOptions& options);
  std::string name() const override { return "euler"; }
  /// Requires the overdamped model without drives (ConfigError otherwise).
  /// Contacts are made to follow the geometry and the Coulomb reset applies at t0.
  void initialize(DiskSystem& system, double t0) override;
  /// One step of dt, or the shorter step that lands on t_limit.
  AdvanceResult advance(double t_limit) override;
  double time() const override { return t_; }
  SolverStats stats() const override;

 private:
  struct State {
    std::vector<Vec2> position;  // wrapped
    std::vector<double> angle;
    std::vector<Vec2> force;
    std::vector<double> torque;
    std::vector<Contact> contacts;  // sorted by (i, j)
    std::vector<Vec2> carry;        // rounding error of position (compensated drift; empty: plain)
  };

  void step(double h);
  void publish();

  EulerOptions options_;
  DiskSystem* system_ = nullptr;
  bool frictional_ = false;
  double drag_ = 1.0;
  double max_step_length_ = 0.5;
  std::vector<double> inv_rot_drag_;

  State now_;
  State trial_;
  std::vector<Vec2> velocity_;
  std::vector<double> spin_;
  std::vector<double> advanced_xi_;

  CellList cells_;
  std::vector<CandidatePair> neighbours_;
  std::vector<Vec2> build_positions_;
  double cutoff_ = 0.0;

  double t_ = 0.0;
  std::int64_t steps_ = 0;
  std::int64_t force_evals_ = 0;
  EventCounts events_;
  double wall_ = 0.0;
};

}  // namespace jamode
