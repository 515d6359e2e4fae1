#pragma once
// Triggered sampling's time base: the grid of the plant's sample instants as the controller
// knows them from the edges of the plant's heartbeat line (its sample pulse), like a card with
// an external trigger. Own time counts periods on this grid, not edges: a plant writing late
// and catching up sends edges late and then back to back.
//
// An edge is never early (beyond the poll's jitter): it is on time or late. So the grid takes
// an edge's phase only when the edge is a little early of it (the true phase shows through),
// and otherwise moves by at most kSlew a period, which follows a real clock's rate error (up to
// 1000 ppm) but not a plant that falls behind. Following every edge within a quarter period let
// a slowing plant drag the grid late, edge by edge, until on-time edges were counted a period
// short: own time slipped a whole period for the rest of the run.
// A pure class (no clock, no I/O), so that each case is unit-tested.
#include <algorithm>
#include <cstdint>

namespace hil::control {

class TriggerGrid {
 public:
  /// What one edge (or a silent line) means for own time.
  struct Count {
    std::int64_t periods = 0;      ///< grid periods since the last sample; <= 0: pass it over
    std::int64_t deadline_ns = 0;  ///< when to sample (the edge's instant, or the grid's)
  };

  /// period_ns: the plant's sample period; first_instant_ns: the instant of sample 0 (a locked
  /// edge plus the trigger's delay).
  TriggerGrid(std::int64_t period_ns, std::int64_t first_instant_ns) noexcept
      : h_(period_ns), grid_(first_instant_ns) {}

  /// @rt An edge whose sample instant (the edge plus the trigger's delay) is instant_ns. It
  /// counts for the last grid instant at or before it, a quarter period early allowed; an edge
  /// within three quarters of a period of the last sample is a plant catching up on samples it
  /// wrote late, which the trigger's hold-off passes over (periods <= 0).
  Count on_edge(std::int64_t instant_ns) noexcept {
    const std::int64_t ahead = instant_ns - grid_ + h_ / 4;
    if (ahead < h_) return {0, instant_ns};
    const std::int64_t periods = ahead / h_;
    const std::int64_t on_grid = grid_ + periods * h_;
    const std::int64_t err = instant_ns - on_grid;  // in [-h/4, 3h/4)
    grid_ = err < 0 && err > -jitter() ? instant_ns : on_grid + std::clamp(err, -slew(), slew());
    return {periods, instant_ns};
  }

  /// @rt No edge for two periods: one period on the grid (the plant held or lost).
  Count on_silence() noexcept {
    grid_ += h_;
    return {1, grid_};
  }

  /// @rt The instant of the last sample counted, on the grid.
  [[nodiscard]] std::int64_t grid_ns() const noexcept { return grid_; }

  /// The largest move of the grid for one edge that is late of it (or early beyond jitter).
  static constexpr double kSlew = 1e-3;
  /// Early by less than this (the poll's jitter): the edge shows the true phase.
  static constexpr double kJitter = 0.05;

 private:
  [[nodiscard]] std::int64_t slew() const noexcept {
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(kSlew * static_cast<double>(h_)));
  }
  [[nodiscard]] std::int64_t jitter() const noexcept {
    return static_cast<std::int64_t>(kJitter * static_cast<double>(h_));
  }
  std::int64_t h_;
  std::int64_t grid_;
};

}  // namespace hil::control
