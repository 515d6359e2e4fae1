#pragma once
// Reference and excitation signals with analytic derivatives up to the fourth, the order that
// 4-step backstepping needs (x1d, x1d', ..., x1d'''').
#include <array>
#include <cstddef>

#include "core/expected.hpp"

namespace hil::control {

/// r, r', r'', r''', r'''' at one time.
using Derivatives = std::array<double, 5>;

/// One sinusoid component: amplitude sin(2 pi frequency t + phase).
struct Tone {
  double amplitude = 0.0;
  double frequency_hz = 1.0;
  double phase_rad = 0.0;
};

/// The kinds of signal.
enum class SignalKind { kConstant, kMultiSine, kSmoothTrapezoid, kRateLimitedStep, kChirp };

/// A reference or excitation signal: offset + the kind's shape; pure function of time.
///  - multi-sine: sum of up to kMaxTones tones (a single sine is one tone);
///  - smooth trapezoid: 0 -> amplitude -> 0, each transition a C4 "smoothstep" of length
///    ramp_s, holding hold_s, repeating every period_s;
///  - rate-limited step: 0 -> amplitude at start_s with peak rate max_rate (C4 transition);
///  - chirp: amplitude sin(2 pi (f0 t + (f1 - f0) t^2 / (2 duration_s))).
struct Signal {
  static constexpr std::size_t kMaxTones = 4;
  SignalKind kind = SignalKind::kConstant;
  double offset = 0.0;
  std::array<Tone, kMaxTones> tones{};
  std::size_t tone_count = 0;
  double amplitude = 0.0;
  double ramp_s = 0.5;
  double hold_s = 1.0;
  double period_s = 4.0;
  double start_s = 0.0;
  double max_rate = 0.1;
  double f0_hz = 0.1;
  double f1_hz = 5.0;
  double duration_s = 20.0;

  /// @nonrt Rejects inconsistent parameters (naming the key with prefix).
  [[nodiscard]] Expected<void> validate(const std::string& prefix) const;
  /// @rt Value and four derivatives at t.
  [[nodiscard]] Derivatives evaluate(double t_s) const noexcept;
};

}  // namespace hil::control
