#include "shm/segment.hpp"

#include <boost/interprocess/mapped_region.hpp>
#include <boost/interprocess/shared_memory_object.hpp>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <linux/futex.h>
#include <new>
#include <pwd.h>
#include <string>

#include "core/clock.hpp"
#include "core/cpu_relax.hpp"

namespace bip = boost::interprocess;

namespace hil::shm {

struct Segment::Impl {
  bip::shared_memory_object object;
  bip::mapped_region region;
};

namespace {

std::string describe(const std::string& name) { return "shared-memory segment '" + name + "'"; }

// Copies the plain fields of a header out of untrusted memory before looking at them; the
// magic is read first (acquire), pairing with the creator's release store of it.
HeaderFields snapshot(void* base) {
  HeaderFields h;
  const std::uint64_t magic =
      std::atomic_ref<std::uint64_t>(static_cast<HeaderFields*>(base)->magic)
          .load(std::memory_order_acquire);
  std::memcpy(&h, base, sizeof(HeaderFields));
  h.magic = magic;
  return h;
}

Expected<Segment::Impl> map_existing(const std::string& name, bip::mode_t mode) {
  try {
    Segment::Impl impl{bip::shared_memory_object(bip::open_only, name.c_str(), mode), {}};
    bip::offset_t size = 0;
    if (!impl.object.get_size(size) || size < static_cast<bip::offset_t>(sizeof(SegmentHeader))) {
      // Size 0 is also a creator between shm_open and ftruncate: worth a retry.
      auto e = fail(describe(name) + ": " + std::to_string(size) +
                    " bytes, too small for an ehs-hil header (foreign or truncated)");
      e.transient = size == 0;
      return e;
    }
    impl.region = bip::mapped_region(impl.object, mode);
    return impl;
  } catch (const bip::interprocess_exception& e) {
    auto err = fail(describe(name) + ": cannot open: " + e.what());
    err.transient = e.get_error_code() == bip::not_found_error;
    return err;
  }
}

}  // namespace

Expected<void> validate_header(const HeaderFields& h, std::size_t mapped_size,
                               const LayoutInfo& want) {
  auto mismatch = [](const char* field, std::uint64_t got, std::uint64_t expected) {
    return fail(std::string("header field ") + field + " is " + std::to_string(got) +
                ", expected " + std::to_string(expected));
  };
  if (h.magic != kSegmentMagic) return fail("bad magic: not an ehs-hil segment");
  if (h.header_version != kHeaderVersion) {
    return mismatch("header_version", h.header_version, kHeaderVersion);
  }
  if (h.header_size != sizeof(SegmentHeader)) {
    return mismatch("header_size", h.header_size, sizeof(SegmentHeader));
  }
  if (h.payload_offset != kPayloadOffset) {
    return mismatch("payload_offset", h.payload_offset, kPayloadOffset);
  }
  if (h.total_size != mapped_size) return mismatch("total_size", h.total_size, mapped_size);
  const LayoutInfo& l = h.layout;
  if (l.layout_id != want.layout_id) return mismatch("layout_id", l.layout_id, want.layout_id);
  if (l.layout_version != want.layout_version) {
    return mismatch("layout_version", l.layout_version, want.layout_version);
  }
  if (l.payload_size != want.payload_size) {
    return mismatch("payload_size", l.payload_size, want.payload_size);
  }
  if (kPayloadOffset + static_cast<std::uint64_t>(l.payload_size) > mapped_size) {
    return fail("payload extends past the end of the segment");
  }
  if (l.capacity != want.capacity) return mismatch("capacity", l.capacity, want.capacity);
  if (l.frame_size != want.frame_size) return mismatch("frame_size", l.frame_size, want.frame_size);
  for (std::size_t i = 0; i < kMaxTypeSizes; ++i) {
    if (l.type_sizes[i] != want.type_sizes[i]) {
      return mismatch(("type_sizes[" + std::to_string(i) + "]").c_str(), l.type_sizes[i],
                      want.type_sizes[i]);
    }
  }
  if (h.creator_pid <= 0) return mismatch("creator_pid", 0, 1);
  return {};
}

std::string segment_name(const std::string& prefix, const std::string& instance,
                         const std::string& role) {
  const passwd* pw = getpwuid(getuid());
  const std::string user = pw != nullptr ? pw->pw_name : "uid" + std::to_string(getuid());
  return prefix + "-" + user + "-" + instance + "-" + role;
}

bool process_alive(std::int32_t pid) noexcept {
  if (pid <= 0) return false;
  return kill(pid, 0) == 0 || errno == EPERM;
}

Segment::Segment(std::string name, std::unique_ptr<Impl> impl, bool owner)
    : name_(std::move(name)), impl_(std::move(impl)), owner_(owner) {}
Segment::Segment(Segment&&) noexcept = default;
Segment& Segment::operator=(Segment&& other) noexcept {
  if (this != &other) {
    if (owner_ && impl_) remove(name_);
    name_ = std::move(other.name_);
    impl_ = std::move(other.impl_);
    owner_ = other.owner_;
    other.owner_ = false;
  }
  return *this;
}
Segment::~Segment() {
  if (owner_ && impl_) remove(name_);
}

SegmentHeader& Segment::header() const noexcept {
  return *static_cast<SegmentHeader*>(impl_->region.get_address());
}
void* Segment::payload() const noexcept {
  return static_cast<char*>(impl_->region.get_address()) + kPayloadOffset;
}

bool Segment::remove(const std::string& name) noexcept {
  return bip::shared_memory_object::remove(name.c_str());
}

bool Segment::remove_if_stale(const std::string& name) noexcept {
  try {
    auto existing = map_existing(name, bip::read_only);
    if (!existing) return false;
    const HeaderFields h = snapshot(existing->region.get_address());
    if (h.magic != kSegmentMagic || process_alive(h.creator_pid)) return false;
  } catch (...) {
    return false;
  }
  return remove(name);
}

Expected<Segment> Segment::create(const std::string& name, const LayoutInfo& layout) {
  const std::size_t total = kPayloadOffset + layout.payload_size;
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      bip::permissions perm(0600);
      auto impl = std::make_unique<Impl>(Impl{
          bip::shared_memory_object(bip::create_only, name.c_str(), bip::read_write, perm), {}});
      impl->object.truncate(static_cast<bip::offset_t>(total));
      impl->region = bip::mapped_region(impl->object, bip::read_write);
      void* base = impl->region.get_address();
      std::memset(base, 0, total);
      auto* hdr = new (base) SegmentHeader{};
      HeaderFields* h = &hdr->fields;
      h->header_version = kHeaderVersion;
      h->header_size = sizeof(SegmentHeader);
      h->total_size = total;
      h->payload_offset = kPayloadOffset;
      h->layout = layout;
      h->creator_pid = static_cast<std::int32_t>(getpid());
      h->generation =
          static_cast<std::uint64_t>(monotonic_ns()) ^ (static_cast<std::uint64_t>(getpid()) << 40);
      // The magic goes in last: an opener that sees it sees every other field too.
      std::atomic_ref<std::uint64_t>(h->magic).store(kSegmentMagic, std::memory_order_release);
      return Segment(name, std::move(impl), true);
    } catch (const bip::interprocess_exception& e) {
      if (e.get_error_code() != bip::already_exists_error) {
        return fail(describe(name) + ": cannot create: " + e.what());
      }
    }
    // The name exists: replace it only if it is ours and its creator is dead.
    auto existing = map_existing(name, bip::read_only);
    if (!existing) return fail(existing.error().message + "; refusing to replace it");
    const HeaderFields h = snapshot(existing->region.get_address());
    if (h.magic != kSegmentMagic) {
      return fail(describe(name) +
                  " exists and is not an ehs-hil segment (bad magic); "
                  "refusing to replace it - remove /dev/shm/" +
                  name + " if it is garbage");
    }
    if (process_alive(h.creator_pid)) {
      return fail(describe(name) + " is in use by a live rig (creator pid " +
                  std::to_string(h.creator_pid) + "); choose another rig.instance");
    }
    remove(name);  // stale: its creator is gone
  }
  return fail(describe(name) + ": could not replace the stale segment");
}

