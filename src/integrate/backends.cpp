#include "jamode/integrate/backends.hpp"

#include <algorithm>
#include <cmath>

#include "jamode/core/error.hpp"

namespace jamode {

std::vector<std::string> backend_names() { return {"arkode-erk"}; }

void BackendOptions::validate() const {
  const auto names = backend_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError("integrator '" + name + "' is not one of: " + list);
  }
  arkode.validate();
  if (!(verlet_dt > 0 && std::isfinite(verlet_dt)))
    throw ConfigError("verlet dt must be > 0 (got " + std::to_string(verlet_dt) + ")");
}

Dynamics dynamics_of(const BackendOptions& options) {
  return options.name == "verlet" ? Dynamics::inertial : Dynamics::overdamped;
}

IntegratorFactory make_integrator_factory(const BackendOptions& options) {
  options.validate();
  const ArkodeOptions arkode = options.arkode;
  return [arkode]() -> std::unique_ptr<Integrator> {
    return std::make_unique<ArkodeIntegrator>(arkode);
  };
}

}  // namespace jamode
