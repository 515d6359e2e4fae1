#pragma once
// Real-time set-up before a loop starts (SCHED_FIFO, affinity, mlockall, stack prefault,
// /dev/cpu_dma_latency), the absolute-deadline periodic timer, and the loop's timing statistics.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/clock.hpp"
#include "core/expected.hpp"
#include "core/histogram.hpp"

namespace hil::rig {

/// What a loop asks for.
struct RtRequest {
  int core = -1;         ///< CPU to pin to, -1: no pinning
  int priority = 80;     ///< SCHED_FIFO priority
  bool strict = false;   ///< a missing privilege is an error
  bool realtime = true;  ///< false (lock-step): normal scheduling, still pinned and locked
};

/// What was obtained; every failed item has a warning that says why.
struct RtReport {
  bool sched_fifo = false;
  int priority = 0;
  bool pinned = false;
  int core = -1;
  bool memory_locked = false;
  bool dma_latency_held = false;
  std::string kernel;      ///< uname -r
  std::string preemption;  ///< PREEMPT_RT / PREEMPT / PREEMPT_DYNAMIC / none, from uname -v
  std::vector<std::string> warnings;
};

/// Holds the real-time environment for the loop's lifetime (closes cpu_dma_latency on exit).
class RtEnvironment {
 public:
  /// @nonrt Applies the request; an error only when strict and something is missing.
  static Expected<RtEnvironment> apply(const RtRequest& req);
  RtEnvironment(RtEnvironment&& o) noexcept : report_(std::move(o.report_)), dma_fd_(o.dma_fd_) {
    o.dma_fd_ = -1;
  }
  RtEnvironment& operator=(RtEnvironment&&) = delete;
  RtEnvironment(const RtEnvironment&) = delete;
  ~RtEnvironment();
  [[nodiscard]] const RtReport& report() const noexcept { return report_; }

 private:
  RtEnvironment() = default;
  RtReport report_;
  int dma_fd_ = -1;
};

/// Timing of one loop: wake-up latency against the deadline, execution time, overruns.
/// The wake-up latency in a 1 us-bin histogram (hil::Histogram); percentiles from it. @rt for
/// record().
class TimingStats {
 public:
  static constexpr std::size_t kBins = 5000;  ///< 0..4999 us, the last bin holds everything above
  /// @rt One cycle: latency = wake-up - deadline; exec = loop body time; both ns.
  void record(std::int64_t latency_ns, std::int64_t exec_ns, std::int64_t period_ns) noexcept;
  /// @rt One cycle whose execution time was not measured (lock-step times one cycle in
  /// kTimedEvery: two clock reads were a tenth of its controller's cycle); the execution
  /// figures are then of the timed cycles.
  void record_untimed(std::int64_t latency_ns, std::int64_t period_ns) noexcept;
  static constexpr std::uint64_t kTimedEvery = 16;
  /// @rt Periods skipped because the loop fell behind (the next record() is then a stall).
  void add_skipped(std::uint64_t n) noexcept {
    skipped_ += n;
    skip_pending_ = true;
  }
  /// Percentile (0..1) of the wake-up latency, us (bin upper edge).
  [[nodiscard]] double latency_percentile_us(double p) const noexcept {
    return latency_us_.percentile(p);
  }
  [[nodiscard]] double latency_max_us() const noexcept { return max_latency_ns_ / 1e3; }
  [[nodiscard]] double exec_max_us() const noexcept { return max_exec_ns_ / 1e3; }
  [[nodiscard]] double exec_mean_us() const noexcept {
    return timed_ ? sum_exec_ns_ / 1e3 / static_cast<double>(timed_) : 0.0;
  }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_; }
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }
  [[nodiscard]] std::uint64_t skipped() const noexcept { return skipped_; }
  /// Stalls: runs of consecutive cycles that woke later than one period after their deadline
  /// (or after skipped periods); one VM or scheduler stall counts once.
  [[nodiscard]] std::uint64_t stalls() const noexcept { return stalls_; }
  /// Wake-ups later than 100 us and than 1 ms.
  [[nodiscard]] std::uint64_t late_over_100us() const noexcept { return late_100us_; }
  [[nodiscard]] std::uint64_t late_over_1ms() const noexcept { return late_1ms_; }
  [[nodiscard]] const std::array<std::uint64_t, kBins>& histogram() const noexcept {
    return latency_us_.bins();
  }

 private:
  Histogram<kBins> latency_us_;
  // Counts a cycle and its latency; returns the latency clamped at 0.
  std::int64_t count_cycle(std::int64_t latency_ns, std::int64_t period_ns) noexcept;
  std::uint64_t cycles_ = 0, timed_ = 0, overruns_ = 0, skipped_ = 0;
  std::uint64_t stalls_ = 0, late_100us_ = 0, late_1ms_ = 0;
  bool in_stall_ = false, skip_pending_ = false;
  std::int64_t max_latency_ns_ = 0, max_exec_ns_ = 0;
  double sum_exec_ns_ = 0.0;
};

/// Absolute-deadline periodic timer on CLOCK_MONOTONIC. @rt for wait().
class PeriodicTimer {
 public:
  /// spin_ns: the last part of each wait is spent spinning on the clock instead of sleeping,
  /// so that the wake-up lands on the deadline rather than a scheduler's latency after it.
  PeriodicTimer(std::int64_t start_ns, std::int64_t period_ns, std::int64_t spin_ns = 0) noexcept
      : next_ns_(start_ns), period_ns_(period_ns), spin_ns_(spin_ns) {}
  /// @rt Sleeps until the next deadline; returns it. If the loop fell behind by whole periods,
  /// they are skipped (counted) rather than run back to back.
  std::int64_t wait(TimingStats& stats) noexcept;
  /// @rt Deadline of the current cycle.
  [[nodiscard]] std::int64_t deadline_ns() const noexcept { return next_ns_ - period_ns_; }

 private:
  std::int64_t next_ns_;
  std::int64_t period_ns_;
  std::int64_t spin_ns_;
};

/// @rt Sleep until an absolute CLOCK_MONOTONIC time.
void sleep_until(std::int64_t t_ns) noexcept;
/// @rt Sleep until spin_ns before t_ns, then spin on the clock until t_ns (a loop on its own
/// core can afford it; the wake-up then no longer carries the scheduler's latency).
void wait_until(std::int64_t t_ns, std::int64_t spin_ns) noexcept;

}  // namespace hil::rig
