// The host's explicit integrator (ODE is not in the time loop: dWorldStep is
// several times slower than this plain kernel; README.md, "How it works").
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "myodem/model.h"

namespace myodem {

// Symplectic (semi-implicit) Euler with global viscous damping c (1/s):
//   v <- ((1 - c dt/2) v + dt f/m) / (1 + c dt/2);   x <- x + dt v
// (the damping term is centred, so any c*dt is stable). Prescribed elements
// (state.prescribed[i] != 0) are moved by x <- x + dt v with the velocity
// their constraint set; their force and the damping are ignored.
// With threads > 1 the element loop is shared among them (the host's worker threads, run_tasks); the
// result is the same bits whatever the number of threads.
void integrate_symplectic_euler(State& state, double dt, double damping, int threads = 1);

// For the tests: true runs the baseline x86-64 loop even where the CPU has
// AVX2 (the two give the same bits; tests/core/test_integrator.cc).
void integrator_baseline_only(bool yes);

// Sets every force to zero (threads as above).
void clear_forces(State& state, int threads = 1);

// The host's one split of the elements over T threads: thread t has
// [thread_range_start(t), thread_range_start(t + 1)), t n / T rounded down
// (the force clear, the integration and the contact list's check use it,
// so each thread reads the lines its core wrote).
inline std::size_t thread_range_start(std::size_t t, std::size_t threads, std::size_t n) { return t * n / threads; }

// Largest stable time step: the highest angular frequency is bounded by
// omega_max^2 <= max_i 2 k_i / m_i (Gershgorin on M^-1 K), k_i the sum of
// the stiffnesses of the springs on element i; dt = safety * 2 / omega_max.
// Prescribed elements are left out. Returns 0 if no element has stiffness.
double stable_time_step(const State& state, std::span<const double> stiffness_per_element,
                        double safety_factor);

}  // namespace myodem
