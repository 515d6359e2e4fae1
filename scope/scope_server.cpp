// scope_server: the live scope of a running rig, in the browser. It reads the two processes'
// telemetry taps (rig/scope_tap.hpp: shared memory, overwrite-oldest, filled by their writer
// threads, never by the loops), keeps the last seconds, and serves a page (scope/www, charts by
// Debian's dygraphs) with HTTP and a WebSocket that pushes new samples 20 times a second. It
// attaches by instance name, follows the rig when it stops and starts again, and can come and go
// at any time: the rig never waits for it. The same page shows a finished run folder from its
// CSV files. Its console sends live changes to the processes' consoles (rig/console.hpp), which
// validate and apply them; beyond localhost a change needs the token printed at start.
#include <CLI/CLI.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rig/console.hpp"
#include "rig/scope_tap.hpp"

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kHistoryRows = 2000;  // 20 s at 100 samples a second
const char* const kRoles[] = {"plant", "controller"};

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string json_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) o += c;
  }
  return o + "\"";
}

std::string rows_json(const std::vector<std::vector<double>>& rows) {
  std::string o = "[";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    o += i ? ",[" : "[";
    for (std::size_t j = 0; j < rows[i].size(); ++j) {
      if (j) o += ',';
      o += number(rows[i][j]);
    }
    o += "]";
  }
  return o + "]";
}

/// A WebSocket client's outgoing messages; the hub fills it, the client's thread sends.
struct Outbox {
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::string> queue;
  bool closed = false;
  void push(std::string msg) {
    {
      std::lock_guard<std::mutex> l(m);
      if (queue.size() > 200) queue.pop_front();  // a slow client loses old updates
      queue.push_back(std::move(msg));
    }
    cv.notify_one();
  }
};

/// Reads the taps, keeps the history, broadcasts to the clients.
class Hub {
 public:
  Hub(std::string prefix, std::string instance)
      : prefix_(std::move(prefix)), instance_(std::move(instance)) {}

  void run(const std::atomic<bool>& stop) {
    auto last_attach = std::chrono::steady_clock::time_point{};
    while (!stop.load()) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_attach > std::chrono::milliseconds(500)) {
        attach();
        last_attach = now;
      }
      tick();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }

  std::shared_ptr<Outbox> join() {
    auto box = std::make_shared<Outbox>();
    std::lock_guard<std::mutex> l(m_);
    box->push(hello_locked());
    clients_.insert(box);
    return box;
  }
  void leave(const std::shared_ptr<Outbox>& box) {
    std::lock_guard<std::mutex> l(m_);
    clients_.erase(box);
  }
  std::string status() {
    std::lock_guard<std::mutex> l(m_);
    std::string o = "{\"instance\":" + json_string(instance_);
    for (std::size_t r = 0; r < 2; ++r) {
      o += ",\"" + std::string(kRoles[r]) +
           "\":{\"attached\":" + (side_[r].reader ? "true" : "false") +
           ",\"samples\":" + std::to_string(side_[r].total) +
           ",\"dropped\":" + std::to_string(side_[r].reader ? side_[r].reader->dropped() : 0) +
           ",\"generation\":" + std::to_string(side_[r].generation) + "}";
    }
    return o + ",\"clients\":" + std::to_string(clients_.size()) + "}";
  }

 private:
  struct Side {
    std::unique_ptr<hil::rig::ScopeReader> reader;
    std::deque<std::vector<double>> history;
    std::uint64_t total = 0;
    std::uint64_t generation = 0;
  };

  // Opens a tap that appeared, drops one whose process has gone (the rig stopped).
  void attach() {
    bool changed = false;
    std::lock_guard<std::mutex> l(m_);
    for (std::size_t r = 0; r < 2; ++r) {
      Side& s = side_[r];
      if (s.reader && !s.reader->writer_alive()) {
        s.reader.reset();
        changed = true;
      }
      if (!s.reader) {
        auto rd = hil::rig::ScopeReader::open(
            hil::rig::scope_segment_name(prefix_, instance_, kRoles[r]));
        if (rd) {
          s.reader = std::move(*rd);
          s.history.clear();
          ++s.generation;
          changed = true;
        }
      }
    }
    if (changed) broadcast_locked(hello_locked());
  }

  void tick() {
    std::lock_guard<std::mutex> l(m_);
    std::string msg = "{\"type\":\"data\"";
    bool any = false;
    for (std::size_t r = 0; r < 2; ++r) {
      Side& s = side_[r];
      std::vector<std::vector<double>> rows;
      if (s.reader) s.reader->drain(rows, hil::rig::kScopeDepth);
      s.total += rows.size();
      for (auto& row : rows) {
        s.history.push_back(row);
        if (s.history.size() > kHistoryRows) s.history.pop_front();
      }
      any = any || !rows.empty();
      msg += ",\"" + std::string(kRoles[r]) + "\":" + rows_json(rows);
    }
    if (any) broadcast_locked(msg + "}");
  }

  // Columns and the history of both sides: what a new or re-attached page starts from.
  std::string hello_locked() const {
    std::string o = "{\"type\":\"hello\",\"instance\":" + json_string(instance_);
    for (std::size_t r = 0; r < 2; ++r) {
      const Side& s = side_[r];
      o += ",\"" + std::string(kRoles[r]) + "\":{\"attached\":" + (s.reader ? "true" : "false") +
           ",\"columns\":[";
      if (s.reader) {
        const auto& c = s.reader->columns();
        for (std::size_t i = 0; i < c.size(); ++i) {
          if (i) o += ',';
          o += json_string(c[i]);
        }
      }
      o += "],\"rows\":" + rows_json({s.history.begin(), s.history.end()}) + "}";
    }
    return o + "}";
  }
  void broadcast_locked(const std::string& msg) {
    for (const auto& c : clients_) c->push(msg);
  }

  std::string prefix_, instance_;
  std::mutex m_;
  Side side_[2];
  std::set<std::shared_ptr<Outbox>> clients_;
};

