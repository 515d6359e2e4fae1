#pragma once
// What may change while a rig runs (the console, and the [[schedule]] that repeats a run with
// its live changes): the reference, the laws' live keys (the rig's own laws' and the law of its
// own's, as their key tables declare them), the law in use, the load force, and each
// input channel's ADC noise and faults. A change is a "key=value" text in --set syntax; it is
// validated exactly like the configuration (the whole file is resolved again with it on top),
// and what the loops take is a plain LiveSettings value, copied at a sample boundary.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "controller/control_settings.hpp"
#include "controller/law.hpp"
#include "controller/law_registry.hpp"
#include "controller/reference.hpp"
#include "core/expected.hpp"
#include "daq/analog_channel.hpp"
#include "plant_sim/load_profile.hpp"

namespace hil::rig {

struct ExperimentSettings;

/// The live part of an experiment's settings; plain data, copied by the loops.
struct LiveSettings {
  control::Signal reference{};
  control::LawValueTable law_values{};  ///< every law's keys, by slot (ControlSettings)
  control::ControlMode law_mode = control::ControlMode::kAdaptive;  ///< controller.law
  plant::LoadProfile load{};
  /// Per input channel of each side's ADC (wire order): noise and faults.
  struct Adc {
    std::array<double, daq::kMaxChannels> noise_lsb{};
    std::array<daq::ChannelFaults, daq::kMaxChannels> faults{};
  };
  Adc sensors{};  ///< the controller's ADC (plant -> controller)
  Adc command{};  ///< the plant's ADC (controller -> plant)
};

/// @nonrt The live part of a resolved configuration.
LiveSettings live_settings_of(const ExperimentSettings& cfg);

/// A change scheduled at a run time ([[schedule]] in the experiment file): from the first
/// sample at or after time_s, each process runs with `live`.
struct ScheduledChange {
  double time_s = 0.0;
  std::string set;    ///< "key=value", as written
  LiveSettings live;  ///< every change up to and including this one applied
};

/// @nonrt The keys a change may name, for messages and the console page: the rig's, and the
/// live keys of the rig's own laws and of `law` (the law of its own the run holds, or nullptr)
/// as controller.<law>.<key> (keys k1..kN also as one array, controller.<law>.k).
std::vector<std::string> live_key_patterns(const control::LawDescription* law = nullptr);
/// @nonrt Whether a change may name key (dotted, as in --set).
bool is_live_key(const std::string& key, const control::LawDescription* law = nullptr);

/// The configuration as a running process holds it, for validating changes. @nonrt throughout.
class LiveConfig {
 public:
  /// From a loaded experiment (its resolved configuration, schedule included).
  static Expected<LiveConfig> from(const ExperimentSettings& cfg);
  LiveConfig(LiveConfig&&) noexcept;
  LiveConfig& operator=(LiveConfig&&) noexcept;
  ~LiveConfig();

  /// Resolves the configuration with every change so far and `set` on top, and validates it;
  /// the error names the key. Nothing is kept: commit() does that.
  [[nodiscard]] Expected<LiveSettings> check(const std::string& set) const;
  /// Keeps `set` as applied (after check() accepted it).
  void commit(const std::string& set);
  /// Takes back the last change committed and returns the settings without it (the ones
  /// before it); an error if there is none.
  [[nodiscard]] Expected<LiveSettings> revert_last();
  /// The signal table's sensors, in wire order (LiveSettings::Adc's).
  [[nodiscard]] const std::vector<std::string>& sensors() const noexcept;
  /// The law of its own the run holds (nullptr: none).
  [[nodiscard]] const control::LawDescription* law() const noexcept;
  /// The changes committed so far, in order.
  [[nodiscard]] const std::vector<std::string>& changes() const noexcept { return changes_; }

 private:
  struct Base;
  explicit LiveConfig(std::unique_ptr<Base> base);
  std::unique_ptr<Base> base_;
  std::vector<std::string> changes_;
};

}  // namespace hil::rig
