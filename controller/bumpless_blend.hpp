#pragma once
// A switch between laws without a step in the command: at the switch the new law's output is
// offset to the command in force, and the offset decays with a time constant, so that the new
// law takes over smoothly (the classic bumpless transfer of a static law).
#include <cmath>

namespace hil::control {

/// @rt throughout after construction.
class BumplessBlend {
 public:
  /// time_constant_s <= 0: no blending (the new law's output at once).
  BumplessBlend(double time_constant_s, double dt_s) noexcept
      : decay_(time_constant_s > 0.0 ? std::exp(-dt_s / time_constant_s) : 0.0) {}
  /// The switch: the new law's first output u_new_ma continues u_in_force_ma.
  void start(double u_in_force_ma, double u_new_ma) noexcept {
    offset_ma_ =
        decay_ > 0.0 && std::isfinite(u_in_force_ma - u_new_ma) ? u_in_force_ma - u_new_ma : 0.0;
  }
  /// The new law's output u_new_ma with what is left of the offset.
  [[nodiscard]] double apply(double u_new_ma) noexcept {
    const double u = u_new_ma + offset_ma_;
    offset_ma_ *= decay_;
    return u;
  }
  [[nodiscard]] double offset_ma() const noexcept { return offset_ma_; }
  void clear() noexcept { offset_ma_ = 0.0; }

 private:
  double decay_;
  double offset_ma_ = 0.0;
};

}  // namespace hil::control
