#include "daq/analog_channel.hpp"

namespace hil::daq {

Expected<SignalRange> parse_range(const std::string& text) {
  if (text == "pm10v") return SignalRange::kBipolar10V;
  if (text == "0-10v") return SignalRange::kUnipolar10V;
  if (text == "4-20ma") return SignalRange::kCurrent4to20mA;
  return fail("range '" + text + "' is not one of pm10v, 0-10v, 4-20ma");
}

const char* range_name(SignalRange r) noexcept {
  switch (r) {
    case SignalRange::kBipolar10V:
      return "pm10v";
    case SignalRange::kUnipolar10V:
      return "0-10v";
    case SignalRange::kCurrent4to20mA:
      return "4-20ma";
  }
  return "?";
}

Expected<void> ChannelSettings::validate(const std::string& key_prefix) const {
  const auto& f = faults;
  Checks faults_at(key_prefix + ".faults");
  faults_at.range("drop_probability", f.drop_probability, 0.0, 1.0)
      .range("spike_probability", f.spike_probability, 0.0, 1.0)
      .range("spike_lsb", f.spike_lsb, 0.0, static_cast<double>(kMaxData16))
      .finite("offset", f.offset)
      .finite("drift_per_s", f.drift_per_s)
      .range("freeze_from_s", f.freeze_from_s, -1.0, 1e9)
      .range("nan_from_s", f.nan_from_s, -1.0, 1e9)
      .range("saturate_from_s", f.saturate_from_s, -1.0, 1e9)
      .range("until_s", f.until_s, -1.0, 1e9);
  return Checks(key_prefix)
      .that(!name.empty(), "name", "a channel needs a name")
      .finite("eng_min", eng_min)
      .finite("eng_max", eng_max)
      .that(eng_max > eng_min, "eng_max", "must be greater than eng_min")
      .range("noise_lsb", noise_lsb, 0.0, 1e4)
      .range("delay_samples", delay_samples, 0, 63)
      .range("subdevice", subdevice, -1, 255)
      .range("channel", channel, 0, 255)
      .range("range_index", range_index, 0, 255)
      .that(aref == "ground" || aref == "common" || aref == "diff" || aref == "other", "aref",
            "'" + aref + "' is not one of ground, common, diff, other")
      .nested(faults_at.result())
      .result();
}

}  // namespace hil::daq
