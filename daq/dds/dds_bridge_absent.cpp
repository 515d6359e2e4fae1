// The DDS bridge of a build without Cyclone DDS: wire.kind = "dds" is refused, naming the
// package that brings it.
#include "daq/dds/dds_bridge.hpp"

namespace hil::daq {

bool dds_available() noexcept { return false; }
struct DdsBridge::Impl {};
DdsBridge::DdsBridge(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
DdsBridge::~DdsBridge() = default;
Expected<std::unique_ptr<DdsBridge>> DdsBridge::start(const DdsSettings&, const std::string&,
                                                      const std::string&, shm::Side,
                                                      const std::vector<ChannelSettings>&,
                                                      const std::vector<ChannelSettings>&,
                                                      std::int64_t, std::int64_t, std::int64_t, int,
                                                      const std::string&) {
  return fail(
      "wire.kind = \"dds\": this build has no Cyclone DDS (install Debian's cyclonedds-dev and "
      "rebuild: scripts/setup.sh)");
}
DdsCounters DdsBridge::counters() const { return {}; }
std::string DdsBridge::refusal() const { return ""; }
bool DdsBridge::realtime() const { return false; }
std::string DdsBridge::describe() const { return ""; }

}  // namespace hil::daq
