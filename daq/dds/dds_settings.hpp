#pragma once
// [wire.dds]: the settings of the wire over DDS, apart from the bridge, so that the experiment
// loader reads and checks them without including the bridge.
#include <string>
#include <vector>

#include "core/expected.hpp"

namespace hil::daq {

/// [wire.dds]
struct DdsSettings {
  int domain_id = 0;
  std::string interface;                    ///< network interface ("": Cyclone's choice)
  std::vector<std::string> peers;           ///< unicast peers, for networks without multicast
  std::string topic_prefix = "rt/ehs_hil";  ///< topics: <prefix>/<instance>/sensors|command
  bool quantize = true;  ///< false: engineering values, no DAC/ADC stage (no analog rig)
  /// A jitter buffer: each sample is played out on the local wire its configured delay after
  /// its source instant (wire.sensor_delay_us, wire.command_delay_us); false: at its arrival.
  bool playout = true;
  /// The two hosts' clocks agree (one host, network namespaces, PTP); false: the offset is
  /// estimated from the fastest transit (PlayoutClock).
  bool synchronized_clocks = true;

  /// @nonrt Rejects bad values, naming the key (wire.dds.*).
  [[nodiscard]] Expected<void> validate() const;
};

}  // namespace hil::daq
