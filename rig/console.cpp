#include "rig/console.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <poll.h>
#include <vector>

#include "core/clock.hpp"
#include "shm/segment.hpp"

namespace hil::rig {
namespace {

// The changes a console request may wait for the loop to apply.
constexpr double kApplyTimeoutS = 2.0;
constexpr std::size_t kMaxRequest = 4096;

sockaddr_un abstract_address(const std::string& name, socklen_t& len) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  const std::size_t n = std::min(name.size(), sizeof(a.sun_path) - 1);
  std::memcpy(a.sun_path + 1, name.data(), n);  // sun_path[0] = 0: the abstract namespace
  len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + 1 + n);
  return a;
}

std::string error_answer(const std::string& message) {
  Json j;
  j.begin_object().value("ok", false).value("error", message).end_object();
  return j.str();
}

const char* signal_kind_name(const control::Signal& s) {
  switch (s.kind) {
    case control::SignalKind::kConstant:
      return "constant";
    case control::SignalKind::kMultiSine:
      return s.tone_count == 1 ? "sine" : "multisine";
    case control::SignalKind::kSmoothTrapezoid:
      return "trapezoid";
    case control::SignalKind::kRateLimitedStep:
      return "step";
    case control::SignalKind::kChirp:
      return "chirp";
  }
  return "?";
}

// Reads one line (up to kMaxRequest bytes) within timeout; false on a timeout or error.
bool read_line(int fd, std::string& line, double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  char buf[512];
  while (line.find('\n') == std::string::npos && line.size() < kMaxRequest) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        until - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return false;
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    if (n <= 0) break;
    line.append(buf, static_cast<std::size_t>(n));
  }
  if (auto nl = line.find('\n'); nl != std::string::npos) line.resize(nl);
  return !line.empty();
}

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::send(fd, text.data() + done, text.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

std::string console_socket_name(const std::string& shm_prefix, const std::string& instance,
                                const std::string& role) {
  return shm::segment_name(shm_prefix, instance, "console-" + role);
}

Expected<std::string> console_request(const std::string& socket_name, const std::string& line,
                                      double timeout_s) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return fail(std::string("console: socket: ") + std::strerror(errno));
  socklen_t len = 0;
  const sockaddr_un a = abstract_address(socket_name, len);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), len) != 0) {
    const int e = errno;
    ::close(fd);
    return fail("console '" + socket_name + "': " + std::strerror(e) +
                (e == ECONNREFUSED ? " (no rig of that instance runs in real time)" : ""));
  }
  write_all(fd, line + "\n");
  std::string answer;
  const bool got = read_line(fd, answer, timeout_s);
  ::close(fd);
  if (!got) return fail("console '" + socket_name + "': no answer");
  return answer;
}

Expected<std::unique_ptr<Console>> Console::start(const ExperimentSettings& cfg, const char* role,
                                                  LiveInbox& inbox,
                                                  std::shared_ptr<spdlog::logger> log) {
  auto live = LiveConfig::from(cfg);
  if (!live) return live.error();
  // The schedule's changes are the base a live change goes on, as in a repeat of the run.
  LiveSettings current = live_settings_of(cfg);
  for (const auto& c : cfg.schedule) {
    live->commit(c.set);
    current = c.live;
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return fail(std::string("console: socket: ") + std::strerror(errno));
  const std::string name = console_socket_name(cfg.rig.shm_prefix, cfg.rig.instance, role);
  socklen_t len = 0;
  const sockaddr_un a = abstract_address(name, len);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), len) != 0 || ::listen(fd, 8) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(
        "console '" + name + "': " + std::strerror(e) +
        (e == EADDRINUSE ? " (another rig of instance '" + cfg.rig.instance + "' runs)" : ""));
  }
  std::unique_ptr<Console> c(new Console(std::move(*live), current, role, inbox, log, fd));
  c->thread_ = std::thread([p = c.get()] { p->serve(); });
  log->info("console on '@{}': live changes of {}", name, role);
  return c;
}

Console::Console(LiveConfig live, LiveSettings current, const char* role, LiveInbox& inbox,
                 std::shared_ptr<spdlog::logger> log, int fd)
    : live_(std::move(live)),
      current_(current),
      role_(role),
      inbox_(inbox),
      log_(std::move(log)),
      fd_(fd) {}

Console::~Console() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  ::close(fd_);
}

void Console::serve() {
  while (!stop_) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    // Only processes of this user may change the rig.
    ucred cred{};
    socklen_t cl = sizeof(cred);
    if (::getsockopt(client, SOL_SOCKET, SO_PEERCRED, &cred, &cl) != 0 || cred.uid != ::geteuid()) {
      write_all(client, error_answer("refused: another user") + "\n");
      ::close(client);
      continue;
    }
    std::string line;
    if (read_line(client, line, 1.0)) write_all(client, answer(line) + "\n");
    ::close(client);
  }
}

