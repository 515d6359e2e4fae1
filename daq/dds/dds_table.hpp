#pragma once
// Each host's signal table on the network: published once, as text (signal_table_text), on
// <topic>_table, reliable and transient-local (a host that joins later still gets it), and read
// back from a peer whose samples carry another fingerprint, so that the refusal names what
// differs (signal_table_difference).
#include <cstdint>
#include <dds/dds.h>
#include <memory>
#include <string>

struct ehs_hil_msg_dds__SignalTable_;  // wire_sample.idl's SignalTable_

namespace hil::daq {

class TableTopics {
 public:
  TableTopics();
  ~TableTopics();
  TableTopics(const TableTopics&) = delete;
  TableTopics& operator=(const TableTopics&) = delete;
  /// @nonrt Creates both topics on the participant and publishes this host's table; a topic
  /// that cannot be made leaves the refusal without the comparison.
  void open(dds_entity_t participant, const std::string& out_topic, const std::string& in_topic,
            std::uint64_t fingerprint, const std::string& text);
  /// @nonrt The peer's table of fingerprint f if it has come ("" if not). One thread only.
  [[nodiscard]] std::string read_peer(std::uint64_t f);

 private:
  dds_entity_t writer_ = 0, reader_ = 0;
  std::unique_ptr<ehs_hil_msg_dds__SignalTable_> sample_;  // 4 kB: not on a thread's stack
};

}  // namespace hil::daq
