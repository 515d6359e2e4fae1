#pragma once
// The console of a running process: a thread that takes live changes from the scope server
// over a local socket, validates each like the configuration (LiveConfig), hands it to the loop
// through the LiveInbox (lock-free; the loop applies it at its next sample boundary) and
// answers with the run time at which it was applied. Real time only; the loop never waits for
// it. The socket is in the abstract namespace and answers only processes of the same user.
//
// Protocol: one request line, one JSON answer line, then the connection closes.
//   get            -> {"ok":true,"role":..,"values":{key:value..},"changes":[..],"sensors":[..],
//                      "live_keys":[..],"laws":[{"name":..,"summary":..,"keys":[..]}..]}
//   check KEY=VAL  -> {"ok":true} | {"ok":false,"error":".."}
//   set KEY=VAL    -> {"ok":true,"applied_s":t,"change":n} | {"ok":false,"error":".."}
//   undo N         -> the same: takes back live change N if it is the last one (the relay
//                     undoes its first side when the second refuses, so the sides agree)
#include <spdlog/spdlog.h>

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "core/expected.hpp"
#include "experiment/config.hpp"
#include "experiment/live_settings.hpp"
#include "rig/live_inbox.hpp"

namespace hil::rig {

/// @nonrt The console socket's name (abstract namespace, without the leading NUL) of a role of
/// the rig instance.
std::string console_socket_name(const std::string& shm_prefix, const std::string& instance,
                                const std::string& role);

/// @nonrt One request to a console socket; the answer line, or an error naming the socket.
Expected<std::string> console_request(const std::string& socket_name, const std::string& line,
                                      double timeout_s);

class Console {
 public:
  /// @nonrt Binds the socket and starts the thread. inbox and cfg outlive the console.
  static Expected<std::unique_ptr<Console>> start(const ExperimentSettings& cfg, const char* role,
                                                  LiveInbox& inbox,
                                                  std::shared_ptr<spdlog::logger> log);
  Console(const Console&) = delete;
  Console& operator=(const Console&) = delete;
  ~Console();

  /// @nonrt Answers one request line (also what the thread does per connection).
  std::string answer(const std::string& line);

 private:
  Console(LiveConfig live, LiveSettings current, const char* role, LiveInbox& inbox,
          std::shared_ptr<spdlog::logger> log, int fd);
  void serve();
  std::string undo(const std::string& arg);
  std::string applied_answer(std::size_t n, const std::string& arg);
  [[nodiscard]] std::string spent_answer() const;
  LiveConfig live_;
  LiveSettings current_;
  std::string role_;
  LiveInbox& inbox_;
  std::shared_ptr<spdlog::logger> log_;
  int fd_;
  std::size_t last_change_ = 0;  // the inbox number of the last live change, 0: none to undo
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace hil::rig
