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
    case SignalRange::kBipolar10V: return "pm10v";
    case SignalRange::kUnipolar10V: return "0-10v";
    case SignalRange::kCurrent4to20mA: return "4-20ma";
  }
  return "?";
}

Expected<void> ChannelConfig::validate(const std::string& where) const {
  const std::string at = where + " channel '" + name + "'";
  if (name.empty()) return fail(where + ": a channel needs a name");
  if (!std::isfinite(eng_min) || !std::isfinite(eng_max) || !(eng_max > eng_min)) {
    return fail(at + ": eng_max must be greater than eng_min");
  }
  if (!(noise_lsb >= 0.0) || noise_lsb > 1e4) return fail(at + ": noise_lsb must be in [0, 1e4]");
  if (delay_samples < 0 || delay_samples > 63) return fail(at + ": delay_samples must be in [0, 63]");
  const auto& f = faults;
  if (!(f.drop_probability >= 0.0 && f.drop_probability <= 1.0) ||
      !(f.spike_probability >= 0.0 && f.spike_probability <= 1.0)) {
    return fail(at + ": fault probabilities must be in [0, 1]");
  }
  if (!std::isfinite(f.offset) || !std::isfinite(f.drift_per_s) || !std::isfinite(f.spike_lsb)) {
    return fail(at + ": fault offset, drift and spike must be finite");
  }
  if (aref != "ground" && aref != "common" && aref != "diff" && aref != "other") {
    return fail(at + ": aref must be ground, common, diff or other");
  }
  return {};
}

}  // namespace hil::daq
