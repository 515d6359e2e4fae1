#pragma once
// A POSIX shared-memory segment with a validated header (Boost.Interprocess underneath).
// Layout: [SegmentHeader][padding to 64][payload of payload_size bytes]. The header says what
// the payload is (layout id and version, sizeof of each shared type) so that a reader of another
// build, a foreign segment or garbage is refused before any payload byte is trusted.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>

#include "core/expected.hpp"
#include "shm/atomic_slot.hpp"

namespace hil::shm {

inline constexpr std::uint64_t kSegmentMagic = 0x4548532D48494C31ULL;  // "EHS-HIL1"
inline constexpr std::uint32_t kHeaderVersion = 2;
inline constexpr std::size_t kMaxTypeSizes = 8;
inline constexpr std::size_t kPeerSlots = 2;

/// Which peer slot a process uses in the header.
enum class Side : std::uint32_t { kPlant = 0, kController = 1 };

/// What a payload is: checked field by field on open.
struct LayoutInfo {
  std::uint32_t layout_id = 0;       ///< which payload type
  std::uint32_t layout_version = 0;  ///< bumped on any change of the payload
  std::uint32_t payload_size = 0;    ///< sizeof the payload struct
  std::uint32_t capacity = 0;        ///< ring/slot capacity of the payload's channels
  std::uint32_t frame_size = 0;      ///< sizeof one frame
  std::array<std::uint32_t, kMaxTypeSizes> type_sizes{};  ///< sizeof of every shared type
};

/// Heartbeat of one side, written from its own loop.
struct alignas(kCacheLine) PeerSlot {      // one line each: the two sides write their own
  std::atomic<std::int32_t> pid{0};        ///< attached process, 0 if none
  std::atomic<std::uint32_t> attaches{0};  ///< how many times a process attached
  std::atomic<std::uint64_t> cycle{0};     ///< loop cycle counter
  std::atomic<std::int64_t> stamp_ns{0};   ///< CLOCK_MONOTONIC of the last beat
};

/// The plain, written-once part of the header: copied out and validated before use.
struct HeaderFields {
  std::uint64_t magic;
  std::uint32_t header_version;
  std::uint32_t header_size;
  std::uint64_t total_size;
  std::uint64_t payload_offset;
  LayoutInfo layout;
  std::int32_t creator_pid;
  std::uint32_t reserved;
  std::uint64_t generation;  ///< new for every creation, so a re-attaching peer sees a new rig
};
static_assert(std::is_trivially_copyable_v<HeaderFields>);

/// Fixed header at offset 0 of every segment.
struct SegmentHeader {
  HeaderFields fields;
  std::atomic<std::uint32_t> ready;  ///< 1 once the creator has constructed the payload
  std::atomic<std::int64_t>
      epoch_ns;  ///< the rig's time zero (CLOCK_MONOTONIC), set by the creator
  alignas(kCacheLine) PeerSlot peers[kPeerSlots];
  /// Lock-step wake-ups, one cache line each: a side rings its peer's word every sample, and a
  /// line shared by both words would cross between the cores at every ring.
  struct alignas(kCacheLine) FutexWord {
    std::atomic<std::uint32_t> word;
  };
  FutexWord futex_word[kPeerSlots];
};
static_assert(std::atomic<std::int32_t>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);

/// Payload offset within the segment.
inline constexpr std::size_t kPayloadOffset =
    (sizeof(SegmentHeader) + kCacheLine - 1) / kCacheLine * kCacheLine;

/// @nonrt Validates a header copy against what the caller expects; names the first mismatch.
Expected<void> validate_header(const HeaderFields& h, std::size_t mapped_size,
                               const LayoutInfo& expected);

/// @nonrt Shared-memory name for a rig instance: "ehs-hil-<user>-<instance>-<role>".
std::string segment_name(const std::string& prefix, const std::string& instance,
                         const std::string& role);

/// @nonrt True if a process with this pid exists (kill(pid, 0)).
bool process_alive(std::int32_t pid) noexcept;

/// An open segment mapping. Move-only; the creator removes the name on destruction.
class Segment {
 public:
  /// @nonrt Creates name exclusively (0600). A stale segment whose creator is dead is replaced;
  /// a live rig's segment, or a segment that is not ours, is refused.
  static Expected<Segment> create(const std::string& name, const LayoutInfo& layout);
  /// @nonrt Opens an existing segment and validates its header against layout.
  static Expected<Segment> open(const std::string& name, const LayoutInfo& layout);
  /// @nonrt Removes a segment by name; true if one was removed.
  static bool remove(const std::string& name) noexcept;
  /// @nonrt Removes the segment of that name only if it is ours and its creator is dead (a
  /// process killed before it could remove it); true if one was removed.
  static bool remove_if_stale(const std::string& name) noexcept;

