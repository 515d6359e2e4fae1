#pragma once
// Engineering units <-> physical signal <-> 16-bit code, the conversions of a DAQ channel.
// Mirrors comedilib's conventions: code = round((v - min) / (max - min) * maxdata), clamped to
// [0, maxdata]; the end codes mean out of range.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "core/checks.hpp"
#include "core/expected.hpp"

namespace hil::daq {

/// Channels of one direction of the wire at most (the sensors'; the frame carries only those
/// in use), and of the command direction.
inline constexpr std::size_t kMaxChannels = 32;
inline constexpr std::size_t kMaxCommandChannels = 8;
inline constexpr std::uint32_t kMaxData16 = 65535;

/// The physical signal a channel is wired as.
enum class SignalRange : std::uint8_t { kBipolar10V, kUnipolar10V, kCurrent4to20mA };

/// Physical limits of a signal range (V or mA).
struct PhysicalSpan {
  double min;
  double max;
};
/// Span of a range, in V or mA.
inline PhysicalSpan span_of(SignalRange r) noexcept {
  switch (r) {
    case SignalRange::kBipolar10V:
      return {-10.0, 10.0};
    case SignalRange::kUnipolar10V:
      return {0.0, 10.0};
    case SignalRange::kCurrent4to20mA:
      return {4.0, 20.0};
  }
  return {-10.0, 10.0};
}
/// @nonrt Parses "pm10v" / "0-10v" / "4-20ma".
Expected<SignalRange> parse_range(const std::string& text);
/// Config spelling of a range.
const char* range_name(SignalRange r) noexcept;

/// Scheduled or random faults of one input channel (all off by default).
struct ChannelFaults {
  double drop_probability = 0.0;   ///< a fresh update is ignored and the old value held
  double spike_probability = 0.0;  ///< a sample gets +-spike_lsb added
  double spike_lsb = 0.0;          ///< spike height in LSB
  double offset = 0.0;             ///< constant offset, engineering units
  double drift_per_s = 0.0;        ///< offset growing with time, engineering units per second
  double freeze_from_s = -1.0;     ///< from this time on, the channel repeats its last value
  double nan_from_s = -1.0;        ///< from this time on, conversion yields NaN (comedilib OOR)
  double saturate_from_s = -1.0;   ///< from this time on, the channel reads its top end code
  double until_s = -1.0;           ///< the freeze, NaN and saturation faults end here (-1: never)

  /// @rt True while a fault scheduled from from_s is active at t_s.
  [[nodiscard]] bool active(double from_s, double t_s) const noexcept {
    return from_s >= 0.0 && t_s >= from_s && (until_s < 0.0 || t_s < until_s);
  }
};

/// One analog channel as configured.
struct ChannelSettings {
  std::string name;       ///< e.g. "position"
  std::string unit;       ///< engineering unit, e.g. "m"
  double eng_min = -1.0;  ///< engineering value at the low end of the physical range
  double eng_max = 1.0;   ///< engineering value at the high end
  SignalRange range = SignalRange::kBipolar10V;
  double noise_lsb = 1.0;  ///< ADC noise, rms in LSB (inputs only)
  int delay_samples = 0;   ///< transport delay of the reader, samples
  ChannelFaults faults;    ///< fault injection (inputs only)
  // Hardware mapping for the comedi backend.
  int subdevice = -1;           ///< -1: the first analog subdevice of the right kind
  int channel = 0;              ///< channel number on the subdevice
  int range_index = 0;          ///< comedi range index
  std::string aref = "ground";  ///< ground | common | diff | other

  /// @nonrt Rejects empty spans and bad fault values; key_prefix names the channel's section
  /// (e.g. "wire.sensors.position"), so that an error names the key.
  [[nodiscard]] Expected<void> validate(const std::string& key_prefix) const;
};

/// A digital line of a DAQ card (the heartbeat): subdevice -1 is the card's first DIO subdevice.
struct DigitalLine {
  int subdevice = -1;
  int channel = 0;
};

/// Linear map engineering value <-> physical signal <-> code for one channel. @rt throughout.
/// The slopes are divided out once, here: a sample then costs multiplications only (a DAC and
/// an ADC conversion had taken seven dependent divisions a channel, the ADC's largest cost).
class ChannelScale {
 public:
  ChannelScale() : ChannelScale(-1.0, 1.0, {-10.0, 10.0}) {}
  /// From a channel's engineering span and physical range.
  explicit ChannelScale(const ChannelSettings& c) noexcept
      : ChannelScale(c.eng_min, c.eng_max, span_of(c.range)) {}

  /// Engineering value to physical signal (V or mA).
  [[nodiscard]] double to_physical(double eng) const noexcept {
    return phys_.min + (eng - eng_min_) * phys_per_eng_;
  }
  /// Physical signal to engineering value.
  [[nodiscard]] double to_engineering(double phys) const noexcept {
    return eng_min_ + (phys - phys_.min) * eng_per_phys_;
  }
  /// Physical signal to the nearest code, clamped to the end codes.
  [[nodiscard]] std::uint32_t to_code(double phys) const noexcept {
    const double x = std::round((phys - phys_.min) * codes_per_phys_);
    if (!(x > 0.0)) return 0;  // also NaN
    return x >= kMaxData16 ? kMaxData16 : static_cast<std::uint32_t>(x);
  }
  /// Code to physical signal.
  [[nodiscard]] double from_code(std::uint32_t code) const noexcept {
    return phys_.min + static_cast<double>(code) * lsb_phys_;
  }
  /// One LSB in engineering units.
  [[nodiscard]] double lsb_eng() const noexcept { return lsb_eng_; }
  /// One LSB in physical units.
  [[nodiscard]] double lsb_phys() const noexcept { return lsb_phys_; }
  /// Physical units per engineering unit (the slope of to_physical).
  [[nodiscard]] double phys_per_eng() const noexcept { return phys_per_eng_; }

 private:
  ChannelScale(double eng_min, double eng_max, PhysicalSpan phys) noexcept
      : eng_min_(eng_min),
        phys_(phys),
        phys_per_eng_((phys.max - phys.min) / (eng_max - eng_min)),
        eng_per_phys_((eng_max - eng_min) / (phys.max - phys.min)),
        codes_per_phys_(kMaxData16 / (phys.max - phys.min)),
        lsb_phys_((phys.max - phys.min) / kMaxData16),
        lsb_eng_((eng_max - eng_min) / kMaxData16) {}
  double eng_min_;
  PhysicalSpan phys_;
  double phys_per_eng_, eng_per_phys_, codes_per_phys_, lsb_phys_, lsb_eng_;
};

}  // namespace hil::daq
