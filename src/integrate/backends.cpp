#include "jamode/integrate/backends.hpp"

#include <algorithm>

#include "jamode/core/error.hpp"

namespace jamode {

std::vector<std::string> backend_names() { return {"arkode-erk", "verlet"}; }

void BackendOptions::validate() const {
  const auto names = backend_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("integrator '" + name + "' is not one of: " + list);
  }
  arkode.validate();
  verlet.validate();
}

Dynamics dynamics_of(const BackendOptions& options) {
  return options.name == "verlet" ? Dynamics::inertial : Dynamics::overdamped;
}

DiskSystemOptions system_options_for(const BackendOptions& options, DiskSystemOptions base) {
  base.dynamics = dynamics_of(options);
  base.stretch_margin = options.name == "verlet" ? 0.0 : 10.0 * options.arkode.atol;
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
  const ArkodeOptions arkode = options.arkode;
  return [arkode]() -> std::unique_ptr<Integrator> {
    return std::make_unique<ArkodeIntegrator>(arkode);
  };
}

}  // namespace jamode
