#pragma once
// The comedi backend behind wire.kind = "comedi", without comedilib's types: comedilib is
// optional at build time, and a build without it says so when a card is asked for.
#include <memory>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "daq/analog_io.hpp"

namespace hil::daq {

/// True when this build has comedilib (Debian libcomedi-dev).
bool comedi_available() noexcept;

/// @nonrt Opens a comedi device with these channels; without comedilib, an error that names
/// the missing package.
Expected<std::unique_ptr<AnalogIo>> open_comedi(const std::string& device,
                                                const std::vector<ChannelSettings>& inputs,
                                                const std::vector<ChannelSettings>& outputs,
                                                const DigitalLine& heartbeat_out,
                                                const DigitalLine& heartbeat_in);

}  // namespace hil::daq
