// The wire over DDS as it is configured: its topics' names and the domain configuration Cyclone
// DDS is given (interface, peers, the real-time threads).
#include <gtest/gtest.h>

#include <string>

#include "daq/dds/dds_bridge.hpp"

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
