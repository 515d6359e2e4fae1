#include "daq/adc_model.hpp"

#include <cmath>
#include <limits>

#include "daq/analog_io.hpp"

namespace hil::daq {

AdcModel::AdcModel(const ChannelSettings& cfg, std::uint64_t seed)
    : cfg_(cfg), scale_(cfg), rng_(seed) {}

// A dropped update: the card never saw the writer's new value, the old one is held.
void AdcModel::hold(double value, bool fresh, AdcSample& out) noexcept {
  const ChannelFaults& f = cfg_.faults;
  if (!primed_ || !fresh || f.drop_probability <= 0.0 || uniform_(rng_) >= f.drop_probability) {
    held_ = value;
  } else {
    ++counts_.dropped;
    out.flags |= kDropped;
  }
}

// A freeze: the channel repeats its last sample.
bool AdcModel::frozen(double t_s, AdcSample& out) noexcept {
  if (!cfg_.faults.active(cfg_.faults.freeze_from_s, t_s)) return false;
  ++counts_.frozen;
  out = last_;
  out.flags |= kFrozen;
  return true;
}

void AdcModel::not_a_number(AdcSample& out) noexcept {
  out.value = std::numeric_limits<double>::quiet_NaN();
  out.flags |= kNotANumber;
  ++counts_.nans;
}

AdcSample AdcModel::sample(double held_physical, bool fresh, double t_s) noexcept {
  const ChannelFaults& f = cfg_.faults;
  AdcSample out;
  hold(held_physical, fresh, out);
  // Transport delay: the value that was on the wire delay_samples reads ago.
  if (!primed_) {
    delay_.fill(held_);
    primed_ = true;
  }
  delay_[delay_pos_] = held_;
  const double delayed =
      delay_[(delay_pos_ + kDelayLine - static_cast<std::size_t>(cfg_.delay_samples)) % kDelayLine];
  delay_pos_ = (delay_pos_ + 1) % kDelayLine;
  if (frozen(t_s, out)) return out;
  double lsb = cfg_.noise_lsb * gauss_(rng_);  // always drawn: same stream with or without faults
  if (f.spike_probability > 0.0 && uniform_(rng_) < f.spike_probability) {
    lsb += (uniform_(rng_) < 0.5 ? -1.0 : 1.0) * f.spike_lsb;
    ++counts_.spikes;
  }
  double offset_phys = 0.0;
  if (f.offset != 0.0 || f.drift_per_s != 0.0) {
    offset_phys = (f.offset + f.drift_per_s * t_s) * scale_.phys_per_eng();
    ++counts_.offset;
  }
  const double analog = delayed + offset_phys + lsb * scale_.lsb_phys();
  std::uint32_t code = scale_.to_code(analog);
  if (f.active(f.saturate_from_s, t_s)) code = kMaxData16;
  out.code = code;
  if (code == 0 || code == kMaxData16) {
    ++counts_.saturated;
    out.flags |= kSaturated;
  }
  out.value = scale_.to_engineering(scale_.from_code(code));
  if (f.active(f.nan_from_s, t_s)) not_a_number(out);
  last_ = out;
  return out;
}

AdcSample AdcModel::pass(double eng, bool fresh, double t_s) noexcept {
  const ChannelFaults& f = cfg_.faults;
  AdcSample out;
  hold(eng, fresh, out);
  primed_ = true;
  if (frozen(t_s, out)) return out;
  out.value = held_ + f.offset + f.drift_per_s * t_s;
  if (f.offset != 0.0 || f.drift_per_s != 0.0) ++counts_.offset;
  if (f.active(f.nan_from_s, t_s) || !std::isfinite(out.value)) not_a_number(out);
  last_ = out;
  return out;
}

}  // namespace hil::daq
