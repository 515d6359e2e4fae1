#pragma once
// What the plant process's loop drives: the built-in cylinder (PlantSimulator) or a plant in an
// FMU (FmuPlant). One period at a time with the valve current held; the loop reads the four
// sensor signals, the load force and the true theta for the wire and plant.csv.
#include <Eigen/Core>

#include <cstddef>
#include <span>

#include "core/theta.hpp"
#include "plant_sim/load_profile.hpp"

namespace hil::plant {

/// A message of the plant for the rig's event ring (an FMU's log), fixed-size.
struct PlantMessage {
  bool error = false;  ///< else a warning or information
  char text[96] = {};
};

class Plant {
 public:
  using Signals = Eigen::Vector4d;  ///< position m, velocity m/s, load pressure Pa, spool m
  virtual ~Plant() = default;

  /// @rt Integrates one period with the valve current held.
  virtual void advance(double valve_current_ma) noexcept = 0;
  /// @rt The table's other command signals for the next advance() (an FMU plant's inputs,
  /// FmuPlantSettings::command_inputs' order); the cylinder has none.
  virtual void set_commands(std::span<const double> values) noexcept { (void)values; }
  /// @rt Simulated time, s.
  [[nodiscard]] virtual double time_s() const noexcept = 0;
  /// @rt The four sensor signals now.
  [[nodiscard]] virtual const Signals& state() const noexcept = 0;
  /// @rt The load force now, N.
  [[nodiscard]] virtual double load_force_n() const noexcept = 0;
  /// @rt The true theta (NaN where the plant has none).
  [[nodiscard]] virtual const Theta& theta_true() const noexcept = 0;
  /// @rt A live change of the load profile, from the next period on.
  virtual void set_load(const LoadProfile& load) noexcept = 0;
  /// @rt Scheduled parameter changes applied so far.
  [[nodiscard]] virtual std::size_t changes_applied() const noexcept = 0;
  /// @rt The plant cannot go on (diverged, or its FMU failed): the run ends in the safe state.
  [[nodiscard]] virtual bool failed() const noexcept = 0;
  /// @rt Why it failed, for the event and the summary.
  [[nodiscard]] virtual const char* failure() const noexcept = 0;
  /// @rt Further recorded values (an FMU plant's plant.fmu.record), for plant.csv.
  [[nodiscard]] virtual std::span<const double> recorded() const noexcept { return {}; }
  /// @rt The oldest message not yet taken; false if none.
  virtual bool take_message(PlantMessage& out) noexcept {
    (void)out;
    return false;
  }
};

}  // namespace hil::plant