struct Options {
  std::string instance = "default";
  std::string prefix = "ehs-hil";
  std::string listen = "127.0.0.1";
  unsigned short port = 8080;
  std::string www;
  std::string dygraphs = "/usr/share/javascript/dygraphs";
  std::string runs = "runs";
  std::string token;  ///< required of a change when listening beyond localhost ("": none)
};

// A change from the page: every running process of the rig checks it first (one that rejects
// it rejects it for both); then both apply it at their next sample boundary. One at a time.
std::mutex g_change_mutex;

std::string console_name(const Options& o, const char* role) {
  return hil::rig::console_socket_name(o.prefix, o.instance, role);
}

bool answer_ok(const std::string& a) { return a.rfind("{\"ok\":true", 0) == 0; }

// -> {status, JSON body}
std::pair<http::status, std::string> change(const Options& o, const std::string& set) {
  std::lock_guard<std::mutex> l(g_change_mutex);
  std::vector<const char*> live;
  for (const char* role : kRoles) {
    auto a = hil::rig::console_request(console_name(o, role), "check " + set, 2.0);
    if (!a) continue;  // not running (or not in real time)
    if (!answer_ok(*a)) {
      return {http::status::bad_request,
              "{\"ok\":false,\"role\":\"" + std::string(role) + "\",\"answer\":" + *a + "}"};
    }
    live.push_back(role);
  }
  if (live.empty()) {
    return {http::status::service_unavailable,
            "{\"ok\":false,\"answer\":{\"ok\":false,\"error\":" +
                json_string("no rig of instance '" + o.instance + "' runs in real time") + "}}"};
  }
  std::string applied = "{";
  for (const char* role : live) {
    auto a = hil::rig::console_request(console_name(o, role), "set " + set, 4.0);
    const std::string answer =
        a ? *a : "{\"ok\":false,\"error\":" + json_string(a.error().message) + "}";
    if (!answer_ok(answer)) {
      return {http::status::internal_server_error,
              "{\"ok\":false,\"role\":\"" + std::string(role) + "\",\"answer\":" + answer + "}"};
    }
    applied += std::string(applied.size() > 1 ? "," : "") + "\"" + role + "\":" + answer;
  }
  return {http::status::ok,
          "{\"ok\":true,\"set\":" + json_string(set) + ",\"sides\":" + applied + "}}"};
}

std::string live_json(const Options& o) {
  std::string j = "{\"token_required\":" + std::string(o.token.empty() ? "false" : "true");
  for (const char* role : kRoles) {
    auto a = hil::rig::console_request(console_name(o, role), "get", 1.0);
    j += ",\"" + std::string(role) + "\":" + (a && answer_ok(*a) ? *a : "null");
  }
  return j + "}";
}

