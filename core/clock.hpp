#pragma once
// CLOCK_MONOTONIC in integer nanoseconds: the one time base of the rig and of every frame stamp.
#include <cstdint>
#include <ctime>

namespace hil {

inline constexpr std::int64_t kNsPerSec = 1'000'000'000;

/// @rt Current CLOCK_MONOTONIC time in ns.
inline std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

/// @rt Converts ns to a timespec for clock_nanosleep.
inline timespec to_timespec(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / kNsPerSec);
  ts.tv_nsec = static_cast<long>(ns % kNsPerSec);
  return ts;
}

}  // namespace hil
