#pragma once
// A pose reference turned into the legs' references: the rig's reference x_d (and its first
// four derivatives) times a pose direction d, each leg's length L_i(d x_d) by inverse
// kinematics, its derivatives by the chain rule (README.md beside this file).
#include <array>

#include "controller/reference.hpp"
#include "multi_axis/kinematics.hpp"

namespace multi_axis_law {

namespace ma = hil::multi_axis;

// Leg i's length reference (less its length at home) and its first four derivatives, from
// x_d's: L_i(d x_d) by the chain rule, g = L_i(d s) differentiated in s by central
// differences (a known smooth function of the geometry, not a measured signal).
template <int N>
void leg_references(const ma::Kinematics& kin, const ma::Pose& direction,
                    const hil::control::Derivatives& s,
                    std::array<hil::control::Derivatives, N>& ref) noexcept {
  constexpr double h = 1e-2;
  std::array<ma::LegVector, 5> g;
  for (int j = 0; j < 5; ++j) g[j] = kin.lengths(ma::Pose(direction * (s[0] + (j - 2) * h)));
  const double s1 = s[1], s2 = s[2], s3 = s[3], s4 = s[4];
  for (int i = 0; i < N; ++i) {
    const double fm2 = g[0][i], fm1 = g[1][i], f0 = g[2][i], f1 = g[3][i], f2 = g[4][i];
    const double d1 = (-f2 + 8.0 * f1 - 8.0 * fm1 + fm2) / (12.0 * h);
    const double d2 = (f1 - 2.0 * f0 + fm1) / (h * h);
    const double d3 = (f2 - 2.0 * f1 + 2.0 * fm1 - fm2) / (2.0 * h * h * h);
    const double d4 = (f2 - 4.0 * f1 + 6.0 * f0 - 4.0 * fm1 + fm2) / (h * h * h * h);
    ref[i][0] = f0 - kin.home_lengths()[i];
    ref[i][1] = d1 * s1;
    ref[i][2] = d2 * s1 * s1 + d1 * s2;
    ref[i][3] = d3 * s1 * s1 * s1 + 3.0 * d2 * s1 * s2 + d1 * s3;
    ref[i][4] = d4 * s1 * s1 * s1 * s1 + 6.0 * d3 * s1 * s1 * s2 +
                d2 * (3.0 * s2 * s2 + 4.0 * s1 * s3) + d1 * s4;
  }
}

}  // namespace multi_axis_law
