#pragma once
// A run's record kept in memory, as doubles in rows: what a sweep's worker hands the sweep
// instead of a file (scripts/sweep_run.py computes the case's figures from it). Fed by the
// recorder's non-real-time drain like the file formats; integers become doubles (exact below
// 2^53: sample counts, nanosecond stamps of a lock-step run).
#include <cstdint>
#include <string>
#include <vector>

#include "recording/record_layout.hpp"

namespace hil::recording {

class MemoryRecord final : public RecordSink {
 public:
  explicit MemoryRecord(RecordLayout layout) : layout_(std::move(layout)) {}
  void record(const std::uint64_t* words) override;
  void event(double, int, double, const char*) override {}
  void flush() override {}
  Expected<void> close(const std::vector<Attachment>&) override { return {}; }
  [[nodiscard]] const std::string& path() const override { return path_; }

  /// @nonrt Room for `rows` records (a lock-step run knows how many it will have).
  void reserve(std::size_t rows) { values_.reserve(rows * layout_.columns.size()); }
  [[nodiscard]] const RecordLayout& layout() const noexcept { return layout_; }
  /// Row after row, layout().columns.size() values each.
  [[nodiscard]] const std::vector<double>& values() const noexcept { return values_; }
  [[nodiscard]] std::size_t rows() const noexcept {
    return layout_.columns.empty() ? 0 : values_.size() / layout_.columns.size();
  }

 private:
  RecordLayout layout_;
  std::vector<double> values_;
  std::string path_;  // none: in memory
};

}  // namespace hil::recording