bool safe_name(const std::string& s) {
  if (s.empty() || s[0] == '.' || s.size() > 200) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) {
      return false;
    }
  }
  return true;
}

bool read_file(const fs::path& p, std::string& out) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  std::ostringstream s;
  s << f.rdbuf();
  out = s.str();
  return true;
}

std::string mime(const std::string& path) {
  auto ends = [&](const char* e) {
    return path.size() >= std::strlen(e) && path.rfind(e) == path.size() - std::strlen(e);
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "application/javascript";
  if (ends(".css")) return "text/css";
  if (ends(".json")) return "application/json";
  if (ends(".csv")) return "text/csv";
  return "application/octet-stream";
}

std::string runs_json(const Options& o) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(o.runs, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && safe_name(n) &&
        (fs::exists(e.path() / "controller.csv") || fs::exists(e.path() / "plant.csv"))) {
      names.push_back(n);
    }
  }
  std::sort(names.rbegin(), names.rend());  // newest first (names begin with the time)
  std::string j = "{\"runs\":[";
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) j += ',';
    j += json_string(names[i]);
  }
  return j + "]}";
}

// GET routes: the page, the charting library, the status, the run folders.
http::response<http::string_body> route(const http::request<http::string_body>& req,
                                        const Options& o, Hub& hub) {
  auto reply = [&](http::status st, std::string body, const std::string& type) {
    http::response<http::string_body> res{st, req.version()};
    res.set(http::field::content_type, type);
    res.set(http::field::cache_control, "no-store");
    res.keep_alive(req.keep_alive());
    res.body() = std::move(body);
    res.prepare_payload();
    return res;
  };
  const std::string target(req.target());
  const std::string path = target.substr(0, target.find('?'));
  if (req.method() == http::verb::post && path == "/api/change") {
    // The custom header makes a browser ask first (CORS preflight, which this server does not
    // grant), so that another site's page cannot post a change to a scope on localhost.
    const auto tok = req.find("X-Scope-Token");
    if (tok == req.end() || (!o.token.empty() && std::string(tok->value()) != o.token)) {
      return reply(http::status::forbidden,
                   "{\"ok\":false,\"answer\":{\"ok\":false,\"error\":\"a change needs the "
                   "token the scope printed at start (header X-Scope-Token)\"}}",
                   "application/json");
    }
    std::string set = req.body();
    while (!set.empty() && (set.back() == '\n' || set.back() == '\r')) set.pop_back();
    if (set.empty() || set.size() > 1000 || set.find('\n') != std::string::npos) {
      return reply(http::status::bad_request,
                   "{\"ok\":false,\"answer\":{\"ok\":false,\"error\":\"the body is one "
                   "change, key=value\"}}",
                   "application/json");
    }
    auto [st, body] = change(o, set);
    return reply(st, body, "application/json");
  }
  if (req.method() != http::verb::get) {
    return reply(http::status::method_not_allowed, "GET, or POST /api/change\n", "text/plain");
  }
  std::string body;
  const std::string file = path == "/" ? "index.html" : path.substr(1);
  if (file == "index.html" || file == "app.js" || file == "style.css") {
    if (read_file(fs::path(o.www) / file, body)) return reply(http::status::ok, body, mime(file));
  } else if (file == "dygraph.min.js" || file == "dygraph.min.css" || file == "dygraph.css") {
    if (read_file(fs::path(o.dygraphs) / file, body))
      return reply(http::status::ok, body, mime(file));
  } else if (file == "api/status") {
    return reply(http::status::ok, hub.status(), "application/json");
  } else if (file == "api/live") {
    return reply(http::status::ok, live_json(o), "application/json");
  } else if (file == "api/runs") {
    return reply(http::status::ok, runs_json(o), "application/json");
  } else if (file.rfind("api/run/", 0) == 0) {
    // api/run/<folder>/<plant.csv|controller.csv|summary.json>: nothing else, no path tricks.
    const std::string rest = file.substr(8);
    const auto slash = rest.find('/');
    const std::string run = rest.substr(0, slash);
    const std::string name = slash == std::string::npos ? "" : rest.substr(slash + 1);
    if (safe_name(run) &&
        (name == "plant.csv" || name == "controller.csv" || name == "summary.json") &&
        read_file(fs::path(o.runs) / run / name, body)) {
      return reply(http::status::ok, body, mime(name));
    }
  }
  return reply(http::status::not_found, "not found\n", "text/plain");
}

