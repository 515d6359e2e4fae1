// The wire over DDS as it is configured: its topics' names and the domain configuration Cyclone
// DDS is given (interface, peers, the real-time threads).
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "daq/dds/dds_bridge.hpp"
#include "experiment/config.hpp"

using namespace hil;

TEST(DdsTopics, NamedForRos2) {
  daq::DdsSettings d;
  EXPECT_EQ(daq::dds_topic(d, "bench-2", true), "rt/ehs_hil/bench_2/sensors");
  EXPECT_EQ(daq::dds_topic(d, "default", false), "rt/ehs_hil/default/command");
}

TEST(DdsDomainConfig, InterfacePeersAndRealtimeThreads) {
  const std::string plain = daq::dds_domain_config("veth0", {"10.0.0.2"});
  EXPECT_NE(plain.find("<NetworkInterface name=\"veth0\"/>"), std::string::npos) << plain;
  EXPECT_NE(plain.find("<Peer address=\"10.0.0.2\"/>"), std::string::npos) << plain;
  EXPECT_EQ(plain.find("<Threads>"), std::string::npos) << plain;
  // Real time: the engine's one receive thread and its delivery and timed-event threads, each
  // by a name the engine knows (an unknown one fails the domain), at the asked priority.
  const std::string rt = daq::dds_domain_config("", {}, 70);
  EXPECT_NE(rt.find("<MultipleReceiveThreads>false</MultipleReceiveThreads>"), std::string::npos);
  for (const char* name : {"recv", "dq.user", "tev"}) {
    const std::string thread = std::string("<Thread name=\"") + name +
                               "\"><Scheduling><Class>realtime</Class><Priority>70</Priority>";
    EXPECT_NE(rt.find(thread), std::string::npos) << name << ": " << rt;
  }
  EXPECT_EQ(rt.find("recvUC"), std::string::npos);
}

// The fingerprint both hosts of a DDS wire carry: the same tables give the same, and any
// difference of direction, order, name, unit, span or range another.
TEST(SignalTableFingerprint, DiffersWithAnyDifferenceOfTheTable) {
  const auto cfg = hil::rig::load_experiment(
      std::string(HIL_SOURCE_DIR) + "/config/experiments/adaptive.toml", {});
  ASSERT_TRUE(cfg) << cfg.error().message;
  const auto& s = cfg->wire.sensors;
  const auto& c = cfg->wire.command;
  const std::uint64_t f = hil::daq::signal_table_fingerprint(s, c);
  EXPECT_EQ(f, hil::daq::signal_table_fingerprint(s, c));
  std::vector<std::uint64_t> others;
  others.push_back(hil::daq::signal_table_fingerprint(c, s));  // directions swapped
  auto swapped = s;
  std::swap(swapped[0], swapped[1]);
  others.push_back(hil::daq::signal_table_fingerprint(swapped, c));
  for (int field = 0; field < 4; ++field) {
    auto changed = s;
    if (field == 0) changed[2].name = "load_pressure2";
    if (field == 1) changed[2].unit = "bar";
    if (field == 2) changed[2].eng_max *= 1.0000001;
    if (field == 3) changed[2].range = hil::daq::SignalRange::kUnipolar10V;
    others.push_back(hil::daq::signal_table_fingerprint(changed, c));
  }
  auto fewer = s;
  fewer.pop_back();
  others.push_back(hil::daq::signal_table_fingerprint(fewer, c));
  for (std::size_t i = 0; i < others.size(); ++i) EXPECT_NE(others[i], f) << i;
  EXPECT_EQ(hil::daq::fingerprint_text(0x1f), "0x000000000000001f");
}
