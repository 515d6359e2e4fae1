#pragma once
// The controller's end of the virtual wire across plant restarts. A real card stays plugged in
// when the plant computer reboots; in shared memory a restarted plant makes a new segment under
// the same name. A helper thread (not the loop: opening maps memory and allocates) watches the
// segment's liveness slots, opens the new segment when the old plant is gone, and the loop's
// next read swaps to it. The loop sees only what a card would show: the heartbeat line stopping
// and starting again.
#include <array>
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daq/virtual_wire.hpp"

namespace hil::daq {

class ReattachingWire final : public AnalogIo {
 public:
  /// @nonrt Wraps an opened wire; the helper re-opens segment_name with the same channels.
  ReattachingWire(std::unique_ptr<VirtualWire> wire, std::string segment_name,
                  std::vector<ChannelSettings> inputs, std::vector<ChannelSettings> outputs,
                  std::uint64_t seed);
  ~ReattachingWire() override;

  IoStatus read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept override;
  IoStatus write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                         std::int64_t now_ns) noexcept override {
    return wire_->write_outputs(eng, heartbeat, now_ns);
  }
  IoStatus read_heartbeat(bool& level) noexcept override { return wire_->read_heartbeat(level); }
  /// Also kept for a re-opened wire (the change outlives a plant restart).
  bool retune_input(std::size_t i, double noise_lsb,
                    const ChannelFaults& faults) noexcept override {
    if (i >= kMaxChannels || !wire_->retune_input(i, noise_lsb, faults)) return false;
    retuned_[i] = {true, noise_lsb, faults};
    return true;
  }
  [[nodiscard]] std::size_t input_count() const noexcept override { return wire_->input_count(); }
  [[nodiscard]] std::size_t output_count() const noexcept override { return wire_->output_count(); }
  /// Counters of the wire in use (a re-attached wire counts from zero).
  [[nodiscard]] const WireCounters& counters() const noexcept override { return wire_->counters(); }
  /// @rt Re-attachments so far.
  [[nodiscard]] std::uint64_t reattachments() const noexcept override { return reattached_; }
  bool await_peer_frame(std::uint64_t n, std::int64_t timeout_ns,
                        bool (*stop)()) noexcept override {
    return wire_->await_peer_frame(n, timeout_ns, stop);
  }
  [[nodiscard]] std::string where() const override { return wire_->where(); }
  [[nodiscard]] VirtualWire& wire() noexcept { return *wire_; }

 private:
  void watch();
  std::unique_ptr<VirtualWire> wire_;
  std::string name_;
  std::vector<ChannelSettings> inputs_, outputs_;
  std::uint64_t seed_;
  std::uint64_t reattached_ = 0;
  struct Retuned {
    bool set = false;
    double noise_lsb = 0.0;
    ChannelFaults faults{};
  };
  std::array<Retuned, kMaxChannels> retuned_{};  // live changes, for a re-opened wire
  std::atomic<VirtualWire*> current_;            // wire_ as the helper may look at it
  std::atomic<std::uint64_t> generation_;        // of the segment in use
  WireOptions options_;                          // the wire's, for a re-opened one
  std::atomic<VirtualWire*> ready_{nullptr};     // opened by the helper, taken by the loop
  std::atomic<VirtualWire*> retired_{nullptr};   // handed back by the loop, deleted by the helper
  std::atomic<bool> stop_{false};
  std::thread helper_;
};

}  // namespace hil::daq
