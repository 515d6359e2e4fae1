#include "daq/comedi_backend.hpp"

#if HIL_HAVE_COMEDI
#include "daq/comedi_io.hpp"
#endif

namespace hil::daq {

bool comedi_available() noexcept { return HIL_HAVE_COMEDI != 0; }

Expected<std::unique_ptr<AnalogIo>> open_comedi(const std::string& device,
                                                const std::vector<ChannelSettings>& inputs,
                                                const std::vector<ChannelSettings>& outputs,
                                                const DigitalLine& heartbeat_out,
                                                const DigitalLine& heartbeat_in) {
#if HIL_HAVE_COMEDI
  auto io = ComediIo::open(device, inputs, outputs, heartbeat_out, heartbeat_in);
  if (!io) return io.error();
  return std::unique_ptr<AnalogIo>(std::move(*io));
#else
  (void)inputs;
  (void)outputs;
  (void)heartbeat_out;
  (void)heartbeat_in;
  return fail("wire.kind = \"comedi\" (" + device +
              "): this build has no comedilib; install Debian's libcomedi-dev and rebuild");
#endif
}

}  // namespace hil::daq
