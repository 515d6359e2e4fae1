#pragma once
// What the scope server was started with; read by every part of it.
#include <string>

namespace hil::scope {

inline const char* const kRoles[] = {"plant", "controller"};

struct Options {
  std::string instance = "default";
  std::string prefix = "ehs-hil";
  std::string listen = "127.0.0.1";
  unsigned short port = 8080;
  std::string www;
  std::string dygraphs = "/usr/share/javascript/dygraphs";
  std::string runs = "runs";
  std::string token;  ///< required of a change when listening beyond localhost ("": none)
  std::size_t max_connections = 512;  ///< more at once are refused with 503
  double request_timeout_s = 5.0;     ///< to send a whole request (idle keep-alive included)
  double send_timeout_s = 5.0;        ///< for a client to take one response or message
};

}  // namespace hil::scope
