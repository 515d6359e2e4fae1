#pragma once
// The virtual wire: both directions of the rig's analog signals in one shared-memory segment.
// Each writer's DAC quantizes to 16 bits and holds the value (a latest-value channel); each
// reader's ADC samples the newest held value on its own clock (AdcModel).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/expected.hpp"
#include "daq/adc_model.hpp"
#include "daq/analog_io.hpp"
#include "shm/sampled_signal.hpp"
#include "shm/segment.hpp"

namespace hil::daq {

/// What travels on the wire: the held physical value (V or mA) of every output channel and the
/// writer's digital lines (bit 0: the heartbeat). The channels come last and only the `count`
/// in use cross (analog_frame_bytes): with its slot's version, sequence number and stamp, a
/// one-channel command is one cache line, the plant's five sensors two.
struct AnalogFrame {
  std::uint32_t count;
  std::uint32_t digital;
  /// Telemetry of the wire model: the stamp of the input frame the writer had read last (the
  /// plant sample a command was computed from), for the loop latency; no decision reads it.
  std::int64_t source_stamp_ns;
  std::array<double, kMaxChannels> physical;
};

/// The bytes of an AnalogFrame that carry `channels` channels.
constexpr std::size_t analog_frame_bytes(std::size_t channels) noexcept {
  return offsetof(AnalogFrame, physical) + sizeof(double) * std::min(channels, kMaxChannels);
}

inline constexpr std::size_t kWireDepth = 8;
using WireSignal = shm::SampledSignalStorage<AnalogFrame, kWireDepth>;

/// Payload of the wire segment: sensors (plant -> controller) and command (controller -> plant).
struct WireLayout {
  WireSignal sensors;
  WireSignal command;
};

/// Header description of WireLayout; bump kWireLayoutVersion on any change.
inline constexpr std::uint32_t kWireLayoutId = 0x57495245;  // "WIRE"
inline constexpr std::uint32_t kWireLayoutVersion = 5;
shm::LayoutInfo wire_layout_info() noexcept;

/// How one side uses the wire, fixed when it is created or opened.
struct WireOptions {
  /// The one-way delay of this side's inputs (DAC settling, transport, ADC conversion): a frame
  /// written at w is what the ADC sees from w + delay on.
  std::int64_t input_delay_ns = 0;
  /// The heartbeat line comes with the delay too (it travels in the sample, as over a network):
  /// read_heartbeat() gives the level of the newest frame through the delay.
  bool heartbeat_delayed = false;
  /// Every written frame wakes the peer (as in lock-step), so that a bridge need not poll.
  bool wake_peer = false;
  /// false: engineering values cross unquantized and the reader adds no noise (a rig without
  /// an analog stage, the raw port of a bridge); faults still apply.
  bool analog = true;
  /// Lock-step: the two sides hand each frame over through the segment's futex doorbells, and
  /// each takes the other's frames in order (every written frame wakes the peer).
  bool lockstep = false;
};

/// One side's view of the wire. The plant creates the segment, the controller opens it.
class VirtualWire final : public AnalogIo {
 public:
  /// @nonrt side: whose outputs this process writes; inputs/outputs: channel configs in order.
  static Expected<std::unique_ptr<VirtualWire>> create(const std::string& segment_name,
                                                       shm::Side side,
                                                       const std::vector<ChannelSettings>& inputs,
                                                       const std::vector<ChannelSettings>& outputs,
                                                       std::uint64_t seed,
                                                       const WireOptions& options = {});
  [[nodiscard]] const WireOptions& options() const noexcept { return options_; }
  static Expected<std::unique_ptr<VirtualWire>> open(const std::string& segment_name,
                                                     shm::Side side,
                                                     const std::vector<ChannelSettings>& inputs,
                                                     const std::vector<ChannelSettings>& outputs,
                                                     std::uint64_t seed,
                                                     const WireOptions& options = {});

  ~VirtualWire() override;
  IoStatus read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept override;
  IoStatus write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                         std::int64_t now_ns) noexcept override;
  IoStatus read_heartbeat(bool& level) noexcept override;
  bool retune_input(std::size_t i, double noise_lsb,
                    const ChannelFaults& faults) noexcept override {
    if (i >= adcs_.size()) return false;
    adcs_[i].retune(noise_lsb, faults);
    return true;
  }
  [[nodiscard]] std::size_t input_count() const noexcept override { return adcs_.size(); }
  [[nodiscard]] std::size_t output_count() const noexcept override { return dacs_.size(); }
  [[nodiscard]] const WireCounters& counters() const noexcept override { return counters_; }

  /// The segment (its name, header).
  [[nodiscard]] shm::Segment& segment() noexcept { return segment_; }
  /// @nonrt The other side's process state from the segment's liveness slots (the wire model's
  /// own bookkeeping: re-attaching to a restarted plant; not for the loops' decisions).
  [[nodiscard]] shm::PeerState peer_process(std::int64_t now_ns) const noexcept {
    return liveness_.peer(now_ns);
  }

