#include "controller/reference.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include "core/checks.hpp"

namespace hil::control {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// C4 smoothstep s(x) = 126x^5 - 420x^6 + 540x^7 - 315x^8 + 70x^9 on [0, 1] and its derivatives
// with respect to x: zero first to fourth derivatives at both ends.
std::array<double, 5> smoothstep(double x) noexcept {
  if (x <= 0.0) return {0, 0, 0, 0, 0};
  if (x >= 1.0) return {1, 0, 0, 0, 0};
  const double x2 = x * x, x3 = x2 * x, x4 = x3 * x, x5 = x4 * x;
  return {126 * x5 - 420 * x5 * x + 540 * x5 * x2 - 315 * x5 * x3 + 70 * x5 * x4,
          630 * x4 - 2520 * x5 + 3780 * x5 * x - 2520 * x5 * x2 + 630 * x5 * x3,
          2520 * x3 - 12600 * x4 + 22680 * x5 - 17640 * x5 * x + 5040 * x5 * x2,
          7560 * x2 - 50400 * x3 + 113400 * x4 - 105840 * x5 + 35280 * x5 * x,
          15120 * x - 151200 * x2 + 453600 * x3 - 529200 * x4 + 211680 * x5};
}
constexpr double kSmoothstepPeakSlope = 315.0 / 128.0;  // s'(1/2)

// Transition of height h over duration T starting at t0, as derivatives in time.
Derivatives transition(double t, double t0, double duration, double h) noexcept {
  const auto s = smoothstep((t - t0) / duration);
  Derivatives d{};
  double scale = h;
  for (std::size_t i = 0; i < 5; ++i) {
    d[i] = scale * s[i];
    scale /= duration;
  }
  return d;
}

}  // namespace

Expected<void> Signal::validate(const std::string& prefix) const {
  Checks c(prefix);
  c.finite("offset", offset);
  switch (kind) {
    case SignalKind::kConstant:
      break;
    case SignalKind::kMultiSine:
      c.that(tone_count >= 1 && tone_count <= kMaxTones, "tones",
             "between 1 and " + std::to_string(kMaxTones) + " tones");
      for (std::size_t i = 0; i < tone_count && i < kMaxTones; ++i) {
        c.finite("tones", tones[i].amplitude)
            .range("tones", tones[i].frequency_hz, 0.0, 1e4)
            .finite("tones", tones[i].phase_rad);
      }
      break;
    case SignalKind::kSmoothTrapezoid:
      c.finite("amplitude", amplitude)
          .range_open_low("ramp_s", ramp_s, 0.0, 1e6)
          .at_least("hold_s", hold_s, 0.0)
          .that(period_s >= 2 * (ramp_s + hold_s), "period_s", "must be >= 2 (ramp_s + hold_s)");
      break;
    case SignalKind::kRateLimitedStep:
      c.finite("amplitude", amplitude)
          .at_least("start_s", start_s, 0.0)
          .range_open_low("max_rate", max_rate, 0.0, 1e6);
      break;
    case SignalKind::kChirp:
      c.finite("amplitude", amplitude)
          .range("f0_hz", f0_hz, 0.0, 1e3)
          .range("f1_hz", f1_hz, 0.0, 1e3)
          .range_open_low("duration_s", duration_s, 0.0, 1e6);
      break;
  }
  return c.result();
}

Derivatives Signal::evaluate(double t) const noexcept {
  Derivatives d{};
  switch (kind) {
    case SignalKind::kConstant:
      break;
    case SignalKind::kMultiSine:
      for (std::size_t i = 0; i < tone_count; ++i) {
        const double w = kTwoPi * tones[i].frequency_hz;
        const double a = tones[i].amplitude;
        const double s = std::sin(w * t + tones[i].phase_rad);
        const double c = std::cos(w * t + tones[i].phase_rad);
        d[0] += a * s;
        d[1] += a * w * c;
        d[2] -= a * w * w * s;
        d[3] -= a * w * w * w * c;
        d[4] += a * w * w * w * w * s;
      }
      break;
    case SignalKind::kSmoothTrapezoid: {
      const double tau = std::fmod(t, period_s);
      const auto up = transition(tau, 0.0, ramp_s, amplitude);
      const auto down = transition(tau, ramp_s + hold_s, ramp_s, -amplitude);
      for (std::size_t i = 0; i < 5; ++i) d[i] = up[i] + down[i];
      break;
    }
    case SignalKind::kRateLimitedStep: {
      const double duration = kSmoothstepPeakSlope * std::abs(amplitude) / max_rate;
      d = duration > 0.0 ? transition(t, start_s, duration, amplitude) : Derivatives{};
      break;
    }
    case SignalKind::kChirp: {
      const double k = (f1_hz - f0_hz) / duration_s;
      const double tc = std::min(t, duration_s);  // hold the final frequency after duration
      const double ph = kTwoPi * (f0_hz * t + 0.5 * k * tc * tc + k * tc * (t - tc));
      const double p1 = kTwoPi * (f0_hz + k * tc);
      const double p2 = t < duration_s ? kTwoPi * k : 0.0;
      const double s = std::sin(ph), c = std::cos(ph), a = amplitude;
      d[0] = a * s;
      d[1] = a * c * p1;
      d[2] = a * (-s * p1 * p1 + c * p2);
      d[3] = a * (-c * p1 * p1 * p1 - 3.0 * s * p1 * p2);
      d[4] = a * (s * p1 * p1 * p1 * p1 - 6.0 * c * p1 * p1 * p2 - 3.0 * s * p2 * p2);
      break;
    }
  }
  d[0] += offset;
  return d;
}

}  // namespace hil::control
