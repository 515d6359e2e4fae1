#pragma once
// The three uses of one telemetry field list (Fields::write<Row>(row, record), naming each field):
// a CSV row, the live scope's numbers and the CSV header, so that a file's header and its rows
// cannot disagree.
#include <cstdint>
#include <cstdio>
#include <string>

#include "daq/analog_io.hpp"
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
