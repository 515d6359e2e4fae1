#include "daq/reattaching_wire.hpp"

#include <chrono>

namespace hil::daq {

ReattachingWire::ReattachingWire(std::unique_ptr<VirtualWire> wire, std::string segment_name,
                                 std::vector<ChannelSettings> inputs,
                                 std::vector<ChannelSettings> outputs, std::uint64_t seed)
    : wire_(std::move(wire)),
      name_(std::move(segment_name)),
      inputs_(std::move(inputs)),
      outputs_(std::move(outputs)),
      seed_(seed),
      current_(wire_.get()),
      generation_(wire_->segment().header().fields.generation),
      options_(wire_->options()) {
  helper_ = std::thread([this] { watch(); });
}

ReattachingWire::~ReattachingWire() {
  stop_ = true;
  helper_.join();
  delete ready_.exchange(nullptr);
  delete retired_.exchange(nullptr);
}

IoStatus ReattachingWire::read_inputs(InputFrame& out, double t_s, std::int64_t now_ns) noexcept {
  if (VirtualWire* fresh = ready_.exchange(nullptr)) {
    // Swap at a sample boundary; the old wire goes back to the helper to be closed. If the
    // helper has not taken the previous one yet, keep the new one for the next period. Only
    // this thread fills retired_, so it stays empty between the test and the store. current_
    // moves on before the old wire is handed back: the helper deletes what it finds retired
    // and then reads current_, which must never be that wire.
    if (retired_.load() == nullptr) {
      VirtualWire* old = wire_.release();
      wire_.reset(fresh);
      current_.store(fresh);
      retired_.store(old);
      generation_ = wire_->segment().header().fields.generation;
      ++reattached_;
      for (std::size_t i = 0; i < retuned_.size(); ++i) {
        if (retuned_[i].set)
          (void)wire_->retune_input(i, retuned_[i].noise_lsb, retuned_[i].faults);
      }
    } else {
      ready_.store(fresh);
    }
  }
  return wire_->read_inputs(out, t_s, now_ns);
}

void ReattachingWire::watch() {
  while (!stop_) {
    // Only this thread deletes retired wires, and only here: a wire it looks at below stays
    // valid until its next turn even if the loop retires it meanwhile.
    delete retired_.exchange(nullptr);
    // Only when the plant of the segment in use is gone, and nothing is waiting to be taken.
    const shm::PeerState p = current_.load()->peer_process(monotonic_ns());
    const bool gone = p == shm::PeerState::kDead || p == shm::PeerState::kAbsent;
    if (gone && ready_.load() == nullptr && retired_.load() == nullptr) {
      auto w = VirtualWire::open(name_, shm::Side::kController, inputs_, outputs_, seed_, options_);
      if (w && (*w)->segment().header().fields.generation != generation_.load()) {
        ready_.store(w->release());
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace hil::daq
