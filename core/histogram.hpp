#pragma once
// One histogram for every latency figure of a run (the loops' wake-up, the network's), so that
// the percentiles in summary.json share one convention.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace hil {

/// Counts of values in unit-wide bins [i, i + 1), i = 0 .. Bins - 1: the first also holds a
/// negative value, the last every larger one. A percentile is a bin's upper edge: the smallest
/// edge with at least the fraction p of the values at or below it, never below the true
/// percentile (a real-time figure errs on the late side). The maximum is kept exactly. @rt for
/// add(); Bins counters live inside the object (allocate a large one with its owner).
template <std::size_t Bins>
class Histogram {
 public:
  static constexpr std::size_t kBins = Bins;
  /// @rt
  void add(double v) noexcept {
    const double c = v < 0.0 ? 0.0 : v;  // NaN goes to the first bin too
    const auto b = c < static_cast<double>(Bins) ? static_cast<std::size_t>(c) : Bins - 1;
    ++bins_[b];
    ++count_;
    if (c > max_) max_ = c;
  }
  /// p in [0, 1]; 0 without values.
  [[nodiscard]] double percentile(double p) const noexcept {
    if (count_ == 0) return 0.0;
    const auto want = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < Bins; ++b) {
      seen += bins_[b];
      if (seen >= want && seen > 0) return static_cast<double>(b + 1);
    }
    return static_cast<double>(Bins);
  }
  [[nodiscard]] double max() const noexcept { return max_; }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] const std::array<std::uint64_t, Bins>& bins() const noexcept { return bins_; }

 private:
  std::array<std::uint64_t, Bins> bins_{};
  std::uint64_t count_ = 0;
  double max_ = 0.0;
};

}  // namespace hil