Expected<Segment> Segment::open(const std::string& name, const LayoutInfo& layout) {
  auto impl = map_existing(name, bip::read_write);
  if (!impl) return impl.error();
  const HeaderFields h = snapshot(impl->region.get_address());
  if (h.magic == 0) {  // zero-filled: the creator has not written the header yet
    return fail_transient(describe(name) + ": header not written yet (magic 0)");
  }
  if (auto ok = validate_header(h, impl->region.get_size(), layout); !ok) {
    return fail(describe(name) + ": " + ok.error().message);
  }
  auto seg = Segment(name, std::make_unique<Impl>(std::move(*impl)), false);
  if (seg.header().ready.load(std::memory_order_acquire) != 1) {
    return fail_transient(describe(name) + ": not ready (its creator is still setting it up)");
  }
  return seg;
}

Liveness::Liveness(SegmentHeader& header, Side side, std::int64_t stall_ns) noexcept
    : h_(&header),
      self_(static_cast<std::size_t>(side)),
      other_(1 - static_cast<std::size_t>(side)),
      stall_ns_(stall_ns) {
  PeerSlot& me = h_->peers[self_];
  me.stamp_ns.store(monotonic_ns(), std::memory_order_relaxed);
  me.attaches.fetch_add(1, std::memory_order_relaxed);
  me.pid.store(static_cast<std::int32_t>(getpid()), std::memory_order_release);
}

