#include "scope/routes.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "rig/json.hpp"
#include "rig/names.hpp"
#include "scope/change_relay.hpp"

namespace hil::scope {

namespace http = boost::beast::http;
namespace fs = std::filesystem;

namespace {

// A run folder's or file's name: no path, no hidden names.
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
  rig::Json j;
  j.begin_object().begin_array("runs");
  for (const auto& n : names) j.value(nullptr, n);
  return j.end_array().end_object().str();
}

std::string change_error(const std::string& message) {
  rig::Json j;
  j.begin_object().value("ok", false).begin_object("answer").value("ok", false);
  return j.value("error", message).end_object().end_object().str();
}

}  // namespace

Response plain_answer(http::status st, unsigned version, const std::string& text) {
  Response res{st, version};
  res.set(http::field::content_type, "text/plain");
  res.set(http::field::connection, "close");
  res.keep_alive(false);
  res.body() = text;
  res.prepare_payload();
  return res;
}

Response route(const Request& req, const Options& o, Hub& hub) {
  auto reply = [&](http::status st, std::string body, const std::string& type) {
    Response res{st, req.version()};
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
                   change_error("a change needs the token the scope printed at start (header "
                                "X-Scope-Token)"),
                   "application/json");
    }
    std::string set = req.body();
    while (!set.empty() && (set.back() == '\n' || set.back() == '\r')) set.pop_back();
    if (set.empty() || set.size() > 1000 || set.find('\n') != std::string::npos) {
      return reply(http::status::bad_request, change_error("the body is one change, key=value"),
                   "application/json");
    }
    const RelayAnswer a = relay_change(o, set);
    return reply(static_cast<http::status>(a.status), a.body, "application/json");
  }
  if (req.method() != http::verb::get) {
    return reply(http::status::method_not_allowed, "GET, or POST /api/change\n", "text/plain");
  }
  std::string body;
  const std::string file = path == "/" ? "index.html" : path.substr(1);
  if (file == "index.html" || file == "app.js" || file == "console.js" || file == "signals.js" ||
      file == "style.css") {
    if (read_file(fs::path(o.www) / file, body)) return reply(http::status::ok, body, mime(file));
  } else if (file == "dygraph.min.js" || file == "dygraph.min.css" || file == "dygraph.css") {
    if (read_file(fs::path(o.dygraphs) / file, body))
      return reply(http::status::ok, body, mime(file));
  } else if (file == "api/names") {
    return reply(http::status::ok, rig::names_json(), "application/json");
  } else if (file == "api/status") {
    return reply(http::status::ok, hub.status(), "application/json");
  } else if (file == "api/live") {
    return reply(http::status::ok, live_settings_json(o), "application/json");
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

}  // namespace hil::scope
