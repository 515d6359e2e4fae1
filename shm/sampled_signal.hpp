#pragma once
// Latest-value channel for sampled signals, like a DAQ card's output register: the writer
// overwrites, the reader takes the newest complete frame and learns whether it is new or stale.
// Seqlock per slot over a small slot array, so a slow reader is never blocked by the writer.
// The words are release-stored and acquire-loaded instead of using standalone fences: free on
// x86, and visible to ThreadSanitizer, which does not model atomic_thread_fence.
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "core/clock.hpp"
#include "shm/atomic_slot.hpp"

namespace hil::shm {

/// @rt A hint to bring the cache lines of [p, p + bytes) to this core: for writing (ForWrite 1)
/// or for reading (0).
template <int ForWrite>
inline void prefetch_lines(const void* p, std::size_t bytes) noexcept {
  const auto* c = static_cast<const char*>(p);
  for (std::size_t b = 0; b < bytes; b += kCacheLine) __builtin_prefetch(c + b, ForWrite, 3);
}

/// The shared part: only atomics, no pointers.
template <typename T, std::size_t Depth = 4>
struct SampledSignalStorage {
  static_assert(Depth >= 2 && (Depth & (Depth - 1)) == 0, "depth: a power of two");
  static constexpr std::size_t kDepth = Depth;
  alignas(kCacheLine) std::atomic<std::uint64_t> published{0};  ///< seq of the newest frame
  /// A slot on whole cache lines of its own: a frame read takes as few lines from the
  /// writer's core as its size allows (a 104-byte slot otherwise straddles three every other
  /// slot).
  struct alignas(2 * kCacheLine) Slot : AtomicSlot<T> {};
  Slot slots[Depth];
};

/// Writer handle. @rt for write.
template <typename T, std::size_t Depth = 4>
class SampledSignalWriter {
 public:
  using Storage = SampledSignalStorage<T, Depth>;
  /// @nonrt A restarted writer continues the sequence found in memory.
  explicit SampledSignalWriter(Storage* s) noexcept
      : s_(s), seq_(s->published.load(std::memory_order_acquire)) {}

  /// @rt Publishes a new value with the given stamp; returns its sequence number. Only the
  /// first payload_bytes of the value cross (a frame whose tail is unused: a one-channel
  /// command then takes one cache line instead of two from the writer's core).
  std::uint64_t write(const T& value, std::int64_t stamp_ns,
                      std::size_t payload_bytes = sizeof(T)) noexcept {
    const std::uint64_t n = ++seq_;
    auto& slot = s_->slots[n & (Depth - 1)];
    slot.version.store(2 * n - 1, std::memory_order_relaxed);  // odd: being written
    slot.store(n, stamp_ns, value, std::memory_order_release,
               AtomicSlot<T>::words_for(payload_bytes));
    slot.version.store(2 * n, std::memory_order_release);
    s_->published.store(n, std::memory_order_release);
    // Take the next slot's lines in use for writing now, while the loop computes: its store
    // then does not wait for the reader's core to give them up.
    prefetch_lines<1>(&s_->slots[(n + 1) & (Depth - 1)], AtomicSlot<T>::bytes_for(payload_bytes));
    return n;
  }
  /// @rt Same, stamped with the current time.
  std::uint64_t write(const T& value) noexcept { return write(value, monotonic_ns()); }

 private:
  Storage* s_;
  std::uint64_t seq_;
};

/// Result of a latest-value read.
struct SampleInfo {
  ChannelStatus status = ChannelStatus::kEmpty;
  bool fresh = false;         ///< a frame not returned by the previous read
  std::uint64_t seq = 0;      ///< its sequence number
  std::uint64_t skipped = 0;  ///< frames published since the previous read and never seen
  std::int64_t stamp_ns = 0;  ///< writer's stamp
};

/// Reader handle. @rt for read.
template <typename T, std::size_t Depth = 4>
class SampledSignalReader {
 public:
  using Storage = SampledSignalStorage<T, Depth>;
  /// @nonrt Attaches to storage.
  explicit SampledSignalReader(Storage* s) noexcept : s_(s) {}

