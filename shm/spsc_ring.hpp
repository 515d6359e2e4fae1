#pragma once
// Single-producer single-consumer ring in shared memory (after rigtorp/SPSCQueue and iceoryx):
// monotonically increasing 64-bit indices on separate cache lines, slots addressed by
// index & (Capacity-1) so no index read from memory can address outside the array, and cached
// peer indices kept in the process-local handles, never in shared memory.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "core/clock.hpp"
#include "shm/atomic_slot.hpp"

namespace hil::shm {

/// What the producer does when the ring is full.
enum class FullPolicy : std::uint8_t {
  kReject,           ///< try_push fails and counts a rejected frame
  kOverwriteOldest,  ///< the oldest unread frame is discarded and counted (iceoryx's policy)
};

/// The shared part of the ring: only atomics, no pointers. Construct with placement new in the
/// creator; any other process validates it through RingReader/RingWriter. The full policy is
/// part of the type, so that writer and reader cannot disagree about it.
template <typename T, std::size_t Capacity, FullPolicy Policy>
struct SpscRingStorage {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity: a power of two");
  using Value = T;
  static constexpr std::size_t kCapacity = Capacity;
  static constexpr FullPolicy kPolicy = Policy;
  alignas(kCacheLine) std::atomic<std::uint64_t> head{0};     ///< frames ever written
  alignas(kCacheLine) std::atomic<std::uint64_t> tail{0};     ///< frames consumed or dropped
  alignas(kCacheLine) std::atomic<std::uint64_t> dropped{0};  ///< overwritten unread
  std::atomic<std::uint64_t> rejected{0};                     ///< refused when full
  alignas(kCacheLine) AtomicSlot<T> slots[Capacity];
};

/// Producer handle (one per process). @rt for try_push.
template <typename Storage>
class RingWriter {
 public:
  using T = typename Storage::Value;
  static constexpr std::size_t Capacity = Storage::kCapacity;
  /// @nonrt Attaches to storage; a restarted writer resumes from the shared head.
  explicit RingWriter(Storage* storage) noexcept : s_(storage) {
    head_ = s_->head.load(std::memory_order_relaxed);
    cached_tail_ = s_->tail.load(std::memory_order_acquire);
  }

  /// @rt Writes one frame, stamping it with the next sequence number and the current time.
  ChannelStatus try_push(const T& value) noexcept { return try_push(value, monotonic_ns()); }

  /// @rt Same, with a CLOCK_MONOTONIC stamp the caller already took (saves a clock read).
  ChannelStatus try_push(const T& value, std::int64_t stamp_ns) noexcept {
    if (head_ - cached_tail_ >= Capacity) {
      cached_tail_ = s_->tail.load(std::memory_order_acquire);
      if (cached_tail_ > head_ || head_ - cached_tail_ > Capacity) return ChannelStatus::kCorrupt;
      if (head_ - cached_tail_ >= Capacity) {
        if constexpr (Storage::kPolicy == FullPolicy::kReject) {
          s_->rejected.fetch_add(1, std::memory_order_relaxed);
          return ChannelStatus::kFull;
        } else {
          // Discard the oldest unless the consumer takes it first; either way the slot frees.
          std::uint64_t t = cached_tail_;
          while (head_ - t >= Capacity) {
            if (t > head_) return ChannelStatus::kCorrupt;
            if (s_->tail.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel,
                                               std::memory_order_acquire)) {
              s_->dropped.fetch_add(1, std::memory_order_relaxed);
              ++t;
            }
          }
          cached_tail_ = t;
        }
      }
    }
    auto& slot = s_->slots[head_ & (Capacity - 1)];
    slot.store_words(typename AtomicSlot<T>::Frame{head_ + 1, stamp_ns, value});
    ++head_;
    s_->head.store(head_, std::memory_order_release);
    return ChannelStatus::kOk;
  }

 private:
  Storage* s_;
  std::uint64_t head_;
  std::uint64_t cached_tail_;
};

/// Consumer handle (one per process). @rt for try_pop and drain.
template <typename Storage>
class RingReader {
 public:
  using T = typename Storage::Value;
  static constexpr std::size_t Capacity = Storage::kCapacity;
  using Frame = Stamped<T>;
  /// @nonrt Attaches to storage. Under kReject only the reader moves the tail, so a plain
  /// store replaces the compare-exchange.
  explicit RingReader(Storage* storage) noexcept : s_(storage) {
    cached_head_ = s_->head.load(std::memory_order_acquire);
  }

  /// @rt Takes the oldest unread frame.
  ChannelStatus try_pop(Frame& out) noexcept {
    std::uint64_t t = s_->tail.load(std::memory_order_acquire);
    for (int attempt = 0; attempt < 64; ++attempt) {
      if (t >= cached_head_) {
        cached_head_ = s_->head.load(std::memory_order_acquire);
        if (t == cached_head_) return ChannelStatus::kEmpty;
      }
      // Indices come from shared memory: more unread frames than slots is corruption.
      if (t > cached_head_ || cached_head_ - t > Capacity) return ChannelStatus::kCorrupt;
      const Frame f = s_->slots[t & (Capacity - 1)].load_words();
      if constexpr (Storage::kPolicy == FullPolicy::kReject) {
        if (f.seq != t + 1) return ChannelStatus::kCorrupt;
        s_->tail.store(t + 1, std::memory_order_release);
        out = f;
        return ChannelStatus::kOk;
      } else {
        // The CAS fails if the producer discarded this frame meanwhile: the copy may be torn.
        if (s_->tail.compare_exchange_strong(t, t + 1, std::memory_order_acq_rel,
                                             std::memory_order_acquire)) {
          if (f.seq != t + 1) return ChannelStatus::kCorrupt;
          out = f;
          return ChannelStatus::kOk;
        }
      }
    }
    return ChannelStatus::kBusy;
  }

  /// @rt Pops up to max_frames frames into sink(frame); returns how many.
  template <typename Sink>
  std::size_t drain(Sink&& sink, std::size_t max_frames = Capacity) noexcept {
    std::size_t n = 0;
    Frame f;
    while (n < max_frames && try_pop(f) == ChannelStatus::kOk) {
      sink(f);
      ++n;
    }
    return n;
  }

  /// @rt Frames discarded by the overwrite policy so far.
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return s_->dropped.load(std::memory_order_relaxed);
  }
  /// @rt Frames refused by the reject policy so far.
  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return s_->rejected.load(std::memory_order_relaxed);
  }

 private:
  Storage* s_;
  std::uint64_t cached_head_;
};

}  // namespace hil::shm
