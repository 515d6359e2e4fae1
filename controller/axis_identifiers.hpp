#pragma once
// Identification per axis (controller.identification.per_axis): on a rig of several cylinders
// (a multi-axis plant, docs/multi_axis.md) the rig's identifier (ThetaIdentifier, Eq. 10-13)
// once per actuator, each on its own leg's four signals (position_<leg>, velocity_<leg>,
// load_pressure_<leg>, spool_<leg>) and the current its own valve's command held
// (valve_current_<leg>), found in the signal table by name. Rows 3 and 4 (the chamber and the
// valve) are each leg's alone, so a parameter that differs from leg to leg shows in its row;
// row 2 sees the leg as a single cylinder carrying what the body puts on it (no load force:
// the body's weight and inertia are in its lumped parameters).
#include <array>
#include <span>
#include <string>
#include <vector>

#include "controller/theta_identifier.hpp"

namespace hil::control {

/// One axis's signals: indices into the sensor frame (position, velocity, load pressure,
/// spool) and into the commands (its valve).
struct AxisWiring {
  std::string name;  ///< the leg's name (position_<name> ...)
  std::array<std::size_t, 4> sensors{};
  std::size_t command = 0;
  /// Its four channels' noise and quantisation, rms (IdentifierSettings::sensor_noise_rms).
  std::array<double, 4> noise_rms{};
};

class AxisIdentifiers {
 public:
  /// @nonrt One identifier per axis, each with the rig's identification settings.
  AxisIdentifiers(const IdentifierSettings& s, std::vector<AxisWiring> axes);

  /// @rt The sample at t_s for each axis to learn at the next flush(): its signals from the
  /// sensor frame, the current its valve held over the period before (the command before the
  /// last when commands act from the plant's next sample). valid: the sensor guard found the
  /// sample fit. Kept, so that the learning comes after the command is out.
  void learn_later(std::span<const double> sensors, bool valid, double t_s, bool act_next) noexcept;
  /// @rt The commands written (all 0 in the safe state), acting until acts_until_s, for each
  /// axis's currents; told at the next flush(), after the sample's learning.
  void note_later(std::span<const double> commands, double acts_until_s) noexcept;
  /// @rt What learn_later() and note_later() kept, in that order.
  void flush() noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return axes_.size(); }
  [[nodiscard]] const AxisWiring& axis(std::size_t i) const noexcept { return axes_[i]; }
  [[nodiscard]] const ThetaIdentifier& identifier(std::size_t i) const noexcept { return ids_[i]; }

 private:
  void learn() noexcept;
  void note() noexcept;

  std::vector<AxisWiring> axes_;
  std::vector<ThetaIdentifier> ids_;
  std::vector<std::array<double, 2>> u_;  // per axis: the last command, the one before
  struct Pending {
    bool learn = false, note = false, valid = false, act_next = false;
    double t_s = 0.0, acts_until_s = 0.0;
    std::array<double, 32> sensors{};  // the wire's sensor channels at most
    std::size_t sensor_count = 0;
    std::array<double, 8> commands{};  // its command channels
  } pending_;
};

}  // namespace hil::control
