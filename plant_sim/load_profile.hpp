#pragma once
// External load force F_L(t) of Eq. 2: constant (Table 1), sinusoidal (Section 5.3), or a step.
#include <cmath>
#include <numbers>

#include "core/checks.hpp"

namespace hil::plant {

/// F_L(t) = base_n + amplitude_n sin(2 pi frequency_hz t) + (t >= step_time_s ? step_n : 0).
/// The paper's varying load F_L0 + 1000 sin(pi t) is amplitude 1000 N at 0.5 Hz.
struct LoadProfile {
  double base_n = 1000.0;     ///< F_L0 (Table 1)
  double amplitude_n = 0.0;   ///< sinusoid amplitude
  double frequency_hz = 0.5;  ///< sinusoid frequency
  double step_n = 0.0;        ///< step height
  double step_time_s = 0.0;   ///< step time

  /// @nonrt Rejects non-finite values, naming the key ([load]).
  [[nodiscard]] Expected<void> validate() const {
    return Checks("load")
        .finite("base_n", base_n)
        .finite("amplitude_n", amplitude_n)
        .range("frequency_hz", frequency_hz, 0.0, 1e3)
        .finite("step_n", step_n)
        .at_least("step_time_s", step_time_s, 0.0)
        .result();
  }
  /// @rt Load force at time t, N.
  [[nodiscard]] double force_n(double t_s) const noexcept {
    // No sine for a constant load (the same value: base_n + 0 is base_n): RK4 asks five times
    // a sample, and the sine had been a third of the plant's step.
    double f = base_n;
    if (amplitude_n != 0.0)
      f += amplitude_n * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
    if (step_n != 0.0 && t_s >= step_time_s) f += step_n;
    return f;
  }
};

}  // namespace hil::plant
