#pragma once
// How changes reach a loop: the experiment's [[schedule]] (prepared before the loop) and the
// console's live changes (a lock-free SPSC ring from the console thread). The loop takes what
// is due at each sample boundary and reports when it applied it; the record of both lists is
// what the summary shows and what a repeat of the run schedules.
#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "daq/analog_io.hpp"
#include "experiment/live_settings.hpp"
#include "rig/json.hpp"
#include "shm/spsc_ring.hpp"

namespace hil::rig {

/// @rt Applies the ADC part of a change to io's inputs where it differs from what is applied
/// (a gain change leaves the ADC alone); false if the backend could not take it.
inline bool retune_inputs(daq::AnalogIo& io, const LiveSettings::Adc& want,
                          LiveSettings::Adc& applied) noexcept {
  bool ok = true;
  for (std::size_t i = 0; i < io.input_count() && i < daq::kMaxChannels; ++i) {
    if (want.noise_lsb[i] == applied.noise_lsb[i] &&
        std::memcmp(&want.faults[i], &applied.faults[i], sizeof(daq::ChannelFaults)) == 0) {
      continue;
    }
    ok = io.retune_input(i, want.noise_lsb[i], want.faults[i]) && ok;
  }
  applied = want;
  return ok;
}

class LiveInbox {
 public:
  static constexpr std::size_t kMaxLive = 256;  ///< live changes per run
  /// A change the loop is to apply now.
  struct Due {
    const LiveSettings* settings = nullptr;  ///< null: nothing due
    bool live = false;                       ///< from the console (else the schedule)
    std::size_t number = 0;                  ///< 1-based, within its source
  };

  /// @nonrt schedule: sorted by time (ExperimentSettings::schedule).
  explicit LiveInbox(const std::vector<ScheduledChange>& schedule)
      : schedule_(schedule),
        schedule_applied_s_(schedule.size(), -1.0),
        ring_(std::make_unique<Ring>()),
        writer_(ring_.get()),
        reader_(ring_.get()) {
    for (auto& t : live_applied_s_) t.store(-1.0, std::memory_order_relaxed);
  }

  /// @nonrt Console thread: queues a validated change (set: its text, for the record); the
  /// number it gets, or 0 if the run's budget of live changes is spent or the ring is full.
  std::size_t post(const std::string& set, const LiveSettings& s) {
    if (posted_ >= kMaxLive) return 0;
    live_sets_[posted_] = set;
    if (writer_.try_push(s) != shm::ChannelStatus::kOk) return 0;
    return ++posted_;
  }
  /// @nonrt Console thread: the run time at which the loop applied live change n, or < 0.
  [[nodiscard]] double applied_at(std::size_t n) const noexcept {
    return n >= 1 && n <= kMaxLive ? live_applied_s_[n - 1].load(std::memory_order_acquire) : -1.0;
  }

  /// @rt At a sample boundary: the next change due at t_s (scheduled ones first), or none.
  /// Call until it returns none, applying each, then applied(t_s) for each.
  Due take(double t_s) noexcept {
    if (next_ < schedule_.size() && schedule_[next_].time_s <= t_s) {
      schedule_applied_s_[next_] = t_s;
      ++next_;
      ++applied_count_;
      return {&schedule_[next_ - 1].live, false, next_};
    }
    shm::Stamped<LiveSettings> f;
    if (reader_.try_pop(f) == shm::ChannelStatus::kOk && taken_ < kMaxLive) {
      current_ = f.payload;
      live_applied_s_[taken_].store(t_s, std::memory_order_release);
      ++taken_;
      ++applied_count_;
      return {&current_, true, taken_};
    }
    return {};
  }
  /// @rt Changes applied so far (both sources): a telemetry column.
  [[nodiscard]] std::uint64_t applied_count() const noexcept { return applied_count_; }

  /// @nonrt After the loop: "changes": every change with when it was applied (null if the run
  /// ended first) and its source.
  void summarize(Json& j) const {
    j.begin_array("changes");
    for (std::size_t i = 0; i < schedule_.size(); ++i) {
      j.begin_object()
          .value("source", "schedule")
          .value("time_s", schedule_[i].time_s)
          .value("set", schedule_[i].set)
          .value("applied_s", when(schedule_applied_s_[i]))
          .end_object();
    }
    for (std::size_t i = 0; i < posted_; ++i) {
      j.begin_object()
          .value("source", "console")
          .value("set", live_sets_[i])
          .value("applied_s", when(live_applied_s_[i].load(std::memory_order_acquire)))
          .end_object();
    }
    j.end_array();
  }

 private:
  static double when(double applied_s) noexcept {  // null in the JSON if never applied
    return applied_s >= 0.0 ? applied_s : std::numeric_limits<double>::quiet_NaN();
  }
  using Ring = shm::SpscRingStorage<LiveSettings, 8, shm::FullPolicy::kReject>;
  const std::vector<ScheduledChange>& schedule_;
  std::vector<double> schedule_applied_s_;  // sized up front: the loop only stores
  std::size_t next_ = 0;
  std::unique_ptr<Ring> ring_;
  shm::RingWriter<Ring> writer_;
  shm::RingReader<Ring> reader_;
  LiveSettings current_{};
  std::size_t taken_ = 0;
  std::uint64_t applied_count_ = 0;
  std::size_t posted_ = 0;  // console thread only
  std::array<std::string, kMaxLive> live_sets_;
  std::array<std::atomic<double>, kMaxLive> live_applied_s_;
};

}  // namespace hil::rig
