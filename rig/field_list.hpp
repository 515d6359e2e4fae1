#pragma once
// The three uses of one telemetry field list (Fields::write<Row>(row, record), naming each field):
// a CSV row, the live scope's numbers and the CSV header, so that a file's header and its rows
// cannot disagree.
#include <cstdio>
#include <string>

#include "rig/csv_row.hpp"
#include "rig/scope_tap.hpp"

namespace hil::rig {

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
