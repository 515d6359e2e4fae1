#pragma once
// Backstepping's settings, apart from the class so that the loader includes only them.
#include <array>

namespace hil::control {

/// Gains k1..k4 (Table 4: 80, 80, 160, 160; Table 5: 160, 160, 320, 320).
using BacksteppingGains = std::array<double, 4>;

}  // namespace hil::control
