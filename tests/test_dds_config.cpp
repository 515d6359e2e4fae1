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

// The table text each host publishes, and what a peer's differs in, signal by signal.
TEST(DdsTable, TheDifferenceNamesEachSignalThatDiffers) {
  std::vector<hil::daq::ChannelSettings> s(2), c(1);
  s[0].name = "position";
  s[0].unit = "m";
  s[0].eng_min = -0.25;
  s[0].eng_max = 0.25;
  s[1].name = "p_a";
  s[1].unit = "Pa";
  s[1].eng_min = 0.0;
  s[1].eng_max = 3e7;
  c[0].name = "valve_current";
  c[0].unit = "mA";
  c[0].eng_min = -12.0;
  c[0].eng_max = 12.0;
  const std::string ours = hil::daq::signal_table_text(s, c);
  EXPECT_EQ(ours,
            "sensor position [m] -0.25..0.25 pm10v\nsensor p_a [Pa] 0..30000000 pm10v\n"
            "command valve_current [mA] -12..12 pm10v\n");
  EXPECT_EQ(hil::daq::signal_table_difference(ours, ours), "");
  auto wider = s;
  wider[1].eng_max = 4e7;
  EXPECT_EQ(hil::daq::signal_table_difference(ours, hil::daq::signal_table_text(wider, c)),
            "sensor 'p_a': here [Pa] 0..30000000 pm10v, on the peer [Pa] 0..40000000 pm10v");
  const std::vector<hil::daq::ChannelSettings> swapped = {s[1], s[0]};
  EXPECT_EQ(hil::daq::signal_table_difference(ours, hil::daq::signal_table_text(swapped, c)),
            "sensor 'position' in another place (here 1, on the peer 2); sensor 'p_a' in another "
            "place (here 2, on the peer 1)");
  const std::vector<hil::daq::ChannelSettings> fewer = {s[0]};
  EXPECT_EQ(hil::daq::signal_table_difference(ours, hil::daq::signal_table_text(fewer, c)),
            "sensor 'p_a' only here");
  EXPECT_EQ(hil::daq::signal_table_difference(hil::daq::signal_table_text(fewer, c), ours),
            "sensor 'p_a' only on the peer");
}
