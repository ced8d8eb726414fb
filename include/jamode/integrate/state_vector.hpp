// The solver state vector of the SUNDIALS backends.
//
// Serial N_Vector with SUNDIALS' fused vector operations enabled (linear
// combinations, scale-add of several vectors, their array variants). The
// state is small (3 per disk plus one per contact), so without them the
// integrators' per-step work is dominated by one pass over memory per term:
// N_Vector operations took ~35% of a protocol run at N = 16 (perf). Vectors
// the solvers clone from this one inherit the setting.
#pragma once

#include <nvector/nvector_serial.h>

#include <cstddef>

namespace jamode {

inline N_Vector new_state_vector(std::size_t n, SUNContext context) {
  N_Vector v = N_VNew_Serial(static_cast<sunindextype>(n), context);
  if (v) N_VEnableFusedOps_Serial(v, SUNTRUE);
  return v;
}

}  // namespace jamode
