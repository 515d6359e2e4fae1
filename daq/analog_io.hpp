#pragma once
// The one analog I/O interface both processes use, whatever is behind it: the virtual wire in
// shared memory or a DAQ card through comedilib. Values are in engineering units.
//
// The wire contract: across the wire go only what two computers joined by DAQ cards carry -
// sampled analog channels (the five sensors one way, the valve current the other) and one
// digital line each way, a heartbeat that the writer toggles every period (the watchdog line of
// a real rig; on comedi a DIO line, `[wire.heartbeat]`). A process decides only from the values
// its own ADC read at its own sample instants, the peer's heartbeat line, and its own clock.
// The sequence numbers and stamps an implementation keeps (the virtual wire's hold, delay and
// drop model) are for that model and for telemetry (InputFrame::seq, age_ns): no decision of a
// loop, control law, identifier or safety logic reads them.
#include <array>
#include <cstdint>
#include <string>

#include "daq/analog_channel.hpp"

namespace hil::daq {

/// Outcome of an I/O call; loops branch on it.
enum class [[nodiscard]] IoStatus : std::uint8_t{
    kOk,      ///< every channel converted
    kNoData,  ///< the peer has not written anything yet (virtual wire)
    kError,   ///< the backend failed (corrupt shared memory, driver error)
};

/// Bits of InputFrame::flags, per channel.
enum ChannelFlag : std::uint8_t {
  kSaturated = 1 << 0,   ///< the ADC returned an end code (comedilib: out of range)
  kNotANumber = 1 << 1,  ///< the conversion gave NaN
  kFrozen = 1 << 2,      ///< a freeze fault is active
  kDropped = 1 << 3,     ///< this sample's update was dropped (fault injection)
};

/// All input channels of one read.
struct InputFrame {
  std::array<double, kMaxChannels> value{};        ///< engineering units
  std::array<std::uint32_t, kMaxChannels> code{};  ///< raw 16-bit codes
  std::array<std::uint8_t, kMaxChannels> flags{};  ///< ChannelFlag bits
  bool heartbeat = false;                          ///< the peer's heartbeat line as sampled
  // Telemetry only (the wire contract above): no decision reads fresh, seq or age_ns.
  bool fresh = false;                ///< the peer wrote since the previous read
  std::uint64_t seq = 0;             ///< the peer's frame sequence number (virtual wire)
  std::int64_t age_ns = 0;           ///< age of the sampled value at read time
  std::int64_t source_stamp_ns = 0;  ///< the peer's source sample's stamp (loop latency)
};

/// Counters for the run summary.
struct WireCounters {
  std::uint64_t frames_written = 0;  ///< output frames written
  std::uint64_t reads = 0;           ///< input reads
  std::uint64_t stale_reads = 0;     ///< reads that returned a held (not new) value
  std::uint64_t lost_frames = 0;     ///< peer frames overwritten before we read them
  std::uint64_t errors = 0;          ///< backend errors
  std::array<std::uint64_t, kMaxChannels> saturated{};  ///< samples at an end code
  std::array<std::uint64_t, kMaxChannels> dropped{};    ///< dropped updates (fault)
  std::array<std::uint64_t, kMaxChannels> spikes{};     ///< spikes injected (fault)
  std::array<std::uint64_t, kMaxChannels> frozen{};     ///< frozen samples (fault)
  std::array<std::uint64_t, kMaxChannels> nans{};       ///< NaN conversions
  std::array<std::uint64_t, kMaxChannels> offset{};     ///< samples with an offset/drift fault
};

/// Analog inputs and outputs of one side of the rig.
class AnalogIo {
 public:
  virtual ~AnalogIo() = default;
  /// @rt Samples every input channel; t_s is run time (for scheduled faults).
  virtual IoStatus read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept = 0;
  /// @rt Writes every output channel (values beyond the range clamp at the end codes) and
  /// sets the heartbeat line.
  virtual IoStatus write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                                 std::int64_t now_ns) noexcept = 0;
  /// @rt Samples only the peer's heartbeat line (a digital input: no conversion, no delay; over
  /// a network it travels in the sample, with the sample's delay) - for a controller triggered
  /// by the plant's sample pulse, and for locking to the plant's phase.
  virtual IoStatus read_heartbeat(bool& level) noexcept = 0;
  /// @rt Changes input channel i's ADC noise and faults (a live change); false where the
  /// backend cannot: a card's noise is its own, and faults are the virtual wire's model.
  virtual bool retune_input(std::size_t /*i*/, double /*noise_lsb*/,
                            const ChannelFaults& /*faults*/) noexcept {
    return false;
  }
  /// Number of input channels.
  [[nodiscard]] virtual std::size_t input_count() const noexcept = 0;
  /// Number of output channels.
  [[nodiscard]] virtual std::size_t output_count() const noexcept = 0;
  /// Counters so far.
  [[nodiscard]] virtual const WireCounters& counters() const noexcept = 0;
  /// @rt Lock-step: waits until the peer has written its frame number `frame` (counting from
  /// 1, taken in order), or stop() says to give up, or timeout_ns passes; false if the frame
  /// did not come. Only the virtual wire hands frames over sample by sample: another backend
  /// says false at once.
  virtual bool await_peer_frame(std::uint64_t /*frame*/, std::int64_t /*timeout_ns*/,
                                bool (* /*stop*/)()) noexcept {
    return false;
  }
  /// @rt Re-attachments to a restarted peer so far (a wire that follows a restarted plant).
  [[nodiscard]] virtual std::uint64_t reattachments() const noexcept { return 0; }
  /// @nonrt Where the wire is, for the log: a segment's name ("" if the backend does not say).
  [[nodiscard]] virtual std::string where() const { return {}; }
};

}  // namespace hil::daq
