// AlphaRamp: the smooth activation ramp of Roux et al., equation 2.
#pragma once

#include <cmath>
#include <numbers>

namespace myodem {

// Activation at time t_since_start (s) after the ramp began:
//   0                                             before the start
//   alpha_max * 0.5 * (1 - cos(pi * t / duration)) during the ramp
//   alpha_max                                     after it (clamped: the raw
//                                                 formula would fall back)
// duration > 0 (s).
inline double alpha_ramp(double t_since_start, double alpha_max,
                         double duration) {
  if (t_since_start <= 0.0) return 0.0;
  if (t_since_start >= duration) return alpha_max;
  return alpha_max * 0.5 *
         (1.0 - std::cos(std::numbers::pi * t_since_start / duration));
}

}  // namespace myodem
