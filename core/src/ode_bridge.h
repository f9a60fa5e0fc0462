// The one place that talks to ODE's global state.
#pragma once

namespace myodem {
// dInitODE2(0) once per process (without it dCollide aborts); safe to call
// from anywhere, any number of times.
void ensure_ode_initialised();
}  // namespace myodem
