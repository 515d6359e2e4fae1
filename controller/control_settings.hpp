#pragma once
// The control law's settings: the mode, the loop's timing as the controller knows it, and the
// settings of every algorithm. Apart from the classes so that the loader includes only them.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "controller/axis_identifiers.hpp"
#include "controller/identifier_settings.hpp"
#include "controller/law.hpp"
#include "controller/law_registry.hpp"
#include "controller/law_wiring.hpp"
#include "controller/reference.hpp"
#include "controller/sensor_guard_settings.hpp"
#include "core/checks.hpp"
#include "core/expected.hpp"

namespace hil::control {

/// Whether the identifier runs in this configuration: identification and the adaptive loop,
/// and backstepping when asked to (identify_in_backstepping).
struct ControlSettings;
[[nodiscard]] bool identifies(const ControlSettings& s) noexcept;

/// Config spelling of a mode: identify, pid, backstepping, adaptive (external: "law").
const char* control_mode_name(ControlMode m) noexcept;

/// The loop's timing as the controller knows it (the configured sync and phase): a measurement
/// is sample_age_s old at the controller's sample instant, and the command acts on the plant
/// from apply_after_s after the measurement's instant (its next sample; 0 models a plant that
/// applies it at once). With compensate, the law predicts the state to that instant with the
/// identified model and aims the reference there; the identifier pairs each measurement with
/// the command that acted before it.
struct LoopTiming {
  double sample_age_s = 0.0;     ///< at the controller's first sample instant
  double beat_age_s = 0.0;       ///< the same from the plant's heartbeat edge (one a period)
  double apply_after_s = 0.0;    ///< the plant's sample period (0: the command acts at once)
  double clock_error = 0.0;      ///< the controller's clock rate error (ppm * 1e-6): the age drifts
  double sensor_delay_s = 0.0;   ///< a plant sample reaches our ADC this long after its instant
  double command_delay_s = 0.0;  ///< our command reaches the plant's ADC this long after we write
  bool compensate = true;

  /// @nonrt Rejects bad values, naming the key.
  [[nodiscard]] Expected<void> validate() const {
    return Checks("controller.timing")
        .range("sample_age_s", sample_age_s, 0.0, 1.0)
        .range("beat_age_s", beat_age_s, 0.0, 1.0)
        .range("apply_after_s", apply_after_s, 0.0, 1.0)
        .range("clock_error", clock_error, -1e-2, 1e-2)
        .range("sensor_delay_s", sensor_delay_s, 0.0, 0.1)
        .range("command_delay_s", command_delay_s, 0.0, 0.1)
        .result();
  }
};

/// Everything the law needs; validated once.
struct ControlSettings {
  ControlMode mode = ControlMode::kAdaptive;
  double dt_s = 1e-3;
  double u_limit_ma = 10.0;  ///< valve current saturation
  /// Each law's key values, by slot: the rig's own laws' (their keys' initial values unless
  /// the file sets them) and, in slot kExternal, the law of its own's.
  LawValueTable law_values = initial_law_values();
  IdentifierSettings identification{};
  bool identify_in_backstepping = false;  ///< also run RLS (without using it) in kBackstepping
  Signal reference{};                     ///< x_d(t), m
  Signal excitation{};                    ///< u(t) in kIdentify, mA
  Signal probe{};                         ///< added to PID's u during the adaptive safe start, mA
  double load_rate_lambda_rad_per_s = 60.0;  ///< filter of the load-force derivative
  SensorGuardSettings guard{};               ///< when a sensor sample is unfit
  LoopTiming timing{};                       ///< the loop's timing, for compensation
  /// A switch between laws (the adaptive hand-over, a live change of gains) blends the new
  /// law's output from the command in force with this time constant (0: at once).
  double switch_blend_s = 0.05;
  /// A law's step() longer than this is counted (the summary's law_over_budget).
  double law_budget_us = 200.0;
  /// kExternal: the law's name, the library it came from (as resolved) and its description
  /// (kept loaded for the process's life).
  std::string law_name;
  std::string law_library;
  const LawDescription* law = nullptr;
  /// kExternal in a process that does not run the law (the plant's): its library was not
  /// loaded, its keys not checked here (law is then nullptr, or the FMU law's description).
  bool law_unresolved = false;
  /// kExternal made by the rig, not a library (controller.law = "fmu"): makes the law in
  /// place of law->create; throws with the reason when it cannot.
  std::function<Law*(const LawContext&)> law_factory;
  /// kExternal: its string keys' values, per key ("" for a number key), paths resolved.
  std::vector<std::string> law_texts;
  /// Each law slot's signals on the wire, resolved by the loader against the signal table
  /// (unresolved: a law the table cannot serve, which a live switch is refused; or settings
  /// made without a table, whose laws read the paper's five from Measurement).
  std::array<LawWiring, kLawSlots> wiring{};
  /// identification.per_axis: each actuator's signals, resolved by the loader against the
  /// signal table.
  std::vector<AxisWiring> axes;

  /// @nonrt Rejects bad settings, naming the config key.
  [[nodiscard]] Expected<void> validate() const;
};

}  // namespace hil::control
