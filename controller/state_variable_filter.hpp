#pragma once
// State-variable filter H(s) = lambda^2 / (s + lambda)^2, the field's practice for derivatives
// in continuous-time identification: applying the same stable filter to both sides of
// x' = psi^T theta gives (s H x) = (H psi)^T theta, with s H x available as a filter state and
// no differentiation of the noisy signal. Discretized exactly for an input held over each
// sample (zero-order hold).
#include <cmath>

namespace hil::control {

/// Exact ZOH discretization of z1' = z2, z2' = -lambda^2 z1 - 2 lambda z2 + lambda^2 v,
/// so that z1 = H v and z2 = s H v.
struct SvfCoefficients {
  double a11, a12, a21, a22;  // Phi = exp(A h)
  double b1, b2;              // Gamma = int_0^h exp(A t) dt B
  /// @nonrt lambda_rad_s: filter corner; dt_s: sample period.
  static SvfCoefficients make(double lambda_rad_s, double dt_s) noexcept {
    const double l = lambda_rad_s, h = dt_s, e = std::exp(-l * h);
    SvfCoefficients c{};
    // exp(A h) for the double pole at -lambda.
    c.a11 = e * (1.0 + l * h);
    c.a12 = e * h;
    c.a21 = -e * l * l * h;
    c.a22 = e * (1.0 - l * h);
    // Gamma = A^{-1} (Phi - I) B with B = [0, lambda^2]: closed form.
    c.b1 = 1.0 - e * (1.0 + l * h);
    c.b2 = e * l * l * h;
    return c;
  }
};

/// One filtered signal. @rt for update().
class StateVariableFilter {
 public:
  StateVariableFilter() = default;
  /// @nonrt Starts at rest at value v0 (no start-up transient for a constant signal).
  void reset(double v0) noexcept {
    z1_ = v0;
    z2_ = 0.0;
  }
  /// @rt Advances one sample with input v held over the sample.
  void update(const SvfCoefficients& c, double v) noexcept {
    const double n1 = c.a11 * z1_ + c.a12 * z2_ + c.b1 * v;
    const double n2 = c.a21 * z1_ + c.a22 * z2_ + c.b2 * v;
    z1_ = n1;
    z2_ = n2;
  }
  /// H v.
  [[nodiscard]] double value() const noexcept { return z1_; }
  /// s H v: the filtered derivative.
  [[nodiscard]] double derivative() const noexcept { return z2_; }

 private:
  double z1_ = 0.0;
  double z2_ = 0.0;
};

}  // namespace hil::control