  Segment(Segment&&) noexcept;
  Segment& operator=(Segment&&) noexcept;
  Segment(const Segment&) = delete;
  Segment& operator=(const Segment&) = delete;
  ~Segment();

  /// The header, valid while this object lives.
  [[nodiscard]] SegmentHeader& header() const noexcept;
  /// The payload bytes, valid while this object lives.
  [[nodiscard]] void* payload() const noexcept;
  /// Segment name.
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// True in the process that created it.
  [[nodiscard]] bool owner() const noexcept { return owner_; }
  /// @nonrt Publishes the segment to openers once the payload is constructed.
  void mark_ready() noexcept { header().ready.store(1, std::memory_order_release); }

  struct Impl;  ///< the Boost.Interprocess objects

 private:
  Segment(std::string name, std::unique_ptr<Impl> impl, bool owner);
  std::string name_;
  std::unique_ptr<Impl> impl_;
  bool owner_ = false;
};

/// State of the other side, from its heartbeat and its pid.
enum class PeerState : std::uint8_t { kAbsent, kAlive, kStalled, kDead };

/// Heartbeat writer and peer monitor for one side of a segment. @rt for beat() and peer().
class Liveness {
 public:
  /// @nonrt Claims this side's slot (writes our pid); stall_ns: silence that means stalled.
  Liveness(SegmentHeader& header, Side side, std::int64_t stall_ns) noexcept;
  /// @nonrt Releases the slot (pid 0) so that the peer sees a clean exit.
  void detach() noexcept;
  /// @rt Writes our heartbeat.
  void beat(std::uint64_t cycle, std::int64_t now_ns) noexcept;
  /// @rt State of the other side; checks the pid only when the heartbeat is late.
  [[nodiscard]] PeerState peer(std::int64_t now_ns) const noexcept;
  /// @rt The peer's last cycle counter.
  [[nodiscard]] std::uint64_t peer_cycle() const noexcept;

 private:
  SegmentHeader* h_;
  std::size_t self_;
  std::size_t other_;
  std::int64_t stall_ns_;
};

/// Spin-then-block wait for lock-step: a process-shared futex in the header.
class Doorbell {
 public:
  /// @nonrt side is whose doorbell this is (the side that waits on it).
  Doorbell(SegmentHeader& header, Side side) noexcept;
  /// @rt Wakes the waiter of this doorbell.
  void ring() noexcept;
  /// @rt Waits until pred() is true: spins spin_iterations times, then blocks on the futex in
  /// slices of slice_ns; returns false if timeout_ns passes after the spin first (the clock is
  /// read only then: a hand-off inside the spin costs no clock read). Before blocking the
  /// waiter sets the word's top bit, so that ring() makes the wake-up system call only when
  /// somebody may be asleep (a hand-off inside the spin costs no system call either).
  template <typename Pred>
  bool wait(Pred&& pred, int spin_iterations, std::int64_t slice_ns, std::int64_t timeout_ns) {
    for (int i = 0; i < spin_iterations; ++i) {
      if (pred()) return true;
      cpu_relax();
    }
    const std::int64_t deadline_ns = now() + timeout_ns;
    for (;;) {
      const std::uint32_t seen = word_->fetch_or(kWaiting, std::memory_order_seq_cst) | kWaiting;
      if (pred()) return true;
      if (now() >= deadline_ns) return false;
      block(seen, slice_ns);
    }
  }

 private:
  static void cpu_relax() noexcept;
  static std::int64_t now() noexcept;
  void block(std::uint32_t seen, std::int64_t slice_ns) noexcept;
  static constexpr std::uint32_t kWaiting = 0x80000000u;  ///< a waiter may be blocked
  std::atomic<std::uint32_t>* word_;
};

}  // namespace hil::shm
