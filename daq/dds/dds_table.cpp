#include "daq/dds/dds_table.hpp"

#include <cstdio>

#include "wire_sample.h"

namespace hil::daq {

TableTopics::TableTopics() : sample_(std::make_unique<ehs_hil_msg_dds__SignalTable_>()) {}
TableTopics::~TableTopics() = default;  // the entities go with the participant

void TableTopics::open(dds_entity_t participant, const std::string& out_topic,
                       const std::string& in_topic, std::uint64_t fingerprint,
                       const std::string& text) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t out = dds_create_topic(participant, &ehs_hil_msg_dds__SignalTable__desc,
                                            (out_topic + "_table").c_str(), q, nullptr);
  const dds_entity_t in = dds_create_topic(participant, &ehs_hil_msg_dds__SignalTable__desc,
                                           (in_topic + "_table").c_str(), q, nullptr);
  if (out > 0) writer_ = dds_create_writer(participant, out, q, nullptr);
  if (in > 0) reader_ = dds_create_reader(participant, in, q, nullptr);
  dds_delete_qos(q);
  sample_->fingerprint = fingerprint;
  std::snprintf(sample_->text, sizeof sample_->text, "%s", text.c_str());
  if (writer_ > 0) (void)dds_write(writer_, sample_.get());
}

std::string TableTopics::read_peer(std::uint64_t f) {
  if (reader_ <= 0) return "";
  void* samples[1] = {sample_.get()};
  dds_sample_info_t info[1];
  while (dds_read(reader_, samples, info, 1, 1) > 0) {
    if (info[0].valid_data && sample_->fingerprint == f) {
      sample_->text[sizeof sample_->text - 1] = '\0';  // the peer's bytes: bounded before use
      return sample_->text;
    }
    (void)dds_take(reader_, samples, info, 1, 1);  // another table: not this peer's
  }
  return "";
}

}  // namespace hil::daq
