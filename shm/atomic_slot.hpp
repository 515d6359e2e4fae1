#pragma once
// A frame stored as an array of 64-bit atomic words, so that a reader racing a writer gets a
// possibly mixed copy (detected and discarded by the caller) but never a data race.
#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace hil::shm {

inline constexpr std::size_t kCacheLine = 64;

/// Every frame in shared memory carries its sequence number and a CLOCK_MONOTONIC stamp.
template <typename T>
struct Stamped {
  std::uint64_t seq;      ///< 1-based count of frames written on the channel
  std::int64_t stamp_ns;  ///< writer's CLOCK_MONOTONIC time of the write
  T payload;
};

/// Storage for one Stamped<T> as relaxed atomic words plus a seqlock version.
template <typename T>
struct AtomicSlot {
  static_assert(std::is_trivially_copyable_v<T>, "shared frames must be trivially copyable");
  using Frame = Stamped<T>;
  static constexpr std::size_t kWords = (sizeof(Frame) + 7) / 8;
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free);

  std::atomic<std::uint64_t> version;
  std::array<std::atomic<std::uint64_t>, kWords> words;

  /// The words that hold the frame's sequence number, stamp and the first payload_bytes of
  /// its payload (all of it by default).
  static constexpr std::size_t words_for(std::size_t payload_bytes) noexcept {
    const std::size_t bytes = offsetof(Frame, payload) + payload_bytes;
    return bytes >= sizeof(Frame) ? kWords : (bytes + 7) / 8;
  }
  /// The slot's bytes in use for such a frame: its version and those words.
  static constexpr std::size_t bytes_for(std::size_t payload_bytes) noexcept {
    return sizeof(std::uint64_t) * (1 + words_for(payload_bytes));
  }

  /// @rt Stores the frame's first `count` words (all by default); order is the caller's
  /// protocol (relaxed for the ring, release for the seqlock, so no word moves before the odd
  /// version that precedes it).
  void store_words(const Frame& f, std::memory_order order = std::memory_order_relaxed,
                   std::size_t count = kWords) noexcept {
    store(f.seq, f.stamp_ns, f.payload, order, count);
  }
  /// @rt The same from its parts, so that a large payload of which only the first words are
  /// in use is neither copied into a frame nor copied whole.
  void store(std::uint64_t seq, std::int64_t stamp_ns, const T& payload, std::memory_order order,
             std::size_t count) noexcept {
    static_assert(offsetof(Frame, payload) == 2 * sizeof(std::uint64_t));
    count = std::min(count, kWords);
    if (count > 0) words[0].store(seq, order);
    if (count > 1) words[1].store(static_cast<std::uint64_t>(stamp_ns), order);
    const auto* bytes = reinterpret_cast<const unsigned char*>(&payload);
    for (std::size_t i = 2; i < count; ++i) {
      std::uint64_t w = 0;
      const std::size_t at = 8 * (i - 2);  // the frame's tail padding past T stores zero
      if (at < sizeof(T)) std::memcpy(&w, bytes + at, std::min<std::size_t>(8, sizeof(T) - at));
      words[i].store(w, order);
    }
  }
  /// @rt Loads the frame's first `count` words (the rest of the frame is zero); order as for
  /// store_words (acquire for the seqlock, so the version re-read that follows cannot move
  /// before any word).
  [[nodiscard]] Frame load_words(std::memory_order order = std::memory_order_relaxed,
                                 std::size_t count = kWords) const noexcept {
    Frame f{};
    load(f.seq, f.stamp_ns, f.payload, order, count);
    return f;
  }
  /// @rt The same into its parts; the payload's bytes past the first `count` words are left
  /// as they are.
  void load(std::uint64_t& seq, std::int64_t& stamp_ns, T& payload, std::memory_order order,
            std::size_t count) const noexcept {
    count = std::min(count, kWords);
    seq = count > 0 ? words[0].load(order) : 0;
    stamp_ns = count > 1 ? static_cast<std::int64_t>(words[1].load(order)) : 0;
    auto* bytes = reinterpret_cast<unsigned char*>(&payload);
    for (std::size_t i = 2; i < count; ++i) {
      const std::uint64_t w = words[i].load(order);
      const std::size_t at = 8 * (i - 2);
      if (at < sizeof(T)) std::memcpy(bytes + at, &w, std::min<std::size_t>(8, sizeof(T) - at));
    }
  }
};

/// Status of a channel operation; loops branch on it, nothing throws.
enum class [[nodiscard]] ChannelStatus : std::uint8_t{
    kOk,       ///< a frame was moved
    kEmpty,    ///< nothing to read
    kFull,     ///< reject policy: the frame was not written
    kBusy,     ///< the writer kept the slot busy; try again next period
    kCorrupt,  ///< an index or sequence read from shared memory is impossible
};

}  // namespace hil::shm
