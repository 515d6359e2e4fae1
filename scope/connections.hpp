#pragma once
// The scope server's connections, each on a thread of its own with blocking I/O, and what keeps
// one bad client from hurting the others: no exception leaves a connection's thread (every
// Beast call is the non-throwing form, and the thread catches what routing might throw), at
// most Options::max_connections at once (the rest get 503 at once), and deadlines that a
// watchdog enforces by shutting the socket down: a whole request within request_timeout_s
// (idle keep-alive included, so a client sending a byte at a time or nothing is cut off), each
// response or WebSocket message taken within send_timeout_s (a client that never reads).
#include <boost/asio/ip/tcp.hpp>

#include <atomic>
#include <cstdint>
#include <mutex>
#include <set>
#include <thread>

#include "scope/scope_hub.hpp"
#include "scope/scope_options.hpp"

namespace hil::scope {

class Connections {
 public:
  Connections(const Options& o, Hub& hub);
  ~Connections();
  /// Serves a new connection on a thread of its own, or refuses it with 503 when full.
  void take(boost::asio::ip::tcp::socket socket);
  /// Connections open now.
  [[nodiscard]] std::size_t open() const;

  /// One connection's deadline: the watchdog shuts its socket down once it passes.
  struct Watched {
    int fd = -1;
    std::atomic<std::int64_t> deadline_ns{0};  ///< CLOCK_MONOTONIC; 0: none armed
  };

 private:
  void serve(boost::asio::ip::tcp::socket& socket, Watched& w);
  void serve_websocket(boost::asio::ip::tcp::socket& socket, Watched& w, const void* request);
  /// A client of the Foxglove WebSocket protocol (scope/foxglove_session.hpp), on any path.
  void serve_foxglove(boost::asio::ip::tcp::socket& socket, Watched& w, const void* request);
  void watch();
  void arm(Watched& w, double seconds) const;

  const Options& o_;
  Hub& hub_;
  mutable std::mutex m_;
  std::set<Watched*> watched_;  // under m_: a socket is shut down only while registered
  std::atomic<bool> stop_{false};
  std::thread watchdog_;
};

}  // namespace hil::scope
