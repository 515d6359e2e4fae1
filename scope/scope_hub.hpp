#pragma once
// The tap hub: reads the two processes' telemetry taps (rig/scope_tap.hpp), keeps the last
// seconds and broadcasts new samples to the pages' WebSockets 20 times a second. It attaches by
// instance name and follows the rig when it stops and starts again.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "rig/scope_tap.hpp"

namespace hil::scope {

/// A WebSocket client's outgoing messages; the hub fills it, the client's thread sends.
struct Outbox {
  static constexpr std::size_t kMaxQueued = 200;  ///< a slow client loses old updates
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::string> queue;
  bool closed = false;
  void push(std::string msg);
};

/// A live stream of the taps in another protocol (the Foxglove WebSocket's): told each side's
/// columns when they change (empty: the side's process went) and handed each tick's new rows,
/// both under the hub's lock.
class HubListener {
 public:
  virtual ~HubListener() = default;
  virtual void columns(std::size_t side, const std::vector<std::string>& columns) = 0;
  virtual void rows(std::size_t side, const std::vector<std::vector<double>>& rows) = 0;
};

class Hub {
 public:
  static constexpr std::size_t kHistoryRows = 2000;  ///< 20 s at 100 samples a second
  Hub(std::string prefix, std::string instance);
  /// Until stop: attach to taps that appear, drain them, broadcast.
  void run(const std::atomic<bool>& stop);
  /// A new client, whose outbox starts with the columns and the history.
  std::shared_ptr<Outbox> join();
  void leave(const std::shared_ptr<Outbox>& box);
  /// A stream's client: told the columns of the sides attached now, then fed as they change.
  void listen(const std::shared_ptr<HubListener>& listener);
  void unlisten(const std::shared_ptr<HubListener>& listener);
  /// {instance, plant:{attached,samples,dropped,generation}, controller:{..}, clients}
  std::string status();

 private:
  struct Side {
    std::unique_ptr<hil::rig::ScopeReader> reader;
    std::deque<std::vector<double>> history;
    std::uint64_t total = 0;
    std::uint64_t generation = 0;
  };
  void attach();
  void tick();
  std::string hello_locked() const;
  void broadcast_locked(const std::string& msg);

  std::string prefix_, instance_;
  std::mutex m_;
  Side side_[2];
  std::set<std::shared_ptr<Outbox>> clients_;
  std::set<std::shared_ptr<HubListener>> listeners_;
};

}  // namespace hil::scope
