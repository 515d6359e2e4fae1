#include "scope/change_relay.hpp"

#include <cstdlib>
#include <mutex>
#include <vector>

#include "rig/console.hpp"
#include "rig/json.hpp"

namespace hil::scope {

namespace {

std::mutex g_change_mutex;

std::string console_name(const Options& o, const char* role) {
  return hil::rig::console_socket_name(o.prefix, o.instance, role);
}

bool answer_ok(const std::string& a) { return a.rfind("{\"ok\":true", 0) == 0; }

// The change number an accepted set answered with ({"ok":true,"change":n,...}), or 0.
unsigned long long change_number(const std::string& a) {
  const auto at = a.find("\"change\":");
  return at == std::string::npos ? 0 : std::strtoull(a.c_str() + at + 9, nullptr, 10);
}

// An answer as the consoles give it, for a failure of the relay's own.
std::string error_answer(const std::string& message) {
  rig::Json j;
  return j.begin_object().value("ok", false).value("error", message).end_object().str();
}

std::string refusal(const char* role, const std::string& answer) {
  rig::Json j;
  return j.begin_object()
      .value("ok", false)
      .value("role", role)
      .raw("answer", answer)
      .end_object()
      .str();
}

}  // namespace

RelayAnswer relay_change(const Options& o, const std::string& set) {
  std::lock_guard<std::mutex> l(g_change_mutex);
  std::vector<const char*> live;
  for (const char* role : kRoles) {
    auto a = hil::rig::console_request(console_name(o, role), "check " + set, 2.0);
    if (!a) continue;  // not running (or not in real time)
    if (!answer_ok(*a)) return {400, refusal(role, *a)};
    live.push_back(role);
  }
  if (live.empty()) {
    rig::Json j;
    j.begin_object()
        .value("ok", false)
        .raw("answer", error_answer("no rig of instance '" + o.instance + "' runs in real time"));
    return {503, j.end_object().str()};
  }
  // Set at each in turn; a refusal after another applied it undoes it there.
  std::vector<std::pair<const char*, std::string>> applied;
  for (const char* role : live) {
    auto a = hil::rig::console_request(console_name(o, role), "set " + set, 4.0);
    const std::string answer = a ? *a : error_answer(a.error().message);
    if (answer_ok(answer)) {
      applied.emplace_back(role, answer);
      continue;
    }
    rig::Json j;
    j.begin_object().value("ok", false).value("role", role).raw("answer", answer);
    j.begin_object("undone");
    for (const auto& [done_role, done] : applied) {
      const std::string n = std::to_string(change_number(done));
      auto u = hil::rig::console_request(console_name(o, done_role), "undo " + n, 4.0);
      j.raw(done_role, u ? *u : error_answer(u.error().message));
    }
    j.end_object();
    return {500, j.end_object().str()};
  }
  rig::Json j;
  j.begin_object().value("ok", true).value("set", set).begin_object("sides");
  for (const auto& [role, answer] : applied) j.raw(role, answer);
  return {200, j.end_object().end_object().str()};
}

std::string live_settings_json(const Options& o) {
  rig::Json j;
  j.begin_object().value("token_required", !o.token.empty());
  for (const char* role : kRoles) {
    auto a = hil::rig::console_request(console_name(o, role), "get", 1.0);
    if (a && answer_ok(*a)) {
      j.raw(role, *a);
    } else {
      j.null(role);
    }
  }
  return j.end_object().str();
}

}  // namespace hil::scope
