#pragma once
// The phase of the plant's sample clock from the edges of its heartbeat line, as the controller
// sees them before it starts. An edge is seen late (a poll delayed, a plant sample written
// late), and after a plant stall its catch-up edges come back to back at any phase: so each
// edge's phase against the first, wrapped into one period, and the earliest of the densest
// cluster (within cluster_ns) of them, which must hold half the edges (else lock again). One
// edge alone, seen late or a catch-up edge, kept its phase error for a whole run. A pure class
// (no clock, no I/O): the loop polls the line and hands the times over.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

namespace hil::control {

class EdgePhaseLock {
 public:
  static constexpr std::size_t kEdges = 20;  ///< edges one attempt takes

  struct Result {
    bool locked = false;       ///< half the edges or more agree on one phase
    std::int64_t edge_ns = 0;  ///< the latest edge on the locked phase (at or before the last seen)
    std::int64_t spread_ns = 0;  ///< of all the edges' phases (telemetry)
  };

  /// @rt seen: the times of kEdges consecutive edges, in order.
  static Result lock(const std::array<std::int64_t, kEdges>& seen, std::int64_t period_ns,
                     std::int64_t cluster_ns) noexcept {
    const std::int64_t first = seen[0];
    std::array<std::int64_t, kEdges> phase{};
    for (std::size_t n = 1; n < kEdges; ++n) {
      std::int64_t d = (seen[n] - first) % period_ns;
      if (d > period_ns / 2) d -= period_ns;
      phase[n] = d;
    }
    std::sort(phase.begin(), phase.end());
    std::size_t best = 0, best_count = 0;
    for (std::size_t i = 0, j = 0; i < phase.size(); ++i) {
      j = std::max(j, i);
      while (j + 1 < phase.size() && phase[j + 1] - phase[i] <= cluster_ns) ++j;
      if (j - i + 1 > best_count) {
        best_count = j - i + 1;
        best = i;
      }
    }
    Result r;
    r.spread_ns = phase.back() - phase.front();
    r.locked = best_count * 2 >= phase.size();
    const std::int64_t last = seen[kEdges - 1];
    r.edge_ns = last - (last - (first + phase[best])) % period_ns;
    return r;
  }
};

}  // namespace hil::control
