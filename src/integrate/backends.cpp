#include "jamode/integrate/backends.hpp"

#include <algorithm>

#include "jamode/core/error.hpp"

namespace jamode {

std::vector<std::string> backend_names() {
  return {"arkode-erk", "arkode-dirk", "cvode-bdf", "erk-bdf", "verlet", "euler", "fire"};
}

void BackendOptions::validate() const {
  const auto names = backend_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("integrator '" + name + "' is not one of: " + list);
  }
  arkode.validate();
  cvode.validate();
  verlet.validate();
  euler.validate();
  fire.validate();
  hybrid.validate();
}

double BackendOptions::atol() const {
  if (name == "arkode-erk" || name == "arkode-dirk") return arkode.atol;
  if (name == "cvode-bdf" || name == "erk-bdf") return cvode.atol;
  return 0.0;
}

void BackendOptions::set_klu_ordering(const std::string& ordering) {
  KluOrdering o;
  if (ordering == "amd") o = KluOrdering::amd;
  else if (ordering == "colamd") o = KluOrdering::colamd;
  else if (ordering == "natural") o = KluOrdering::natural;
  else throw ConfigError("KLU ordering '" + ordering + "' is not one of: amd, colamd, natural");
  cvode.ordering = o;
  arkode.klu_ordering = static_cast<int>(o);
}

void BackendOptions::set_newton_matrix(const std::string& matrix) {
  if (matrix != "condensed" && matrix != "full")
    throw ConfigError("Newton matrix '" + matrix + "' is not one of: condensed, full");
  cvode.condensed_newton = arkode.condensed_newton = matrix == "condensed";
}

Dynamics dynamics_of(const BackendOptions& options) {
  return options.name == "verlet" || options.name == "fire" ? Dynamics::inertial
                                                            : Dynamics::overdamped;
}

DiskSystemOptions system_options_for(const BackendOptions& options, DiskSystemOptions base) {
  base.dynamics = dynamics_of(options);
  base.stretch_margin = 10.0 * options.atol();
  return base;
}

IntegratorFactory make_integrator_factory(const BackendOptions& options) {
  options.validate();
  if (options.name == "verlet") {
    const VerletOptions verlet = options.verlet;
    return [verlet]() -> std::unique_ptr<Integrator> {
      return std::make_unique<VerletIntegrator>(verlet);
    };
  }
  if (options.name == "euler") {
    const EulerOptions euler = options.euler;
    return [euler]() -> std::unique_ptr<Integrator> {
      return std::make_unique<EulerIntegrator>(euler);
    };
  }
  if (options.name == "fire") {
    const FireOptions fire = options.fire;
    return
        [fire]() -> std::unique_ptr<Integrator> { return std::make_unique<FireIntegrator>(fire); };
  }
  if (options.name == "cvode-bdf") {
    const CvodeOptions cvode = options.cvode;
    return [cvode]() -> std::unique_ptr<Integrator> {
      return std::make_unique<CvodeIntegrator>(cvode);
    };
  }
  if (options.name == "erk-bdf") {
    const ArkodeOptions erk = options.arkode;
    const CvodeOptions bdf = options.cvode;
    const HybridOptions hybrid = options.hybrid;
    const double interval = real_stability_boundary(erk.table);  // once, not per integrator
    return [erk, bdf, hybrid, interval]() -> std::unique_ptr<Integrator> {
      return std::make_unique<HybridIntegrator>(erk, bdf, hybrid, interval);
    };
  }
  ArkodeOptions arkode = options.arkode;
  arkode.implicit = options.name == "arkode-dirk";
  return [arkode]() -> std::unique_ptr<Integrator> {
    return std::make_unique<ArkodeIntegrator>(arkode);
  };
}

}  // namespace jamode
