#include "scope/connections.hpp"

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <sys/socket.h>

#include <chrono>
#include <string>

#include "core/clock.hpp"
#include "scope/foxglove_session.hpp"
#include "scope/routes.hpp"

namespace hil::scope {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

namespace {

// The upgrade asks for the Foxglove protocol among its subprotocols.
bool offers_foxglove(const Request& req) {
  const auto it = req.find(http::field::sec_websocket_protocol);
  if (it == req.end()) return false;
  const std::string_view offered(it->value().data(), it->value().size());
  for (std::size_t at = 0; at <= offered.size();) {
    std::size_t end = offered.find(',', at);
    if (end == std::string_view::npos) end = offered.size();
    std::string_view p = offered.substr(at, end - at);
    while (!p.empty() && p.front() == ' ') p.remove_prefix(1);
    while (!p.empty() && p.back() == ' ') p.remove_suffix(1);
    if (p == FoxgloveSession::kSubprotocol) return true;
    at = end + 1;
  }
  return false;
}

}  // namespace

Connections::Connections(const Options& o, Hub& hub)
    : o_(o), hub_(hub), watchdog_([this] { watch(); }) {}

Connections::~Connections() {
  stop_ = true;
  watchdog_.join();
}

std::size_t Connections::open() const {
  std::lock_guard<std::mutex> l(m_);
  return watched_.size();
}

void Connections::arm(Watched& w, double seconds) const {
  w.deadline_ns.store(seconds > 0.0 ? monotonic_ns() + static_cast<std::int64_t>(seconds * 1e9)
                                    : 0);
}

void Connections::watch() {
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::int64_t now = monotonic_ns();
    std::lock_guard<std::mutex> l(m_);
    for (Watched* w : watched_) {
      const std::int64_t d = w->deadline_ns.load();
      // The blocked read or write returns with an error and the connection's thread ends.
      if (d != 0 && now > d) ::shutdown(w->fd, SHUT_RDWR);
    }
  }
}

void Connections::take(tcp::socket socket) {
  {
    std::unique_lock<std::mutex> l(m_);
    if (watched_.size() >= o_.max_connections) {
      l.unlock();
      // Full: a short answer without waiting for the request (MSG_DONTWAIT: never blocks).
      static const char k503[] =
          "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\nContent-Length: 22\r\n"
          "Connection: close\r\n\r\ntoo many connections\r\n";
      (void)::send(socket.native_handle(), k503, sizeof k503 - 1, MSG_DONTWAIT | MSG_NOSIGNAL);
      beast::error_code ec;
      socket.shutdown(tcp::socket::shutdown_both, ec);
      return;
    }
  }
  auto* w = new Watched;
  w->fd = socket.native_handle();
  {
    std::lock_guard<std::mutex> l(m_);
    watched_.insert(w);
  }
  std::thread([this, w, s = std::move(socket)]() mutable {
    try {
      serve(s, *w);
    } catch (...) {
      // A connection ends, never the server.
    }
    {
      std::lock_guard<std::mutex> l(m_);
      watched_.erase(w);
    }
    beast::error_code ec;
    s.close(ec);
    delete w;
  }).detach();
}

