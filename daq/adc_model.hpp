#pragma once
// The reader's ADC of the virtual wire: samples the held analog value, adds seeded Gaussian
// noise, quantizes to 16 bits, clamps at the end codes and flags them; plus transport delay and
// the configured faults. No heap after construction.
#include <array>
#include <cstdint>
#include <random>

#include "daq/analog_channel.hpp"
#include "daq/gaussian.hpp"

namespace hil::daq {

/// Result of converting one sample.
struct AdcSample {
  double value = 0.0;      ///< engineering units (NaN under a NaN fault)
  std::uint32_t code = 0;  ///< 16-bit code
  std::uint8_t flags = 0;  ///< ChannelFlag bits
};

/// One ADC channel. @rt for sample().
class AdcModel {
 public:
  static constexpr std::size_t kDelayLine = 64;
  /// @nonrt seed: this channel's own seed (derived from the run seed by the caller).
  AdcModel(const ChannelSettings& cfg, std::uint64_t seed);

  /// @rt Converts the held physical value; fresh: the writer updated it since the last sample.
  AdcSample sample(double held_physical, bool fresh, double t_s) noexcept;

  /// @rt No analog stage (wire.dds.quantize = false): the engineering value as sent, with the
  /// configured faults (drop, freeze, NaN, offset) but no noise, quantization, clipping or
  /// transport delay (on DDS the network is the delay).
  AdcSample pass(double eng, bool fresh, double t_s) noexcept;
  /// @rt A live change of this channel's noise and faults, from the next sample on (the
  /// random streams go on: the same seed gives the same run with the same changes).
  void retune(double noise_lsb, const ChannelFaults& faults) noexcept {
    cfg_.noise_lsb = noise_lsb;
    cfg_.faults = faults;
  }
  /// Fault and saturation counts so far.
  struct Counts {
    std::uint64_t saturated = 0, dropped = 0, spikes = 0, frozen = 0, nans = 0;
    std::uint64_t offset = 0;  ///< samples carrying an offset or drift fault
  };
  [[nodiscard]] const Counts& counts() const noexcept { return counts_; }
  [[nodiscard]] const ChannelScale& scale() const noexcept { return scale_; }

 private:
  void hold(double value, bool fresh, AdcSample& out) noexcept;
  bool frozen(double t_s, AdcSample& out) noexcept;
  void not_a_number(AdcSample& out) noexcept;
  ChannelSettings cfg_;
  ChannelScale scale_;
  std::mt19937_64 rng_;
  ZigguratNormal gauss_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::array<double, kDelayLine> delay_{};
  std::size_t delay_pos_ = 0;
  bool primed_ = false;
  double held_ = 0.0;  // last accepted writer value (drop faults keep it)
  AdcSample last_{};
  Counts counts_{};
};

/// The writer's DAC: engineering value -> code -> the physical value it holds on the wire.
/// @rt
[[nodiscard]] inline double dac_output(const ChannelScale& s, double eng) noexcept {
  return s.from_code(s.to_code(s.to_physical(eng)));
}

}  // namespace hil::daq
