#pragma once
// The peer's heartbeat line as a process sees it: sampled at its own instants, timed on its
// own clock. Whether the peer is alive, and whether this period's sample is new, come from
// here (the wire contract of daq/analog_io.hpp), not from the wire's sequence numbers.
#include <cstdint>
#include <limits>

namespace hil::daq {

/// @rt throughout.
class HeartbeatMonitor {
 public:
  /// One sample of the line at own time now_ns; returns true if it toggled since the last one.
  /// Silence counts from the first sample, so a peer gets one timeout to show its first edge.
  bool sample(bool level, std::int64_t now_ns) noexcept {
    if (!started_) {
      started_ = true;
      level_ = level;
      last_change_ns_ = now_ns;
      return false;
    }
    if (level == level_) return false;
    level_ = level;
    last_change_ns_ = now_ns;
    ++toggles_;
    return true;
  }
  /// How long the line has not toggled (or been watched, before its first edge), ns.
  [[nodiscard]] std::int64_t silent_ns(std::int64_t now_ns) const noexcept {
    return started_ ? now_ns - last_change_ns_ : std::numeric_limits<std::int64_t>::max();
  }
  /// Edges seen so far.
  [[nodiscard]] std::uint64_t toggles() const noexcept { return toggles_; }
  /// Start over (a new peer).
  void reset() noexcept { *this = HeartbeatMonitor{}; }

 private:
  bool started_ = false;
  bool level_ = false;
  std::int64_t last_change_ns_ = 0;
  std::uint64_t toggles_ = 0;
};

}  // namespace hil::daq
