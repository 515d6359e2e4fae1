#pragma once
// The plant's watchdog on the controller's valve command: a command that is missing, not a
// number, or older than the timeout centres the valve (u = 0). A pure class, so that every
// transition is unit-tested; the loop records the events it reports.
#include <cstdint>

namespace hil::plant {

/// What an update changed.
enum class WatchdogTransition : std::uint8_t {
  kNone,
  kWaiting,  ///< no valid command yet since start: valve centred
  kSilent,   ///< a controller that was commanding went silent: safe state, valve centred
  kResumed,  ///< valid, recent commands (again)
};

/// @rt throughout.
class CommandWatchdog {
 public:
  explicit CommandWatchdog(std::int64_t timeout_ns) noexcept : timeout_ns_(timeout_ns) {}

  /// One period: valid = a finite command was read; silent_ns = how long the controller has
  /// not been heard (the command's age).
  WatchdogTransition update(bool valid, std::int64_t silent_ns) noexcept {
    const bool silent = !valid || silent_ns > timeout_ns_;
    if (silent == safe_) return WatchdogTransition::kNone;
    safe_ = silent;
    if (!safe_) {
      commanded_ = true;
      return WatchdogTransition::kResumed;
    }
    ++safe_events_;
    return commanded_ ? WatchdogTransition::kSilent : WatchdogTransition::kWaiting;
  }
  /// The valve current to apply for a command.
  [[nodiscard]] double applied(double command_ma) const noexcept {
    return safe_ ? 0.0 : command_ma;
  }
  [[nodiscard]] bool safe() const noexcept { return safe_; }
  [[nodiscard]] std::uint64_t safe_events() const noexcept { return safe_events_; }
  [[nodiscard]] std::int64_t timeout_ns() const noexcept { return timeout_ns_; }

 private:
  std::int64_t timeout_ns_;
  bool safe_ = false;
  bool commanded_ = false;
  std::uint64_t safe_events_ = 0;
};

}  // namespace hil::plant
