#pragma once
// Classical fixed-step Runge-Kutta 4 on a fixed-size Eigen state: no heap, no branches on data.
#include <Eigen/Core>

namespace hil::plant {

/// @rt One RK4 step of size h of x' = f(t, x), with f(t, x) returning the same fixed-size type.
template <typename State, typename F>
[[nodiscard]] inline State rk4_step(const F& f, double t, const State& x, double h) noexcept {
  const State k1 = f(t, x);
  const State k2 = f(t + 0.5 * h, State(x + 0.5 * h * k1));
  const State k3 = f(t + 0.5 * h, State(x + 0.5 * h * k2));
  const State k4 = f(t + h, State(x + h * k3));
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace hil::plant
