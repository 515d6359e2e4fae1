// scope_server: the live scope of a running rig, in the browser. It reads the two processes'
// telemetry taps (rig/scope_tap.hpp: shared memory, overwrite-oldest, filled by their writer
// threads, never by the loops) through the hub (scope_hub.hpp), and serves a page (scope/www,
// charts by Debian's dygraphs) with HTTP and a WebSocket that pushes new samples 20 times a
// second (routes.hpp, connections.hpp). It attaches by instance name, follows the rig when it
// stops and starts again, and can come and go at any time: the rig never waits for it. The same
// page shows a finished run folder from its CSV files. Its console sends live changes to the
// processes' consoles (change_relay.hpp); beyond localhost a change needs the token printed at
// start.
#include <CLI/CLI.hpp>
#include <boost/asio/ip/tcp.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "scope/connections.hpp"
#include "scope/scope_hub.hpp"
#include "scope/scope_options.hpp"

namespace net = boost::asio;
using tcp = net::ip::tcp;
namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};

// 128 random bits as hex, or "" if /dev/urandom cannot be read.
std::string random_token() {
  std::ifstream urandom("/dev/urandom", std::ios::binary);
  unsigned char bytes[16] = {};
  urandom.read(reinterpret_cast<char*>(bytes), sizeof bytes);
  if (!urandom) return "";
  std::string token;
  char hex[3];
  for (unsigned char b : bytes) {
    std::snprintf(hex, sizeof hex, "%02x", b);
    token += hex;
  }
  return token;
}

}  // namespace

int main(int argc, char** argv) {
  hil::scope::Options o;
  CLI::App app{"Live scope and console of a running rig in the browser", "scope_server"};
  app.add_option("--instance", o.instance, "Rig instance (rig.instance)")->capture_default_str();
  app.add_option("--prefix", o.prefix, "Shared-memory prefix (rig.shm_prefix)")
      ->capture_default_str();
  app.add_option("--listen", o.listen, "Address to listen on")->capture_default_str();
  app.add_option("--port", o.port, "TCP port")->capture_default_str();
  app.add_option("--www", o.www, "The page's folder (scope/www)")->required();
  app.add_option("--dygraphs", o.dygraphs, "Debian's dygraphs folder")->capture_default_str();
  app.add_option("--runs", o.runs, "Run folders to browse")->capture_default_str();
  app.add_option("--max-connections", o.max_connections,
                 "Connections at once; more are refused with 503")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  app.add_option("--request-timeout", o.request_timeout_s,
                 "Seconds a client has to send a whole request")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  app.add_option("--send-timeout", o.send_timeout_s,
                 "Seconds a client has to take one response or message")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  std::string token;
  app.add_option("--token", token,
                 "The token a change needs beyond localhost (default: a random one, printed)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (!fs::exists(fs::path(o.www) / "index.html")) {
    std::fprintf(stderr, "scope_server: --www %s: no index.html there\n", o.www.c_str());
    return 2;
  }
  if (!fs::exists(fs::path(o.dygraphs) / "dygraph.min.js")) {
    std::fprintf(stderr,
                 "scope_server: --dygraphs %s: no dygraph.min.js (Debian package libjs-dygraphs)\n",
                 o.dygraphs.c_str());
    return 2;
  }
  boost::system::error_code addr_ec;
  const auto addr = net::ip::make_address(o.listen, addr_ec);
  if (addr_ec) {
    std::fprintf(stderr, "scope_server: --listen %s: not an IP address\n", o.listen.c_str());
    return 2;
  }
  // Beyond localhost a change needs a token: the one given, or 128 random bits.
  if (!addr.is_loopback()) {
    o.token = token.empty() ? random_token() : token;
    if (o.token.empty()) {
      std::fprintf(stderr, "scope_server: cannot read /dev/urandom for the token\n");
      return 2;
    }
  }
  net::io_context ioc;
  tcp::acceptor acceptor(ioc);
  try {
    const tcp::endpoint ep(addr, o.port);
    acceptor.open(ep.protocol());
    acceptor.set_option(net::socket_base::reuse_address(true));
    acceptor.bind(ep);
    acceptor.listen();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scope_server: --listen %s --port %u: %s\n", o.listen.c_str(), o.port,
                 e.what());
    return 2;
  }
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGPIPE, SIG_IGN);
  // The connections' threads are detached and may outlive main's scope: what they use lives
  // until the process ends.
  auto& hub = *new hil::scope::Hub(o.prefix, o.instance);
  const auto& opts = *new hil::scope::Options(o);
  auto& connections = *new hil::scope::Connections(opts, hub);
  std::thread hub_thread([&] { hub.run(g_stop); });
  std::printf("scope: http://%s:%u/ (rig instance '%s', runs in %s)\n", o.listen.c_str(),
              acceptor.local_endpoint().port(), o.instance.c_str(), o.runs.c_str());
  if (!o.token.empty()) std::printf("scope: changes need the token %s\n", o.token.c_str());
  std::fflush(stdout);
  // Accept with a timeout so that a stop request is seen.
  acceptor.non_blocking(true);
  while (!g_stop.load()) {
    boost::system::error_code ec;
    tcp::socket s = acceptor.accept(ec);
    if (ec == net::error::would_block || ec == net::error::try_again) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (ec) continue;
    connections.take(std::move(s));
  }
  hub_thread.join();
  return 0;
}
