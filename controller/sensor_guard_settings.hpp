#pragma once
// The sensor guard's settings, apart from the class so that the loader includes only them.
#include "core/expected.hpp"

namespace hil::control {

/// Settings of the guard.
struct SensorGuardSettings {
  int frozen_samples = 200;  ///< identical codes in a row on a noisy channel that mean frozen
  int max_dropped_run =
      3;  ///< dropped updates in a row on one channel before the estimator freezes

  /// @nonrt Rejects bad settings, naming the config key.
  [[nodiscard]] Expected<void> validate() const;
};

}  // namespace hil::control
