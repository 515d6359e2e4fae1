// The controller loop's three ways to its sample instants: its own clock against the plant's
// (free), the plant's sample pulse (triggered), and lock-step's hand-off; and the polling of the
// plant's heartbeat line they start from.
#include <array>

#include "controller_process/controller_loop.hpp"
#include "core/cpu_relax.hpp"

namespace hil::control {

std::int64_t ControllerLoop::await_plant_edge(bool& level) noexcept {
  const std::int64_t give_up = monotonic_ns() + clocks_.attach_timeout_ns;
  // The digital line alone: no ADC conversion, no wire counters for a poll.
  for (std::int64_t now = monotonic_ns(); io_.io->read_heartbeat(level) != daq::IoStatus::kOk;
       now = monotonic_ns()) {
    if (now >= give_up || rig::stop_requested()) return 0;
    rig::sleep_until(now + 1'000'000);
  }
  return poll_plant_edge(level, give_up);
}

std::int64_t ControllerLoop::lock_to_plant_edges() noexcept {
  for (int attempt = 0; attempt < 5 && !rig::stop_requested(); ++attempt) {
    bool level = false;
    std::array<std::int64_t, EdgePhaseLock::kEdges> seen{};
    for (auto& e : seen) {
      e = await_plant_edge(level);
      if (e == 0) return 0;
    }
    const EdgePhaseLock::Result r = EdgePhaseLock::lock(seen, period_ns_, lock_cluster_ns(attempt));
    lock_spread_ns_ = r.spread_ns;
    lock_attempts_ = attempt + 1;
    if (r.locked) return r.edge_ns;  // else no majority on one phase: again
  }
  return 0;
}

std::int64_t ControllerLoop::lock_cluster_ns(int attempt) const noexcept {
  return s_.network_wire && attempt >= 3 ? 200'000 : 20'000;
}

// No edge came to lock to: a stop (0), or no plant (3, with an event).
int ControllerLoop::no_plant_edge() noexcept {
  if (rig::stop_requested()) return 0;
  rec_.event(rig::make_event(rig::Event::kError, 0.0, "no heartbeat from the plant", 0.0));
  return 3;
}

int ControllerLoop::run_realtime() {
  const std::int64_t edge = lock_to_plant_edges();
  if (edge == 0) return no_plant_edge();
  const std::int64_t first = edge + phase_ns_;
  rig::PeriodicTimer timer(first, own_period_ns_, clocks_.spin_ns);
  while (!rig::stop_requested()) {
    const std::int64_t deadline = timer.wait(stats_);
    const std::int64_t wake = monotonic_ns();
    const auto k = static_cast<std::uint64_t>((deadline - first) / own_period_ns_);
    if (k >= total_) break;
    k_ = k;  // skipped periods still pass on our clock
    note_reattachment();
    cycle(static_cast<double>(k) * s_.period_s, deadline, wake);
  }
  return 0;
}

int ControllerLoop::run_triggered() {
  const std::int64_t edge = lock_to_plant_edges();
  if (edge == 0) return no_plant_edge();
  bool level = false;
  (void)io_.io->read_heartbeat(level);
  TriggerGrid grid(period_ns_, edge + phase_ns_);
  std::int64_t deadline = grid.grid_ns();
  bool sampled_once = false;
  for (std::uint64_t k = 0; k < total_ && !rig::stop_requested(); sampled_once = true) {
    if (sampled_once) {
      // The next edge, or the period we would have waited for it.
      const std::int64_t seen = poll_plant_edge(level, grid.grid_ns() - phase_ns_ + 2 * period_ns_);
      const TriggerGrid::Count c = seen != 0 ? grid.on_edge(seen + phase_ns_) : grid.on_silence();
      if (c.periods <= 0) continue;
      deadline = c.deadline_ns;
      k += static_cast<std::uint64_t>(c.periods);
      if (k >= total_) break;
    }
    rig::wait_until(deadline, clocks_.spin_ns);
    k_ = k;
    note_reattachment();
    cycle(static_cast<double>(k) * s_.period_s, deadline, monotonic_ns());
  }
  return 0;
}

std::int64_t ControllerLoop::poll_plant_edge(bool& level, std::int64_t give_up_ns) noexcept {
  for (std::int64_t now = monotonic_ns(); now < give_up_ns && !rig::stop_requested();
       now = monotonic_ns()) {
    bool l = level;
    if (io_.io->read_heartbeat(l) == daq::IoStatus::kOk && l != level) {
      level = l;
      return now;
    }
    cpu_relax();
  }
  return 0;
}

void ControllerLoop::note_reattachment() noexcept {
  const std::uint64_t n = io_.io->reattachments();
  if (n == reattachments_) return;
  reattachments_ = n;
  rec_.event(rig::make_event(rig::Event::kInfo, t_last_, "wire re-attached to a restarted plant",
                             static_cast<double>(n)));
}

int ControllerLoop::run_lockstep() {
  const std::int64_t timeout = clocks_.attach_timeout_ns;
  const rig::SampleClocks& clocks = clocks_;
  for (;;) {
    // Our sample instant on the plant's clock, and the plant's newest frame then (past its
    // last sample the run is over).
    const std::uint64_t frame = clocks.plant_frame_at(k_);
    if (frame > total_ || rig::stop_requested()) break;
    const bool got = io_.io->await_peer_frame(frame, timeout, [] { return rig::stop_requested(); });
    if (rig::stop_requested()) break;
    if (!got) {
      rec_.event(rig::make_event(rig::Event::kError, t_last_,
                                 "lock-step: no sensor frame from the plant", 0.0));
      return 3;
    }
    const std::int64_t sample_ns = clocks.instant_ns(k_);
    cycle(static_cast<double>(k_) * s_.period_s, sample_ns, sample_ns);  // wakes the plant
  }
  return 0;
}

}  // namespace hil::control
