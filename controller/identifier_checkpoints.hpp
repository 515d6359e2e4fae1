#pragma once
// Checkpoints of the identifier, for detectors that need a run of samples to see a fault. The
// sensor guard declares a channel frozen only after many repeated codes (a dropped run after a
// few held values); by then the estimator has learned from that run, and a few hundred samples
// of a dead velocity sensor take theta31..33 to -99 %. The identifier is copied every few
// samples into a ring that reaches further back than the longest detection delay; a declared
// fault restores the newest copy taken before its suspect run began.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "controller/theta_identifier.hpp"

namespace hil::control {

class IdentifierCheckpoints {
 public:
  static constexpr std::size_t kCopies = 8;

  /// @nonrt reach_samples: the longest run a detector needs before it declares a fault.
  /// The copies are reach / (kCopies - 2) samples apart: the ring spans the reach and two
  /// intervals more.
  IdentifierCheckpoints(const ThetaIdentifier& start, long reach_samples)
      : every_(std::max(
            1L, (reach_samples + static_cast<long>(kCopies) - 3) / static_cast<long>(kCopies - 2))),
        start_(start),
        copies_(kCopies, start),
        learned_until_s_(kCopies, kNone) {}

  /// @rt After the identifier was given the sample of instant t_s.
  void after_update(const ThetaIdentifier& id, double t_s) noexcept {
    if (++since_ < every_) return;
    since_ = 0;
    // Into an empty slot, else over the oldest copy.
    std::size_t slot = 0;
    for (std::size_t i = 0; i < kCopies; ++i) {
      if (std::isnan(learned_until_s_[i])) {
        slot = i;
        break;
      }
      if (learned_until_s_[i] < learned_until_s_[slot]) slot = i;
    }
    copies_[slot] = id;
    learned_until_s_[slot] = t_s;
  }

  /// @rt Restores into id the newest copy that learned nothing from the instant suspect_from_s
  /// on (the start if none is that old: the ring spans the detectors' reach, so only a fault
  /// near start-up finds none), keeping the valve currents id has been told since. Copies
  /// that learned from the suspect run are dropped.
  void rewind(ThetaIdentifier& id, double suspect_from_s) noexcept {
    const ThetaIdentifier* best = &start_;
    double best_s = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < kCopies; ++i) {
      const double s = learned_until_s_[i];
      if (s < suspect_from_s && s > best_s) {
        best = &copies_[i];
        best_s = s;
      }
      if (!(s < suspect_from_s)) learned_until_s_[i] = kNone;
    }
    id.restore(*best);
    since_ = 0;
  }

 private:
  // A slot holding no copy: no instant is below it.
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
  long every_;
  long since_ = 0;
  ThetaIdentifier start_;
  std::vector<ThetaIdentifier> copies_;
  std::vector<double> learned_until_s_;
};

}  // namespace hil::control