  /// @rt Copies the newest complete frame's payload into out (untouched unless kOk); only its
  /// first payload_bytes (see the writer's write): the rest of out is left as it was, so that
  /// a frame with room for many channels and few in use costs what those few cost.
  SampleInfo read(T& out, std::size_t payload_bytes = sizeof(T)) noexcept {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const std::uint64_t n = s_->published.load(std::memory_order_acquire);
      if (n == 0) return {};  // kEmpty: nothing published yet
      SampleInfo info = read_slot(n, out, payload_bytes);
      if (info.status != ChannelStatus::kBusy) return info;  // else overwritten while copying
    }
    SampleInfo busy;
    busy.status = ChannelStatus::kBusy;
    return busy;
  }

  /// @rt Copies frame n, if it is published and still held (a lock-step reader takes the frames
  /// in order, one behind the writer at most); kEmpty if not yet published, kBusy if gone.
  /// Judged by the slot's version alone: the frame's own lines, not the published counter's
  /// line as well (a cache-line transfer from the writer's core fewer per hand-off).
  SampleInfo read_at(std::uint64_t n, T& out, std::size_t payload_bytes = sizeof(T)) noexcept {
    if (!written(n)) return {};
    return read_slot(n, out, payload_bytes);
  }

  /// @rt Whether frame n has been written completely (its slot's version has reached it; a
  /// version only grows, so also once a later frame took the slot). Lock-step waits on it.
  [[nodiscard]] bool written(std::uint64_t n) const noexcept {
    return n > 0 && s_->slots[n & (Depth - 1)].version.load(std::memory_order_acquire) >= 2 * n;
  }

  /// @rt Asks for the lines of frame n's first payload_bytes ahead of the read (a hint, no
  /// wait): a lock-step reader whose peer has likely written the frame already brings it over
  /// while it finishes its own work.
  void prefetch(std::uint64_t n, std::size_t payload_bytes = sizeof(T)) const noexcept {
    prefetch_lines<0>(&s_->slots[n & (Depth - 1)], AtomicSlot<T>::bytes_for(payload_bytes));
  }

  /// @rt Sequence of the newest frame published, without reading it.
  [[nodiscard]] std::uint64_t published() const noexcept {
    return s_->published.load(std::memory_order_acquire);
  }

 private:
  SampleInfo read_slot(std::uint64_t n, T& out, std::size_t payload_bytes) noexcept {
    SampleInfo info;
    const auto& slot = s_->slots[n & (Depth - 1)];
    const std::uint64_t v1 = slot.version.load(std::memory_order_acquire);
    // Only the words in use are loaded, into out's own bytes once the versions agree: a
    // payload with room for 32 channels and 5 in use is neither cleared nor copied whole.
    std::uint64_t seq = 0;
    std::int64_t stamp_ns = 0;
    T payload;
    slot.load(seq, stamp_ns, payload, std::memory_order_acquire,
              AtomicSlot<T>::words_for(payload_bytes));
    const std::uint64_t v2 = slot.version.load(std::memory_order_relaxed);
    if (v1 != v2 || v1 != 2 * n) {  // being written, or already holds a later frame
      info.status = ChannelStatus::kBusy;
      return info;
    }
    if (seq != n) {
      info.status = ChannelStatus::kCorrupt;
      return info;
    }
    std::memcpy(static_cast<void*>(&out), &payload, std::min(payload_bytes, sizeof(T)));
    info.status = ChannelStatus::kOk;
    info.seq = n;
    info.stamp_ns = stamp_ns;
    info.fresh = n != last_seq_;
    // A restarted writer may begin below what we saw; never report a negative gap.
    info.skipped = (n > last_seq_ + 1) ? n - last_seq_ - 1 : 0;
    last_seq_ = n;
    return info;
  }
  Storage* s_;
  std::uint64_t last_seq_ = 0;
};

}  // namespace hil::shm
