#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "commands.hpp"

namespace jamode::cli {

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string exact(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

void record_solver_stats(PackingRecord& r, const SolverStats& s) {
  r.scalars["solver_steps"] = static_cast<double>(s.steps);
  r.scalars["solver_failed_steps"] = static_cast<double>(s.failed_steps);
  r.scalars["solver_rhs_evals"] = static_cast<double>(s.rhs_evals);
  r.scalars["solver_root_evals"] = static_cast<double>(s.root_evals);
  r.scalars["solver_jac_evals"] = static_cast<double>(s.jac_evals);
  r.scalars["solver_lin_setups"] = static_cast<double>(s.lin_setups);
  r.scalars["solver_lin_solves"] = static_cast<double>(s.lin_solves);
  r.scalars["solver_restarts"] = static_cast<double>(s.restarts);
  r.scalars["solver_resizes"] = static_cast<double>(s.resizes);
  r.scalars["events_creation"] = static_cast<double>(s.events.creation);
  r.scalars["events_breakage"] = static_cast<double>(s.events.breakage);
  r.scalars["events_stick_to_slip"] = static_cast<double>(s.events.stick_to_slip);
  r.scalars["events_slip_to_stick"] = static_cast<double>(s.events.slip_to_stick);
  r.scalars["events_neighbour_rebuilds"] = static_cast<double>(s.events.neighbour_rebuilds);
  r.scalars["events_chatter_holds"] = static_cast<double>(s.events.chatter_holds);
}

}  // namespace jamode::cli
