#pragma once
// The three uses of one telemetry field list (Fields::write<Row>(row, record), naming each field):
// a CSV row, the live scope's numbers and the CSV header, so that a file's header and its rows
// cannot disagree.
#include <bit>
#include <cstdint>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "daq/analog_io.hpp"
#include "recording/record_layout.hpp"
#include "rig/csv_row.hpp"
#include "rig/scope_tap.hpp"

namespace hil::rig {

/// The columns both processes' records end with: this side's wire counters so far (held
/// reads, peer frames overwritten unread, backend errors), the scheduled and live changes
/// applied so far, and CLOCK_MONOTONIC of the sample instant the row is of (its deadline;
/// lock-step: the sample clock).
struct RecordTail {
  std::uint64_t wire_stale_reads = 0, wire_lost_frames = 0, wire_errors = 0;
  std::uint64_t changes = 0;
  std::int64_t instant_ns = 0;

  /// @rt
  static RecordTail of(const daq::WireCounters& wc, std::uint64_t changes,
                       std::int64_t instant_ns) noexcept {
    return {.wire_stale_reads = wc.stale_reads,
            .wire_lost_frames = wc.lost_frames,
            .wire_errors = wc.errors,
            .changes = changes,
            .instant_ns = instant_ns};
  }
  template <typename Row>
  void write(Row& row) const {
    row.integer("wire_stale_reads", wire_stale_reads)
        .integer("wire_lost_frames", wire_lost_frames)
        .integer("wire_errors", wire_errors);
    row.integer("changes", changes).integer("instant_ns", instant_ns);
  }
};

/// A record's fields as 8-byte words, for the recordings (MCAP, HDF5): a double's bits, an
/// integer as int64 or uint64, so that every value is the one the loop had.
class WordRow {
 public:
  explicit WordRow(recording::RecordWords& w) noexcept : w_(w) { w_.count = 0; }
  WordRow& sci(const char*, double v, int) noexcept { return put(std::bit_cast<std::uint64_t>(v)); }
  WordRow& fixed(const char*, double v, int) noexcept {
    return put(std::bit_cast<std::uint64_t>(v));
  }
  template <typename Int>
  WordRow& integer(const char*, Int v) noexcept {
    if constexpr (std::is_signed_v<Int>) {
      return put(static_cast<std::uint64_t>(static_cast<std::int64_t>(v)));
    } else {
      return put(static_cast<std::uint64_t>(v));
    }
  }

 private:
  WordRow& put(std::uint64_t v) noexcept {
    if (w_.count < w_.word.size()) w_.word[w_.count++] = v;
    return *this;
  }
  recording::RecordWords& w_;
};

/// The fields' types, in order.
class TypeRow {
 public:
  TypeRow& sci(const char*, double, int) { return put(recording::ColumnType::kFloat64); }
  TypeRow& fixed(const char*, double, int) { return put(recording::ColumnType::kFloat64); }
  template <typename Int>
  TypeRow& integer(const char*, Int) {
    return put(std::is_signed_v<Int> ? recording::ColumnType::kInt64
                                     : recording::ColumnType::kUint64);
  }
  [[nodiscard]] const std::vector<recording::ColumnType>& types() const noexcept { return t_; }

 private:
  TypeRow& put(recording::ColumnType t) {
    t_.push_back(t);
    return *this;
  }
  std::vector<recording::ColumnType> t_;
};

template <typename Record, typename Fields>
struct FieldList {
  /// @nonrt One row of the CSV (on the recorder's writer thread).
  static void csv(std::FILE* f, const Record& r) {
    CsvRow row;
    Fields::write(row, r);
    row.write(f);
  }
  /// @nonrt The same fields as numbers, for the live scope's tap.
  static void scope(ScopeFrame& f, const Record& r) {
    ValueRow row(f);
    Fields::write(row, r);
  }
  /// @nonrt The same fields as words, for the recordings.
  static void words(recording::RecordWords& w, const Record& r) {
    WordRow row(w);
    Fields::write(row, r);
  }
  /// The types of the fixed fields (those of a Record{}), for the recordings' layout.
  static std::vector<recording::ColumnType> types() {
    TypeRow row;
    Fields::write(row, Record{});
    return row.types();
  }
  /// The CSV header, from the same list.
  static const char* header() {
    static const std::string text = [] {
      HeaderRow row;
      Fields::write(row, Record{});
      return row.text();
    }();
    return text.c_str();
  }
};

}  // namespace hil::rig
