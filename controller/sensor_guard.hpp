#pragma once
// The controller's judgement of one sample of its sensors: is it fit to control with, and fit
// to identify from? A pure class (no I/O), so that every transition is unit-tested; the loop
// turns its verdict into the safe state and events.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "controller/sensor_guard_settings.hpp"
#include "core/expected.hpp"

namespace hil::control {

inline constexpr int kSensorChannels = 5;  ///< position, velocity, load pressure, spool, force
/// The guard judges the channels the laws read, at most the wire's sensor channels.
inline constexpr int kMaxGuardedChannels = 32;

/// One sensor channel as the ADC delivered it.
struct ChannelReading {
  std::uint32_t code = 0;     ///< raw ADC code
  bool saturated = false;     ///< an end code (out of range)
  bool not_a_number = false;  ///< the conversion gave NaN
  bool dropped = false;       ///< the update was dropped: the card holds the old value
};

/// What the read of one period returned.
enum class ReadStatus : std::uint8_t { kOk, kNoData, kError };

/// One period's sample of the judged sensor channels (the signals the laws read).
struct SensorSample {
  ReadStatus status = ReadStatus::kOk;
  bool plant_lost = false;  ///< the plant's liveness says it is gone or stalled
  std::array<ChannelReading, kMaxGuardedChannels> channel{};
  int count = kSensorChannels;  ///< channel[0, count) are judged
};

/// Why a sample is not fit for use, in order of precedence.
enum class SensorFault : std::uint8_t {
  kNone,
  kNoData,      ///< nothing read yet
  kWireError,   ///< the backend failed
  kPlantLost,   ///< the plant is gone or stalled
  kNotANumber,  ///< a channel converted to NaN
  kSaturated,   ///< a channel at an end code
  kFrozen,      ///< a noisy channel repeats one code for too long (dead sensor or ADC)
  kDropped,     ///< too many dropped updates in a row
};

/// @rt The event text of a fault (static storage).
const char* sensor_fault_text(SensorFault f) noexcept;

/// The verdict on one sample.
struct SensorVerdict {
  SensorFault fault = SensorFault::kNone;
  bool control_ok = true;   ///< the control law may use the sample
  bool identify_ok = true;  ///< the identifier may learn from it
  /// On the sample a fault that needs a run to be seen (frozen, dropped run) is declared: how
  /// many samples before this one belong to that run. The identifier learned from them and
  /// must forget them (IdentifierCheckpoints); 0 otherwise.
  int suspect_samples = 0;
  /// A healthy sample.
  static constexpr SensorVerdict healthy() noexcept { return {}; }
};

/// Watches the sensor samples of one controller. @rt for assess().
class SensorGuard {
 public:
  /// noisy: which judged channels carry ADC noise (SensorSample's order); only those can be
  /// judged frozen (a noiseless channel may legitimately hold one code).
  SensorGuard(const SensorGuardSettings& s, std::span<const bool> noisy) noexcept : s_(s) {
    set_noisy(noisy);
  }
  /// @rt Which channels carry ADC noise now (a live change of the wire's noise).
  void set_noisy(std::span<const bool> noisy) noexcept {
    noisy_ = {};
    for (std::size_t i = 0; i < noisy.size() && i < noisy_.size(); ++i) noisy_[i] = noisy[i];
  }

  /// @rt Judges one period's sample.
  SensorVerdict assess(const SensorSample& sample) noexcept;
  /// @rt Forget the code history (after a re-attach: a new plant is a new signal).
  void reset() noexcept;

 private:
  SensorGuardSettings s_;
  std::array<bool, kMaxGuardedChannels> noisy_{};
  std::array<std::uint32_t, kMaxGuardedChannels> last_code_{};
  std::array<int, kMaxGuardedChannels> same_run_{};
  std::array<int, kMaxGuardedChannels> dropped_run_{};
  int fit_run_ = 0;  // samples in a row judged fit to identify from, before this one
};

}  // namespace hil::control
