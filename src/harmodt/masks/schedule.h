// The number of mask entries changed per update, alpha_t (paper Section 4.2, Algorithm 1):
// alpha_t = ceil(eta_max + 0.5 (eta_min - eta_max)(1 + cos(2 pi t / E))):
// eta_min at t = 0 and t = E, eta_max at t = E / 2.
#pragma once
#include <cmath>
#include <cstdint>

namespace harmodt::masks {

inline int64_t AlphaT(int64_t t, int64_t E, double eta_min, double eta_max) {
  constexpr double kPi = 3.14159265358979323846;
  const double x =
      eta_max + 0.5 * (eta_min - eta_max) * (1.0 + std::cos(2.0 * kPi * static_cast<double>(t) / E));
  // The 1e-9 guard keeps cos round-off (cos(pi/2) = 6e-17) from bumping an integer up by one.
  return static_cast<int64_t>(std::ceil(x - 1e-9));
}

}  // namespace harmodt::masks
