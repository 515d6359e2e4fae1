#include "daq/comedi_io.hpp"

#include <cmath>
#include <tuple>
#include <utility>

namespace hil::daq {
namespace {

std::string reason() { return comedi_strerror(comedi_errno()); }

Expected<ComediIo::Resolved> resolve(comedi_t* dev, const std::string& device,
                                     const ChannelSettings& c, int subdevice_type) {
  const std::string at = device + " channel '" + c.name + "'";
  int subd = c.subdevice;
  if (subd < 0) {
    subd = comedi_find_subdevice_by_type(dev, subdevice_type, 0);
    if (subd < 0) {
      return fail(at + ": no analog " +
                  std::string(subdevice_type == COMEDI_SUBD_AI ? "input" : "output") +
                  " subdevice: " + reason());
    }
  }
  const int n_chan = comedi_get_n_channels(dev, static_cast<unsigned>(subd));
  if (n_chan < 0 || c.channel < 0 || c.channel >= n_chan) {
    return fail(at + ": channel " + std::to_string(c.channel) + " does not exist on subdevice " +
                std::to_string(subd));
  }
  const unsigned chan = static_cast<unsigned>(c.channel);
  const int n_range = comedi_get_n_ranges(dev, static_cast<unsigned>(subd), chan);
  if (n_range < 0 || c.range_index < 0 || c.range_index >= n_range) {
    return fail(at + ": range index " + std::to_string(c.range_index) + " not available (" +
                std::to_string(n_range) + " ranges)");
  }
  const comedi_range* r = comedi_get_range(dev, static_cast<unsigned>(subd), chan,
                                           static_cast<unsigned>(c.range_index));
  if (r == nullptr) return fail(at + ": comedi_get_range failed: " + reason());
  const lsampl_t maxdata = comedi_get_maxdata(dev, static_cast<unsigned>(subd), chan);
  if (maxdata == 0) return fail(at + ": comedi_get_maxdata failed: " + reason());
  const SignalRange want = c.range;
  const bool is_ma = want == SignalRange::kCurrent4to20mA;
  if ((is_ma && r->unit != UNIT_mA) || (!is_ma && r->unit != UNIT_volt)) {
    return fail(at + ": comedi range " + std::to_string(c.range_index) +
                " is in the wrong unit "
                "for '" +
                range_name(want) + "'");
  }
  return ComediIo::Resolved{static_cast<unsigned>(subd),
                            chan,
                            static_cast<unsigned>(c.range_index),
                            comedi_aref(c.aref),
                            *r,
                            maxdata,
                            ChannelScale(c)};
}

}  // namespace

double comedi_code_to_physical(lsampl_t code, const comedi_range& range,
                               lsampl_t maxdata) noexcept {
  comedi_range r = range;  // comedilib takes a non-const pointer in some versions
  return comedi_to_phys(code, &r, maxdata);
}

lsampl_t comedi_physical_to_code(double physical, const comedi_range& range,
                                 lsampl_t maxdata) noexcept {
  comedi_range r = range;
  if (!(physical >= r.min)) physical = r.min;  // also NaN: drive the safe low end
  if (physical > r.max) physical = r.max;
  return comedi_from_phys(physical, &r, maxdata);
}

unsigned comedi_aref(const std::string& name) noexcept {
  if (name == "common") return AREF_COMMON;
  if (name == "diff") return AREF_DIFF;
  if (name == "other") return AREF_OTHER;
  return AREF_GROUND;
}

namespace {

// A DIO line configured for one direction; subdevice -1 is the first DIO subdevice.
Expected<std::pair<unsigned, unsigned>> dio_line(comedi_t* dev, const std::string& device,
                                                 const DigitalLine& line, int direction,
                                                 const char* what) {
  int subd = line.subdevice;
  if (subd < 0) subd = comedi_find_subdevice_by_type(dev, COMEDI_SUBD_DIO, 0);
  if (subd < 0)
    return fail(device + ": no digital I/O subdevice for the " + what + ": " + reason());
  const auto s = static_cast<unsigned>(subd);
  const auto c = static_cast<unsigned>(line.channel);
  if (comedi_dio_config(dev, s, c, direction) < 0) {
    return fail(device + ": DIO subdevice " + std::to_string(subd) + " channel " +
                std::to_string(line.channel) + " (" + what + "): " + reason());
  }
  return std::pair{s, c};
}

}  // namespace

Expected<std::unique_ptr<ComediIo>> ComediIo::open(const std::string& device,
                                                   const std::vector<ChannelSettings>& inputs,
                                                   const std::vector<ChannelSettings>& outputs,
                                                   const DigitalLine& heartbeat_out,
                                                   const DigitalLine& heartbeat_in) {
  if (inputs.size() > kMaxChannels || outputs.size() > kMaxChannels) {
    return fail(device + ": at most " + std::to_string(kMaxChannels) + " channels per direction");
  }
  comedi_t* dev = comedi_open(device.c_str());
  if (dev == nullptr) return fail("cannot open DAQ device " + device + ": " + reason());
  // End codes convert to NaN, so the controller's NaN guard sees an out-of-range sensor.
  comedi_set_global_oor_behavior(COMEDI_OOR_NAN);
  std::unique_ptr<ComediIo> io(new ComediIo(dev, device));
  for (const auto& c : inputs) {
    if (auto ok = c.validate(device + ".input." + c.name); !ok) return ok.error();
    auto r = resolve(dev, device, c, COMEDI_SUBD_AI);
    if (!r) return r.error();
    io->in_.push_back(*r);
  }
  for (const auto& c : outputs) {
    if (auto ok = c.validate(device + ".output." + c.name); !ok) return ok.error();
    auto r = resolve(dev, device, c, COMEDI_SUBD_AO);
    if (!r) return r.error();
    io->out_.push_back(*r);
  }
  auto out = dio_line(dev, device, heartbeat_out, COMEDI_OUTPUT, "heartbeat output");
  if (!out) return out.error();
  auto in = dio_line(dev, device, heartbeat_in, COMEDI_INPUT, "heartbeat input");
  if (!in) return in.error();
  std::tie(io->dio_subdevice_out_, io->dio_channel_out_) = *out;
  std::tie(io->dio_subdevice_in_, io->dio_channel_in_) = *in;
  return io;
}

ComediIo::~ComediIo() {
  if (dev_ != nullptr) comedi_close(dev_);
}

IoStatus ComediIo::read_inputs(InputFrame& out, double /*t_s*/, std::int64_t /*now_ns*/) noexcept {
  ++counters_.reads;
  out.fresh = true;  // a card converts on every read
  out.age_ns = 0;
  for (std::size_t i = 0; i < in_.size(); ++i) {
    const Resolved& r = in_[i];
    lsampl_t code = 0;
    if (comedi_data_read(dev_, r.subdevice, r.channel, r.range_index, r.aref, &code) < 0) {
      ++counters_.errors;
      return IoStatus::kError;
    }
    const double phys = comedi_code_to_physical(code, r.range, r.maxdata);
    out.code[i] = code;
    out.flags[i] = 0;
    if (code == 0 || code == r.maxdata) {
      out.flags[i] |= kSaturated;
      ++counters_.saturated[i];
    }
    if (std::isnan(phys)) {
      out.flags[i] |= kNotANumber;
      ++counters_.nans[i];
    }
    out.value[i] = r.scale.to_engineering(phys);
  }
  unsigned bit = 0;
  if (comedi_dio_read(dev_, dio_subdevice_in_, dio_channel_in_, &bit) < 0) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  out.heartbeat = bit != 0;
  return IoStatus::kOk;
}

IoStatus ComediIo::read_heartbeat(bool& level) noexcept {
  unsigned bit = 0;
  if (comedi_dio_read(dev_, dio_subdevice_in_, dio_channel_in_, &bit) < 0) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  level = bit != 0;
  return IoStatus::kOk;
}

IoStatus ComediIo::write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                                 std::int64_t /*now_ns*/) noexcept {
  for (std::size_t i = 0; i < out_.size(); ++i) {
    const Resolved& r = out_[i];
    const lsampl_t code = comedi_physical_to_code(r.scale.to_physical(eng[i]), r.range, r.maxdata);
    if (comedi_data_write(dev_, r.subdevice, r.channel, r.range_index, r.aref, code) < 0) {
      ++counters_.errors;
      return IoStatus::kError;
    }
  }
  if (comedi_dio_write(dev_, dio_subdevice_out_, dio_channel_out_, heartbeat ? 1u : 0u) < 0) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  ++counters_.frames_written;
  return IoStatus::kOk;
}

}  // namespace hil::daq