void Connections::serve(tcp::socket& socket, Watched& w) {
  beast::error_code ec;
  socket.non_blocking(false, ec);
  beast::flat_buffer buffer;
  for (;;) {
    arm(w, o_.request_timeout_s);
    http::request_parser<http::string_body> parser;
    parser.header_limit(16 * 1024);
    parser.body_limit(64 * 1024);
    http::read(socket, buffer, parser, ec);
    if (ec) {
      // A request too large or malformed gets its answer; a cut-off one does not.
      if (ec == http::error::header_limit || ec == http::error::body_limit) {
        arm(w, o_.send_timeout_s);
        auto res = plain_answer(http::status::payload_too_large, 11, "request too large\n");
        http::write(socket, res, ec);
      } else if (ec != http::error::end_of_stream &&
                 ec.category() == beast::error_code(http::error::bad_target).category()) {
        arm(w, o_.send_timeout_s);
        auto res = plain_answer(http::status::bad_request, 11, "malformed request\n");
        http::write(socket, res, ec);
      }
      break;
    }
    Request req = parser.release();
    if (websocket::is_upgrade(req)) {
      if (offers_foxglove(req)) {
        serve_foxglove(socket, w, &req);
        return;
      }
      if (req.target() != "/live") {
        arm(w, o_.send_timeout_s);
        auto res = plain_answer(http::status::not_found, req.version(), "no such WebSocket\n");
        http::write(socket, res, ec);
        break;
      }
      serve_websocket(socket, w, &req);
      return;
    }
    auto res = route(req, o_, hub_);
    arm(w, o_.send_timeout_s);
    http::write(socket, res, ec);
    if (ec || !res.keep_alive()) break;
  }
  socket.shutdown(tcp::socket::shutdown_send, ec);
}

void Connections::serve_websocket(tcp::socket& socket, Watched& w, const void* request) {
  const Request& req = *static_cast<const Request*>(request);
  websocket::stream<tcp::socket&> ws(socket);
  beast::error_code ec;
  arm(w, o_.send_timeout_s);
  ws.accept(req, ec);  // a bad upgrade (version, key) is refused here, with its answer
  if (ec) return;
  arm(w, 0.0);  // an open page may stay silent for hours
  auto box = hub_.join();
  // A reader thread notices the page closing; this thread sends.
  std::thread reader([&] {
    beast::flat_buffer b;
    beast::error_code rec;
    while (!rec) ws.read(b, rec), b.consume(b.size());
    std::lock_guard<std::mutex> l(box->m);
    box->closed = true;
    box->cv.notify_one();
  });
  for (;;) {
    std::string msg;
    {
      std::unique_lock<std::mutex> l(box->m);
      box->cv.wait(l, [&] { return box->closed || !box->queue.empty(); });
      if (box->closed) break;
      msg = std::move(box->queue.front());
      box->queue.pop_front();
    }
    ws.text(true);
    arm(w, o_.send_timeout_s);  // a client that never reads is cut off
    ws.write(net::buffer(msg), ec);
    arm(w, 0.0);
    if (ec) break;
  }
  hub_.leave(box);
  socket.shutdown(tcp::socket::shutdown_both, ec);
  reader.join();
}

void Connections::serve_foxglove(tcp::socket& socket, Watched& w, const void* request) {
  const Request& req = *static_cast<const Request*>(request);
  websocket::stream<tcp::socket&> ws(socket);
  ws.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::sec_websocket_protocol, FoxgloveSession::kSubprotocol);
  }));
  ws.read_message_max(64 * 1024);  // a subscribe of many channels is a few kB
  beast::error_code ec;
  arm(w, o_.send_timeout_s);
  ws.accept(req, ec);
  if (ec) return;
  arm(w, 0.0);
  auto session = std::make_shared<FoxgloveSession>(o_.instance);
  hub_.listen(session);
  std::thread reader([&] {
    beast::flat_buffer b;
    beast::error_code rec;
    for (;;) {
      ws.read(b, rec);
      if (rec) break;
      if (ws.got_text()) {
        const auto data = b.data();
        session->client_text(std::string_view(static_cast<const char*>(data.data()), data.size()));
      } else {
        session->client_binary();
      }
      b.consume(b.size());
    }
    session->close();
  });
  FoxgloveSession::Message m;
  while (session->next(m)) {
    ws.binary(m.binary);
    arm(w, o_.send_timeout_s);  // a client that never reads is cut off
    ws.write(net::buffer(m.data), ec);
    arm(w, 0.0);
    if (ec) break;
  }
  hub_.unlisten(session);
  session->close();
  socket.shutdown(tcp::socket::shutdown_both, ec);
  reader.join();
}

}  // namespace hil::scope
