#pragma once
// Real DAQ cards through comedilib, the open Linux DAQ driver interface: the same AnalogIo as the
// virtual wire, so that swapping one for the other is a change of `wire.kind` in the config.
// Conversions use comedilib's own range functions (comedi_to_phys / comedi_from_phys).
#include <comedilib.h>

#include <memory>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "daq/analog_io.hpp"

namespace hil::daq {

/// @rt comedilib's conversion of a raw code to the physical value (V or mA); NaN when the code
/// is an end code and comedilib's out-of-range behaviour is COMEDI_OOR_NAN.
double comedi_code_to_physical(lsampl_t code, const comedi_range& range, lsampl_t maxdata) noexcept;
/// @rt comedilib's conversion of a physical value to the nearest code, clamped.
lsampl_t comedi_physical_to_code(double physical, const comedi_range& range,
                                 lsampl_t maxdata) noexcept;

/// Analog I/O on a comedi device (/dev/comediN): one-shot comedi_data_read/_write per channel
/// per period, which every comedi analog card supports.
class ComediIo final : public AnalogIo {
 public:
  /// @nonrt Opens device, resolves every channel's subdevice, range and reference; each failure
  /// names the device, the channel and comedilib's reason.
  /// heartbeat_out / heartbeat_in: the DIO lines this computer toggles and reads (the rig's
  /// watchdog lines, wired out-to-in between the two cards).
  static Expected<std::unique_ptr<ComediIo>> open(const std::string& device,
                                                  const std::vector<ChannelSettings>& inputs,
                                                  const std::vector<ChannelSettings>& outputs,
                                                  const DigitalLine& heartbeat_out,
                                                  const DigitalLine& heartbeat_in);
  ~ComediIo() override;
  ComediIo(const ComediIo&) = delete;
  ComediIo& operator=(const ComediIo&) = delete;

  IoStatus read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept override;
  IoStatus write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                         std::int64_t now_ns) noexcept override;
  IoStatus read_heartbeat(bool& level) noexcept override;
  [[nodiscard]] std::size_t input_count() const noexcept override { return in_.size(); }
  [[nodiscard]] std::size_t output_count() const noexcept override { return out_.size(); }
  [[nodiscard]] const WireCounters& counters() const noexcept override { return counters_; }

  /// A channel resolved on the device.
  struct Resolved {
    unsigned subdevice;
    unsigned channel;
    unsigned range_index;
    unsigned aref;
    comedi_range range;  // copied: comedilib's pointer is only valid while the device is open
    lsampl_t maxdata;
    ChannelScale scale;
  };

 private:
  ComediIo(comedi_t* dev, std::string device) : dev_(dev), device_(std::move(device)) {}
  comedi_t* dev_;
  std::string device_;
  std::vector<Resolved> in_;
  std::vector<Resolved> out_;
  unsigned dio_subdevice_out_ = 0, dio_channel_out_ = 0;
  unsigned dio_subdevice_in_ = 0, dio_channel_in_ = 0;
  WireCounters counters_{};
};

/// @nonrt Parses an aref name to comedilib's AREF_* constant.
unsigned comedi_aref(const std::string& name) noexcept;

}  // namespace hil::daq
