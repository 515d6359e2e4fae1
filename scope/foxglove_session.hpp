#pragma once
// One client of the Foxglove WebSocket protocol (foxglove.websocket.v1, the protocol of
// @foxglove/ws-protocol that Foxglove and Lichtblick connect with): the rig's live signals as
// channels, one per signal group of each side (the MCAP recording's: /controller/sensors, ...),
// each a ROS 2 message definition encoded as CDR, from the same taps as the page's charts
// (rig.scope_decimation). The client subscribes to channels; each tap sample then goes to it as
// a message whose timestamp is the sample's rig time. Read-only: the server offers no client
// publishing, parameters or services, and answers what it does not serve with a status error.
// The hub feeds it (HubListener) and its connection's threads read from and write to it; its
// queue is bounded (a slow client loses the oldest samples, never the advertisements).
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "scope/scope_hub.hpp"

namespace hil::scope {

class FoxgloveSession final : public HubListener {
 public:
  static constexpr const char* kSubprotocol = "foxglove.websocket.v1";
  static constexpr std::size_t kMaxQueued = 4096;  ///< messages waiting for the client
  static constexpr std::size_t kMaxSubscriptions = 256;

  explicit FoxgloveSession(std::string instance);

  void columns(std::size_t side, const std::vector<std::string>& columns) override;
  void rows(std::size_t side, const std::vector<std::vector<double>>& rows) override;

  /// A text message from the client (subscribe, unsubscribe; anything else: a status error).
  void client_text(std::string_view text);
  /// A binary message from the client: this server takes none.
  void client_binary();

  struct Message {
    bool binary = false;
    std::string data;
  };
  /// Waits for the next message to send; false once closed.
  bool next(Message& m);
  void close();
  /// Samples not sent because the client was slow.
  [[nodiscard]] std::uint64_t dropped();

 private:
  struct Channel {
    std::uint32_t id = 0;
    std::string topic, schema_name, schema;
    std::vector<std::size_t> columns;
    int time_column = -1;
  };
  void push_locked(Message m);
  void status_locked(int level, const std::string& message);
  void advertise_locked(const std::vector<Channel>& channels);

  std::mutex m_;
  std::condition_variable cv_;
  std::deque<Message> queue_;
  bool closed_ = false;
  std::uint64_t dropped_ = 0;
  std::string instance_;
  std::vector<std::string> side_columns_[2];
  std::vector<Channel> channels_[2];
  std::map<std::uint32_t, std::uint32_t> subscriptions_;  // subscription id -> channel id
  std::uint32_t next_channel_ = 1;
};

}  // namespace hil::scope
