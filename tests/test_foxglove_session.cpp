// The scope's Foxglove protocol session, without a socket: what a client is sent for the
// columns of a side and its rows, what it may ask (subscribe, unsubscribe) and what is refused,
// the bounded queue; and the JSON reader that parses the client's untrusted text.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <string>

#include "rig/record_groups.hpp"
#include "scope/foxglove_session.hpp"
#include "scope/json_value.hpp"

using hil::scope::FoxgloveSession;
using hil::scope::JsonValue;
using hil::scope::parse_json;

namespace {

std::vector<FoxgloveSession::Message> drain(FoxgloveSession& s, std::size_t n) {
  std::vector<FoxgloveSession::Message> out;
  FoxgloveSession::Message m;
  while (out.size() < n && s.next(m)) out.push_back(m);
  return out;
}

const std::vector<std::string> kColumns = {"k", "t_s", "x1_m", "x2_m_s", "u_ma"};

}  // namespace

TEST(JsonValue, ParsesWhatClientsSendAndRefusesTheRest) {
  auto v =
      parse_json(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":7}],"s":"a\"b\u0041"})");
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->get("op")->text, "subscribe");
  EXPECT_EQ(v->get("subscriptions")->items[0].get("channelId")->index(1e9), 7);
  EXPECT_EQ(v->get("s")->text, "a\"bA");
  EXPECT_EQ(parse_json("1.5")->index(10), -1);  // not an integer
  EXPECT_EQ(parse_json("-1")->index(10), -1);   // negative
  EXPECT_EQ(parse_json("11")->index(10), -1);   // beyond the bound
  for (const char* bad : {"", "{", "[1,]", "{\"a\" 1}", "\"\x01\"", "nul", "1e999", "{} x",
                          "[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]"}) {
    EXPECT_FALSE(parse_json(bad).has_value()) << bad;
  }
}

TEST(FoxgloveSession, AdvertisesGroupsAndSendsSubscribedRowsAsCdr) {
  FoxgloveSession s("test");
  s.columns(1, kColumns);  // the controller
  auto hello = drain(s, 2);
  ASSERT_EQ(hello.size(), 2u);
  EXPECT_NE(hello[0].data.find("\"op\":\"serverInfo\""), std::string::npos);
  const auto advertise = parse_json(hello[1].data);
  ASSERT_TRUE(advertise.has_value());
  const auto& channels = advertise->get("channels")->items;
  ASSERT_EQ(channels.size(), 3u);  // timing, sensors, commands
  long long sensors = -1;
  for (const auto& c : channels) {
    if (c.get("topic")->text == "/controller/sensors") sensors = c.get("id")->index(1e9);
    EXPECT_EQ(c.get("encoding")->text, "cdr");
    EXPECT_EQ(c.get("schemaEncoding")->text, "ros2msg");
  }
  ASSERT_GT(sensors, 0);
  s.client_text(R"({"op":"subscribe","subscriptions":[{"id":9,"channelId":)" +
                std::to_string(sensors) + "}]}");
  s.rows(1, {{1.0, 0.25, 0.001, -0.5, 3.0}});
  s.rows(0, {{1.0, 0.25, 0.001, -0.5, 3.0}});  // the plant: nothing subscribed there
  auto data = drain(s, 1);
  ASSERT_EQ(data.size(), 1u);
  ASSERT_TRUE(data[0].binary);
  const std::string& d = data[0].data;
  ASSERT_EQ(d.size(), 1u + 4 + 8 + 4 + 2 * 8);
  EXPECT_EQ(d[0], '\x01');
  std::uint32_t sub = 0;
  std::uint64_t stamp = 0, x1 = 0, x2 = 0;
  std::memcpy(&sub, d.data() + 1, 4);
  std::memcpy(&stamp, d.data() + 5, 8);
  std::memcpy(&x1, d.data() + 17, 8);
  std::memcpy(&x2, d.data() + 25, 8);
  EXPECT_EQ(sub, 9u);
  EXPECT_EQ(stamp, 250000000u);  // t_s, in ns
  EXPECT_EQ(std::bit_cast<double>(x1), 0.001);
  EXPECT_EQ(std::bit_cast<double>(x2), -0.5);
  // unsubscribed: no more data
  s.client_text(R"({"op":"unsubscribe","subscriptionIds":[9]})");
  s.rows(1, {{2.0, 0.26, 0.0, 0.0, 0.0}});
  s.client_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]})");
  auto after = drain(s, 1);
  ASSERT_EQ(after.size(), 1u);
  EXPECT_FALSE(after[0].binary);  // the unknown channel's status, not a sample
  EXPECT_NE(after[0].data.find("\"op\":\"status\""), std::string::npos);
}

TEST(FoxgloveSession, RefusesWhatItDoesNotServeAndBoundsItsQueue) {
  FoxgloveSession s("test");
  s.client_text("not json");
  s.client_text(R"({"op":"clientAdvertise","channels":[]})");
  s.client_binary();
  auto m = drain(s, 4);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_NE(m[1].data.find("not a message of the protocol"), std::string::npos);
  EXPECT_NE(m[2].data.find("read-only"), std::string::npos);
  EXPECT_NE(m[3].data.find("takes no client messages"), std::string::npos);
  s.columns(0, kColumns);
  auto adv = drain(s, 1);
  const auto channels = parse_json(adv[0].data)->get("channels")->items;
  s.client_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" +
                std::to_string(channels[0].get("id")->index(1e9)) + "}]}");
  std::vector<std::vector<double>> rows(FoxgloveSession::kMaxQueued + 100, {0, 1, 2, 3, 4});
  s.rows(0, rows);
  EXPECT_EQ(s.dropped(), 100u);
  // the columns change (a new run): unadvertised, then advertised anew, never dropped
  s.columns(0, {"k", "t_s", "x1_m"});
  std::size_t text = 0;
  FoxgloveSession::Message x;
  for (std::size_t i = 0; i < FoxgloveSession::kMaxQueued && s.next(x); ++i) text += !x.binary;
  EXPECT_EQ(text, 2u);
  s.close();
  EXPECT_FALSE(s.next(x));
}

TEST(RecordGroups, AMultiAxisRunsSignalsGoOnAChannelPerAxisAndThePoseOnItsOwn) {
  using hil::rig::controller_group;
  using hil::rig::plant_group;
  EXPECT_EQ(plant_group("position_a1"), "axis_a1");
  EXPECT_EQ(plant_group("load_pressure_left"), "axis_left");
  EXPECT_EQ(plant_group("force_a6"), "axis_a6");
  EXPECT_EQ(plant_group("pose_roll"), "pose");
  EXPECT_EQ(plant_group("x1_m"), "state");
  EXPECT_EQ(controller_group("sensor_spool_a3"), "axis_a3");
  EXPECT_EQ(controller_group("command_valve_current_right"), "axis_right");
  // the single-axis tables' signals stay where they were
  EXPECT_EQ(controller_group("sensor_p_a"), "sensors");
  EXPECT_EQ(controller_group("command_spool_setpoint_m"), "commands");
  EXPECT_EQ(controller_group("sensor_position_"), "sensors");  // no leg name
}
