#include "daq/virtual_wire.hpp"

#include <cstring>
#include <new>

namespace hil::daq {
namespace {

// A one-channel frame (the valve current) with its slot's version, sequence number and stamp
// on one cache line: its reader takes one line from the writer's core, not two.
static_assert(sizeof(std::uint64_t) + offsetof(shm::Stamped<AnalogFrame>, payload) +
                      analog_frame_bytes(1) <=
                  shm::kCacheLine,
              "a one-channel wire frame must fit one cache line");

WireSignal& input_of(WireLayout& w, shm::Side side) {
  return side == shm::Side::kPlant ? w.command : w.sensors;
}
WireSignal& output_of(WireLayout& w, shm::Side side) {
  return side == shm::Side::kPlant ? w.sensors : w.command;
}

Expected<void> check_channels(const std::vector<ChannelSettings>& chans, const char* what) {
  if (chans.size() > kMaxChannels) {
    return fail(std::string("wire: at most ") + std::to_string(kMaxChannels) + " " + what +
                " channels");
  }
  for (const auto& c : chans) {
    if (auto ok = c.validate(std::string("wire.") + what + "." + c.name); !ok) return ok;
  }
  return {};
}

}  // namespace

shm::LayoutInfo wire_layout_info() noexcept {
  shm::LayoutInfo l;
  l.layout_id = kWireLayoutId;
  l.layout_version = kWireLayoutVersion;
  l.payload_size = sizeof(WireLayout);
  l.capacity = kWireDepth;
  l.frame_size = sizeof(shm::Stamped<AnalogFrame>);
  l.type_sizes = {sizeof(AnalogFrame),
                  sizeof(WireSignal),
                  sizeof(shm::AtomicSlot<AnalogFrame>),
                  sizeof(shm::SegmentHeader),
                  sizeof(shm::PeerSlot),
                  0,
                  0,
                  0};
  return l;
}

std::uint64_t channel_seed(std::uint64_t run_seed, std::uint32_t side, std::uint32_t channel) {
  // splitmix64 of the triple: independent streams per channel from one recorded seed.
  std::uint64_t z = run_seed + 0x9E3779B97F4A7C15ULL * (1 + side * 16 + channel);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

VirtualWire::VirtualWire(shm::Segment segment, shm::Side side,
                         const std::vector<ChannelSettings>& inputs,
                         const std::vector<ChannelSettings>& outputs, std::uint64_t seed,
                         const WireOptions& options)
    : segment_(std::move(segment)),
      options_(options),
      // The liveness slot tells a second rig that this name is in use, and the controller's
      // wire that its plant died; the loops never read it.
      liveness_(segment_.header(), side, 100'000'000),
      doorbell_self_(segment_.header(), side),
      doorbell_peer_(segment_.header(),
                     side == shm::Side::kPlant ? shm::Side::kController : shm::Side::kPlant),
      reader_(&input_of(*static_cast<WireLayout*>(segment_.payload()), side)),
      heartbeat_reader_(&input_of(*static_cast<WireLayout*>(segment_.payload()), side)),
      writer_(&output_of(*static_cast<WireLayout*>(segment_.payload()), side)) {
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    adcs_.emplace_back(inputs[i], channel_seed(seed, static_cast<std::uint32_t>(side),
                                               static_cast<std::uint32_t>(i)));
  }
  for (const auto& c : outputs) dacs_.emplace_back(c);
}

Expected<std::unique_ptr<VirtualWire>> VirtualWire::create(
    const std::string& name, shm::Side side, const std::vector<ChannelSettings>& inputs,
    const std::vector<ChannelSettings>& outputs, std::uint64_t seed, const WireOptions& options) {
  if (auto ok = check_channels(inputs, "input"); !ok) return ok.error();
  if (auto ok = check_channels(outputs, "output"); !ok) return ok.error();
  auto seg = shm::Segment::create(name, wire_layout_info());
  if (!seg) return seg.error();
  new (seg->payload()) WireLayout{};
  seg->mark_ready();
  return std::unique_ptr<VirtualWire>(
      new VirtualWire(std::move(*seg), side, inputs, outputs, seed, options));
}

Expected<std::unique_ptr<VirtualWire>> VirtualWire::open(
    const std::string& name, shm::Side side, const std::vector<ChannelSettings>& inputs,
    const std::vector<ChannelSettings>& outputs, std::uint64_t seed, const WireOptions& options) {
  if (auto ok = check_channels(inputs, "input"); !ok) return ok.error();
  if (auto ok = check_channels(outputs, "output"); !ok) return ok.error();
  auto seg = shm::Segment::open(name, wire_layout_info());
  if (!seg) return seg.error();
  return std::unique_ptr<VirtualWire>(
      new VirtualWire(std::move(*seg), side, inputs, outputs, seed, options));
}

void VirtualWire::accept(const AnalogFrame& f, std::uint64_t seq, std::int64_t stamp_ns) noexcept {
  if (have_input_ && seq > last_seq_ + 1) counters_.lost_frames += seq - last_seq_ - 1;
  std::memcpy(&last_in_, &f, analog_frame_bytes(adcs_.size()));  // the channels in use
  have_input_ = true;
  last_seq_ = seq;
  last_stamp_ns_ = stamp_ns;
}

IoStatus VirtualWire::read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept {
  ++counters_.reads;
  // The channels past the count in use are never read: only the header is cleared (a frame
  // of 32 channels zeroed on every read costs the loop more than it reads).
  AnalogFrame frame;
  frame.count = 0;
  frame.digital = 0;
  frame.source_stamp_ns = 0;
  const shm::SampleInfo info =
      lockstep_ && awaited_ > 0 ? reader_.read_at(awaited_, frame, analog_frame_bytes(adcs_.size()))
                                : reader_.read(frame, analog_frame_bytes(adcs_.size()));
  if (info.status == shm::ChannelStatus::kCorrupt) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  // In order (lock-step), the frame waited for is gone only if the writer ran a whole slot
  // array ahead, which the hand-off does not allow: a broken wire, not data.
  if (lockstep_ && awaited_ > 0 && info.status == shm::ChannelStatus::kBusy) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  // A frame with an impossible channel count is corrupt memory, not data.
  if (info.status == shm::ChannelStatus::kOk && frame.count != adcs_.size()) {
    ++counters_.errors;
    return IoStatus::kError;
  }
  // The ADC sees the newest frame that has come through the delay; one that has not yet is
  // kept (the newest stays readable in shared memory meanwhile).
  const std::uint64_t before = last_seq_;
  if (have_pending_ && pending_stamp_ns_ + delay_ns_ <= now_ns) {
    accept(pending_, pending_seq_, pending_stamp_ns_);
    have_pending_ = false;
  }
  const bool newer = info.status == shm::ChannelStatus::kOk &&
                     (!have_input_ || info.seq != last_seq_) &&
                     !(have_pending_ && info.seq == pending_seq_);
  if (newer) {
    if (info.stamp_ns + delay_ns_ <= now_ns) {
      accept(frame, info.seq, info.stamp_ns);
      have_pending_ = false;
    } else if (!have_pending_) {
      std::memcpy(&pending_, &frame, analog_frame_bytes(adcs_.size()));
      pending_seq_ = info.seq;
      pending_stamp_ns_ = info.stamp_ns;
      have_pending_ = true;
    }
  }
  if (!have_input_) return IoStatus::kNoData;
  out.fresh = last_seq_ != before;
  out.heartbeat = (last_in_.digital & 1u) != 0;
  out.seq = last_seq_;
  out.age_ns = now_ns - last_stamp_ns_;  // a held value ages until the writer updates it
  out.source_stamp_ns = last_in_.source_stamp_ns;
  if (!out.fresh) ++counters_.stale_reads;
  for (std::size_t i = 0; i < adcs_.size(); ++i) {
    const AdcSample s = analog_ ? adcs_[i].sample(last_in_.physical[i], out.fresh, t_s)
                                : adcs_[i].pass(last_in_.physical[i], out.fresh, t_s);
    out.value[i] = s.value;
    out.code[i] = s.code;
    out.flags[i] = s.flags;
    const auto& c = adcs_[i].counts();
    counters_.saturated[i] = c.saturated;
    counters_.dropped[i] = c.dropped;
    counters_.spikes[i] = c.spikes;
    counters_.frozen[i] = c.frozen;
    counters_.nans[i] = c.nans;
    counters_.offset[i] = c.offset;
  }
  return IoStatus::kOk;
}

IoStatus VirtualWire::read_heartbeat(bool& level) noexcept {
  AnalogFrame frame{};
  // The digital lines come before the channels: no channel need cross for them.
  const shm::SampleInfo info = heartbeat_reader_.read(frame, analog_frame_bytes(0));
  if (info.status == shm::ChannelStatus::kCorrupt) return IoStatus::kError;
  if (info.status != shm::ChannelStatus::kOk) return IoStatus::kNoData;
  // Delayed: the newest frame once it is through the delay; until then the level before it.
  if (!heartbeat_delayed_ || info.stamp_ns + delay_ns_ <= monotonic_ns()) {
    heartbeat_level_ = (frame.digital & 1u) != 0;
    heartbeat_seen_ = true;
  }
  if (!heartbeat_seen_) return IoStatus::kNoData;
  level = heartbeat_level_;
  return IoStatus::kOk;
}

VirtualWire::~VirtualWire() {
  liveness_.detach();
  doorbell_peer_.ring();  // a lock-step peer waiting for us sees the end at once
}

IoStatus VirtualWire::write_outputs(const std::array<double, kMaxChannels>& eng, bool heartbeat,
                                    std::int64_t now_ns) noexcept {
  AnalogFrame frame;  // only the channels in use are written and cross
  frame.count = static_cast<std::uint32_t>(dacs_.size());
  frame.digital = heartbeat ? 1u : 0u;
  frame.source_stamp_ns = last_stamp_ns_;
  for (std::size_t i = 0; i < dacs_.size(); ++i) {
    frame.physical[i] = analog_ ? dac_output(dacs_[i], eng[i]) : eng[i];
  }
  out_seq_ = writer_.write(frame, now_ns, analog_frame_bytes(dacs_.size()));
  if (wake_peer_ && !lockstep_) doorbell_peer_.ring();
  if (lockstep_) {
    doorbell_peer_.ring();
    // A side whose input was there when it asked (the busier side) likely finds the next one
    // written already too: its lines come over while this side finishes its cycle, instead of
    // at the read. The waiting side does not: it would take the peer's line mid-write.
    if (input_was_ready_) reader_.prefetch(awaited_ + 1, analog_frame_bytes(adcs_.size()));
    // Thousands of frames a millisecond: the liveness slot needs only a beat now and then.
    if ((out_seq_ & 63u) == 1u) liveness_.beat(out_seq_, monotonic_ns());
  } else {
    liveness_.beat(out_seq_, monotonic_ns());
  }
  ++counters_.frames_written;
  return IoStatus::kOk;
}

}  // namespace hil::daq