  // The raw port, for a bridge that plays the far side of a process's private wire (the DDS
  // wire): frames as they are held on the wire, without the DAC/ADC model.
  /// Waits until the peer has written a frame after after_seq, or timeout_ns passes.
  bool wait_peer_write(std::uint64_t after_seq, std::int64_t timeout_ns) {
    return doorbell_self_.wait([&] { return reader_.published() > after_seq; }, 200, 1'000'000,
                               timeout_ns);
  }
  /// Whether the peer has written a frame after after_seq (no wait).
  [[nodiscard]] bool peer_wrote(std::uint64_t after_seq) const noexcept {
    return reader_.published() > after_seq;
  }
  /// The peer's newest frame as held on the wire.
  shm::SampleInfo read_raw(AnalogFrame& f) noexcept { return reader_.read(f); }
  /// Puts a frame on the wire as this side's output, stamped stamp_ns.
  void write_raw(const AnalogFrame& f, std::int64_t stamp_ns) noexcept {
    out_seq_ = writer_.write(f, stamp_ns);
    liveness_.beat(out_seq_, monotonic_ns());
    if (wake_peer_) doorbell_peer_.ring();
    ++counters_.frames_written;
  }

  // Lock-step: the two sides hand each frame over through the segment's futex doorbells, and
  // each takes the other's frames in order: a writer may be a frame ahead of its reader (the
  // plant puts x_k out before it reads the answer to x_k-1), so the newest would skip one.
  /// Waits until the peer has published the frame after the ones already waited for, or stop()
  /// is true; false if timeout_ns passes first. The next read_inputs takes that frame.
  template <typename Stop>
  bool await_input(std::int64_t timeout_ns, Stop&& stop) {
    return await_frame(awaited_ + 1, timeout_ns, stop);
  }
  /// Lock-step: waits until the peer has published frame n (frames are awaited in order; one
  /// already awaited is there at once), or stop() is true; false if timeout_ns passes first.
  /// The next read_inputs takes frame n (the same frame again: a read that finds it held).
  bool await_peer_frame(std::uint64_t n, std::int64_t timeout_ns,
                        bool (*stop)()) noexcept override {
    return await_frame(n, timeout_ns, stop);
  }
  [[nodiscard]] std::string where() const override { return segment_.name(); }
  template <typename Stop>
  bool await_frame(std::uint64_t n, std::int64_t timeout_ns, Stop&& stop) {
    if (n <= awaited_) return true;
    input_was_ready_ = reader_.written(n);
    const bool got =
        input_was_ready_ || doorbell_self_.wait([&] { return reader_.written(n) || stop(); }, 2000,
                                                1'000'000, timeout_ns);
    if (reader_.written(n)) awaited_ = n;
    return got;
  }

 private:
  VirtualWire(shm::Segment segment, shm::Side side, const std::vector<ChannelSettings>& inputs,
              const std::vector<ChannelSettings>& outputs, std::uint64_t seed,
              const WireOptions& options);
  shm::Segment segment_;
  WireOptions options_;
  shm::Liveness liveness_;
  shm::Doorbell doorbell_self_;
  shm::Doorbell doorbell_peer_;
  bool lockstep_ = options_.lockstep;
  bool input_was_ready_ = false;  // lock-step: the frame last awaited was there at once
  bool wake_peer_ = options_.wake_peer;
  bool analog_ = options_.analog;
  std::uint64_t awaited_ = 0;  // lock-step: the frame to read next (0: the newest)
  shm::SampledSignalReader<AnalogFrame, kWireDepth> reader_;
  shm::SampledSignalReader<AnalogFrame, kWireDepth> heartbeat_reader_;  // its own read state
  shm::SampledSignalWriter<AnalogFrame, kWireDepth> writer_;
  std::vector<AdcModel> adcs_;
  std::vector<ChannelScale> dacs_;
  void accept(const AnalogFrame& f, std::uint64_t seq, std::int64_t stamp_ns) noexcept;
  AnalogFrame last_in_{};
  bool have_input_ = false;
  std::int64_t delay_ns_ = options_.input_delay_ns;
  bool heartbeat_delayed_ = options_.heartbeat_delayed;
  bool heartbeat_seen_ = false;  // a frame has come through the delay (heartbeat_level_ valid)
  bool heartbeat_level_ = false;
  AnalogFrame pending_{};  // newer than last_in_, not yet through the delay
  std::uint64_t pending_seq_ = 0;
  std::int64_t pending_stamp_ns_ = 0;
  bool have_pending_ = false;
  std::uint64_t last_seq_ = 0;
  std::int64_t last_stamp_ns_ = 0;
  std::uint64_t out_seq_ = 0;
  WireCounters counters_{};
};

/// @nonrt Derives a channel's noise seed from the run seed, side and channel index.
std::uint64_t channel_seed(std::uint64_t run_seed, std::uint32_t side, std::uint32_t channel);

}  // namespace hil::daq