void serve_websocket(tcp::socket socket, http::request<http::string_body> req, Hub& hub) {
  websocket::stream<tcp::socket> ws(std::move(socket));
  ws.accept(req);
  auto box = hub.join();
  // A reader thread notices the page closing; this thread sends.
  std::thread reader([&] {
    beast::flat_buffer b;
    beast::error_code ec;
    while (!ec) ws.read(b, ec), b.consume(b.size());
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
    beast::error_code ec;
    ws.text(true);
    ws.write(net::buffer(msg), ec);
    if (ec) break;
  }
  hub.leave(box);
  beast::error_code ec;
  ws.next_layer().shutdown(tcp::socket::shutdown_both, ec);
  reader.join();
}

void serve(tcp::socket socket, const Options& o, Hub& hub) {
  beast::error_code ec;
  beast::flat_buffer buffer;
  for (;;) {
    http::request<http::string_body> req;
    http::read(socket, buffer, req, ec);
    if (ec) return;
    if (websocket::is_upgrade(req) && req.target() == "/live") {
      serve_websocket(std::move(socket), std::move(req), hub);
      return;
    }
    auto res = route(req, o, hub);
    http::write(socket, res, ec);
    if (ec || !res.keep_alive()) break;
  }
  socket.shutdown(tcp::socket::shutdown_send, ec);
}

std::atomic<bool> g_stop{false};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Live scope and console of a running rig in the browser", "scope_server"};
  app.add_option("--instance", o.instance, "Rig instance (rig.instance)")->capture_default_str();
  app.add_option("--prefix", o.prefix, "Shared-memory prefix (rig.shm_prefix)")
      ->capture_default_str();
  app.add_option("--listen", o.listen, "Address to listen on")->capture_default_str();
  app.add_option("--port", o.port, "TCP port")->capture_default_str();
  app.add_option("--www", o.www, "The page's folder (scope/www)")->required();
  app.add_option("--dygraphs", o.dygraphs, "Debian's dygraphs folder")->capture_default_str();
  app.add_option("--runs", o.runs, "Run folders to browse")->capture_default_str();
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
  // Beyond localhost a change needs a token: the one given, or 128 random bits.
  beast::error_code addr_ec;
  const auto addr = net::ip::make_address(o.listen, addr_ec);
  if (addr_ec) {
    std::fprintf(stderr, "scope_server: --listen %s: not an IP address\n", o.listen.c_str());
    return 2;
  }
  if (!addr.is_loopback()) {
    o.token = token;
    if (o.token.empty()) {
      std::ifstream urandom("/dev/urandom", std::ios::binary);
      unsigned char bytes[16] = {};
      urandom.read(reinterpret_cast<char*>(bytes), sizeof bytes);
      if (!urandom) {
        std::fprintf(stderr, "scope_server: cannot read /dev/urandom for the token\n");
        return 2;
      }
      char hex[3];
      for (unsigned char b : bytes) {
        std::snprintf(hex, sizeof hex, "%02x", b);
        o.token += hex;
      }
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
  // The clients' threads are detached and may outlive main's scope: what they use lives until
  // the process ends.
  auto& hub = *new Hub(o.prefix, o.instance);
  const auto& opts = *new Options(o);
  std::thread hub_thread([&] { hub.run(g_stop); });
  std::printf("scope: http://%s:%u/ (rig instance '%s', runs in %s)\n", o.listen.c_str(),
              acceptor.local_endpoint().port(), o.instance.c_str(), o.runs.c_str());
  if (!o.token.empty()) std::printf("scope: changes need the token %s\n", o.token.c_str());
  std::fflush(stdout);
  // Accept with a timeout so that a stop request is seen.
  acceptor.non_blocking(true);
  while (!g_stop.load()) {
    beast::error_code ec;
    tcp::socket s = acceptor.accept(ec);
    if (ec == net::error::would_block || ec == net::error::try_again) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    if (ec) continue;
    s.non_blocking(false);
    std::thread([s = std::move(s), &opts, &hub]() mutable {
      serve(std::move(s), opts, hub);
    }).detach();
  }
  hub_thread.join();
  return 0;
}