std::string Console::answer(const std::string& line) {
  const auto space = line.find(' ');
  const std::string verb = line.substr(0, space);
  const std::string arg = space == std::string::npos ? "" : line.substr(space + 1);
  if (verb == "get") {
    Json j;
    j.begin_object().value("ok", true).value("role", role_);
    j.begin_object("values");
    j.value("controller.reference.kind", signal_kind_name(current_.reference))
        .value("controller.reference.offset", current_.reference.offset)
        .value("controller.reference.amplitude", current_.reference.tone_count > 0
                                                     ? current_.reference.tones[0].amplitude
                                                     : current_.reference.amplitude)
        .value("controller.reference.frequency_hz", current_.reference.tones[0].frequency_hz);
    // Every live key of each law the run holds, by the name --set gives it.
    const control::LawDescription* own = live_.law();
    const auto held = control::held_laws(own);
    for (std::size_t m = 0; m < held.size(); ++m) {
      const control::LawDescription* d = held[m];
      for (std::size_t i = 0; d != nullptr && i < d->keys.size(); ++i) {
        if (!d->keys[i].live) continue;
        const std::string key = "controller." + std::string(d->name) + "." + d->keys[i].name;
        j.value(key.c_str(), current_.law_values[m][i]);
      }
    }
    j.value("load.base_n", current_.load.base_n)
        .value("load.amplitude_n", current_.load.amplitude_n)
        .value("load.frequency_hz", current_.load.frequency_hz);
    const auto& sensors = live_.sensors();
    for (std::size_t i = 0; i < sensors.size() && i < current_.sensors.faults.size(); ++i) {
      const std::string at = "wire.sensors." + sensors[i];
      const auto& f = current_.sensors.faults[i];
      j.value((at + ".noise_lsb").c_str(), current_.sensors.noise_lsb[i])
          .value((at + ".faults.nan_from_s").c_str(), f.nan_from_s)
          .value((at + ".faults.freeze_from_s").c_str(), f.freeze_from_s)
          .value((at + ".faults.spike_probability").c_str(), f.spike_probability);
    }
    j.end_object();
    j.begin_array("changes");
    for (const auto& c : live_.changes()) j.value(nullptr, c);
    j.end_array();
    j.begin_array("sensors");  // the signal table's, in wire order
    for (const auto& name : live_.sensors()) j.value(nullptr, name);
    j.end_array();
    j.begin_array("live_keys");
    for (const auto& k : live_key_patterns(own)) j.value(nullptr, k);
    j.end_array();
    // The laws and their live keys, for the page's fields.
    j.begin_array("laws");
    for (const control::LawDescription* d : held) {
      if (d == nullptr) continue;
      j.begin_object().value("name", d->name).value("summary", d->summary);
      j.begin_array("keys");
      for (const control::LawKey& k : d->keys) {
        if (!k.live) continue;
        j.begin_object().value("name", k.name).value("help", k.help).value("min", k.min);
        j.value("max", k.max).end_object();
      }
      j.end_array().end_object();
    }
    j.end_array();
    return j.end_object().str();
  }
  if (verb == "undo") return undo(arg);
  if (verb != "check" && verb != "set") {
    return error_answer("unknown request '" + verb +
                        "' (get, check KEY=VALUE, set KEY=VALUE, undo N)");
  }
  auto changed = live_.check(arg);
  if (!changed) {
    if (verb == "set")
      log_->warn("console: change '{}' rejected: {}", arg, changed.error().message);
    return error_answer(changed.error().message);
  }
  if (verb == "check") {
    Json j;
    return j.begin_object().value("ok", true).end_object().str();
  }
  const std::size_t n = inbox_.post(arg, *changed);
  if (n == 0) return spent_answer();
  live_.commit(arg);
  last_change_ = n;
  current_ = *changed;
  return applied_answer(n, arg);
}

std::string Console::spent_answer() const {
  return error_answer("the loop has not taken the previous changes yet, or this run's " +
                      std::to_string(LiveInbox::kMaxLive) + " live changes are spent");
}

std::string Console::undo(const std::string& arg) {
  // Only the last change can be taken back: the relay undoes the change it just made when the
  // other process refused its part, so that the two sides never disagree.
  char* end = nullptr;
  const unsigned long long n = std::strtoull(arg.c_str(), &end, 10);
  if (arg.empty() || *end != '\0' || n == 0 || n != last_change_) {
    return error_answer("undo '" + arg + "': only the last live change (#" +
                        std::to_string(last_change_) + ") can be undone");
  }
  auto before = live_.revert_last();
  if (!before) return error_answer(before.error().message);
  const std::string what = "undo #" + std::to_string(n);
  const std::size_t m = inbox_.post(what, *before);
  if (m == 0) return spent_answer();
  last_change_ = 0;
  current_ = *before;
  return applied_answer(m, what);
}

std::string Console::applied_answer(std::size_t n, const std::string& arg) {
  // The loop applies it at its next sample boundary; wait for that to answer with its time.
  double at = -1.0;
  const std::int64_t give_up = monotonic_ns() + static_cast<std::int64_t>(kApplyTimeoutS * 1e9);
  while ((at = inbox_.applied_at(n)) < 0.0 && monotonic_ns() < give_up) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  log_->info(
      "console: live change #{} '{}' {}", n, arg,
      at >= 0.0 ? "applied at t = " + std::to_string(at) + " s" : "queued (loop not running)");
  Json j;
  j.begin_object().value("ok", true).value("change", static_cast<unsigned long long>(n));
  j.value("applied_s", at >= 0.0 ? at : std::numeric_limits<double>::quiet_NaN());
  return j.end_object().str();
}

}  // namespace hil::rig