void Liveness::detach() noexcept { h_->peers[self_].pid.store(0, std::memory_order_release); }

void Liveness::beat(std::uint64_t cycle, std::int64_t now_ns) noexcept {
  PeerSlot& me = h_->peers[self_];
  me.cycle.store(cycle, std::memory_order_relaxed);
  me.stamp_ns.store(now_ns, std::memory_order_release);
}

PeerState Liveness::peer(std::int64_t now_ns) const noexcept {
  const PeerSlot& p = h_->peers[other_];
  const std::int32_t pid = p.pid.load(std::memory_order_acquire);
  if (pid == 0) return PeerState::kAbsent;
  const std::int64_t age = now_ns - p.stamp_ns.load(std::memory_order_acquire);
  if (age <= stall_ns_) return PeerState::kAlive;
  return process_alive(pid) ? PeerState::kStalled : PeerState::kDead;
}

std::uint64_t Liveness::peer_cycle() const noexcept {
  return h_->peers[other_].cycle.load(std::memory_order_relaxed);
}

Doorbell::Doorbell(SegmentHeader& header, Side side) noexcept
    : word_(&header.futex_word[static_cast<std::size_t>(side)].word) {}

void Doorbell::ring() noexcept {
  // No locked instruction while nobody has said it may sleep: a lock-step side rings after
  // every frame, and a locked instruction would wait for the frame's stores to drain before the
  // side could go on. A waiter that set its bit in the instant before our frame became visible
  // re-checks when its sleep slice ends (the slice bounds the cost of that rare race).
  std::uint32_t old = word_->load(std::memory_order_relaxed);
  if ((old & kWaiting) == 0) return;
  // Count the ring (low 31 bits) and clear the waiting bit in one step; the word is shared
  // memory, so whatever it holds is only ever a counter and a flag.
  while (!word_->compare_exchange_weak(old, (old + 1) & ~kWaiting, std::memory_order_seq_cst,
                                       std::memory_order_relaxed)) {
  }
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word_), FUTEX_WAKE, 1, nullptr, nullptr, 0);
}

void Doorbell::block(std::uint32_t seen, std::int64_t slice_ns) noexcept {
  const timespec ts = to_timespec(slice_ns);
  // Not FUTEX_PRIVATE: the word lives in memory shared between processes.
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word_), FUTEX_WAIT, seen, &ts, nullptr, 0);
}

void Doorbell::cpu_relax() noexcept { hil::cpu_relax(); }
std::int64_t Doorbell::now() noexcept { return monotonic_ns(); }

}  // namespace hil::shm
