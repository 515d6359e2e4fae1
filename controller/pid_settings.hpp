#pragma once
// The PID's settings (paper Table 3), apart from the class so that the loader includes only
// them. Its keys, their ranges and which of them may change live are the PID law's key table
// (controller/builtin_laws.cpp), whose initial values are these.
namespace hil::control {

/// Gains and limits.
struct PidSettings {
  double kp = 1000.0;                  ///< mA/m (Table 3)
  double ki = 0.01;                    ///< mA/(m s) (Table 3)
  double kd = 10.0;                    ///< mA s/m (Table 3)
  double derivative_filter_s = 0.002;  ///< time constant of the derivative filter
  double u_limit_ma = 10.0;            ///< output saturation (the controller's u_limit_ma)
};

}  // namespace hil::control
