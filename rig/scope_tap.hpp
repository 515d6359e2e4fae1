#pragma once
// The live scope's tap: every n-th telemetry record of a process, as the numbers of its CSV
// row, in a shared-memory ring that overwrites the oldest (rig.scope_decimation). The recorder's
// writer thread fills it, never the loop; a scope that reads slowly, or not at all, loses old
// samples and costs the rig nothing. The column names travel with it (the CSV header), so the
// scope needs no record type. The segment is an untrusted boundary for its reader: the header
// is validated by shm::Segment, the column count and names here.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/expected.hpp"
#include "shm/segment.hpp"
#include "shm/spsc_ring.hpp"

namespace hil::rig {

/// A record's every column: a six-axis platform's controller (73 with its 24 sensors, 6
/// commands and 8 law signals) and plant (66 with its 36 outputs) fit; a tap of more columns
/// than this is refused by its readers.
inline constexpr std::size_t kScopeColumns = 96;
inline constexpr std::size_t kScopeDepth = 2048;  // 20 s at 100 samples a second

/// One sample: the numbers of one CSV row, in column order.
struct ScopeFrame {
  std::uint32_t count = 0;
  std::uint32_t reserved = 0;
  std::array<double, kScopeColumns> value{};
};

using ScopeRing = shm::SpscRingStorage<ScopeFrame, kScopeDepth, shm::FullPolicy::kOverwriteOldest>;

/// Payload of a tap segment.
struct ScopeLayout {
  std::array<char, 4096> columns;  ///< the CSV header, NUL-terminated
  std::uint32_t column_count;
  ScopeRing ring;
};

shm::LayoutInfo scope_layout_info() noexcept;

/// Collects a record's fields as numbers (the same field list as its CSV row, see CsvRow).
class ValueRow {
 public:
  explicit ValueRow(ScopeFrame& f) noexcept : f_(f) { f_.count = 0; }
  ValueRow& sci(const char*, double v, int) noexcept { return put(v); }
  ValueRow& fixed(const char*, double v, int) noexcept { return put(v); }
  template <typename Int>
  ValueRow& integer(const char*, Int v) noexcept {
    return put(static_cast<double>(v));
  }

 private:
  ValueRow& put(double v) noexcept {
    if (f_.count < kScopeColumns) f_.value[f_.count++] = v;
    return *this;
  }
  ScopeFrame& f_;
};

/// The writing side, in the process (its recorder's writer thread).
class ScopeTap {
 public:
  /// @nonrt Creates the segment (0600, exclusive; a dead process's stale one is replaced).
  static Expected<std::unique_ptr<ScopeTap>> create(const std::string& name,
                                                    const std::string& header);
  /// Pushes one sample; the oldest unread one goes if the ring is full.
  void push(const ScopeFrame& f) noexcept { (void)writer_.try_push(f); }

 private:
  explicit ScopeTap(shm::Segment seg);
  shm::Segment seg_;
  shm::RingWriter<ScopeRing> writer_;
};

/// The reading side, in the scope.
class ScopeReader {
 public:
  /// @nonrt Opens and validates a tap; an error if absent, foreign or malformed.
  static Expected<std::unique_ptr<ScopeReader>> open(const std::string& name);
  [[nodiscard]] const std::vector<std::string>& columns() const noexcept { return columns_; }
  /// Takes up to max samples into rows (each the first columns().size() numbers).
  std::size_t drain(std::vector<std::vector<double>>& rows, std::size_t max);
  /// False once the process that created the tap is gone.
  [[nodiscard]] bool writer_alive() const noexcept;
  /// Samples the writer discarded before they were read (the scope fell behind).
  [[nodiscard]] std::uint64_t dropped() const noexcept;

 private:
  ScopeReader(shm::Segment seg, std::vector<std::string> columns);
  shm::Segment seg_;
  std::vector<std::string> columns_;
  shm::RingReader<ScopeRing> reader_;
};

/// @nonrt The tap's segment name for a rig instance and a role ("plant", "controller").
std::string scope_segment_name(const std::string& prefix, const std::string& instance,
                               const std::string& role);

/// @nonrt Removes the taps of a rig instance whose process is dead (killed before it could
/// remove its own): each process does it as it starts and as it ends, the scope when it finds
/// one. Returns how many were removed.
int remove_stale_taps(const std::string& prefix, const std::string& instance);

}  // namespace hil::rig
