#pragma once
// The nine lumped parameters theta of paper Eq. 12, in the order of Theta in Eq. 13. Shared
// vocabulary: the plant reports its true theta, the controller its estimate, in this layout.
#include <array>

namespace hil {

/// Index names of theta21..theta42.
enum ThetaIndex : int { kT21, kT22, kT23, kT24, kT31, kT32, kT33, kT41, kT42, kThetaCount };

/// theta21..theta42 (units follow from the state equations of Eq. 11).
using Theta = std::array<double, kThetaCount>;

/// Names "theta21".."theta42", for configs, telemetry and summaries.
inline constexpr std::array<const char*, kThetaCount> kThetaNames = {
    "theta21", "theta22", "theta23", "theta24", "theta31",
    "theta32", "theta33", "theta41", "theta42"};

/// Table 2's "set values" (what the default plant must reproduce).
inline constexpr Theta kTable2SetValues = {1000.0,   0.1,       0.01, 0.4901e-5, 6.6652e10,
                                           372.3369, 8.8794e10, 20.0, 0.3e-3};

}  // namespace hil
