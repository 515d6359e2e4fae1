#pragma once
// The PID's settings (paper Table 3), apart from the class so that the loader includes only them.
#include "core/checks.hpp"

namespace hil::control {

/// Gains and limits.
struct PidSettings {
  double kp = 1000.0;                  ///< mA/m (Table 3)
  double ki = 0.01;                    ///< mA/(m s) (Table 3)
  double kd = 10.0;                    ///< mA s/m (Table 3)
  double derivative_filter_s = 0.002;  ///< time constant of the derivative filter
  double u_limit_ma = 10.0;            ///< output saturation (the controller's u_limit_ma)

  /// @nonrt Rejects negative gains, naming the key (controller.pid.*).
  [[nodiscard]] Expected<void> validate() const {
    return Checks("controller.pid")
        .at_least("kp", kp, 0.0)
        .at_least("ki", ki, 0.0)
        .at_least("kd", kd, 0.0)
        .range_open_low("derivative_filter_s", derivative_filter_s, 0.0, 10.0)
        .result();
  }
};

}  // namespace hil::control
