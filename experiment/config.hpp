#pragma once
// The experiment configuration: TOML files under config/, validated once at start-up. Every key
// is typed and range-checked, unknown keys are errors, and each message names the file, line
// and key. The resolved table (defaults filled in, --set overrides applied) is written into the
// run folder so that a run can be repeated exactly.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "controller/control_settings.hpp"
#include "core/expected.hpp"
#include "daq/analog_channel.hpp"
#include "daq/dds/dds_settings.hpp"
#include "experiment/live_settings.hpp"
#include "experiment/sample_clocks.hpp"
#include "multi_axis/multi_axis_settings.hpp"
#include "plant_fmu/fmu_plant_settings.hpp"
#include "plant_sim/plant_settings.hpp"

namespace hil::rig {

/// How the two loops are clocked.
enum class RunMode : std::uint8_t {
  kRealtime,  ///< each loop on its own clock, asynchronous, like two computers
  kLockstep,  ///< plant and controller alternate sample by sample, deterministic
};

/// How the controller's sample instants are set.
enum class SyncMode : std::uint8_t {
  kFree,  ///< its own clock (a rate error of wire.clock_error_ppm), phase from a heartbeat edge
  kTriggered,  ///< each sample on the plant's heartbeat edge plus wire.trigger_delay_us
};

/// Which analog I/O backend joins the processes.
enum class WireKind : std::uint8_t { kVirtual, kComedi, kDds };

/// The paper's sensors, the default signal table's (the plant's outputs, in their order):
/// the measurement the rig's laws and the identifier read, found in any table by name.
inline constexpr int kSensorCount = static_cast<int>(plant::kPlantOutputCount);
inline constexpr const auto& kSensorNames = plant::kPlantOutputNames;
/// controller.csv's columns of the paper's five sensors (kSensorNames' order); every other
/// sensor signal's column is sensor_<name> (sensor_column).
inline constexpr const char* kSensorColumns[] = {"x1_m", "x2_m_s", "x3_pa", "x4_m", "load_force_n"};
static_assert(std::size(kSensorColumns) == std::size(plant::kPlantOutputNames));
/// @nonrt The controller.csv column of sensor signal `name` (docs/telemetry.md).
[[nodiscard]] inline std::string sensor_column(const std::string& name) {
  for (std::size_t i = 0; i < std::size(kSensorColumns); ++i) {
    if (name == kSensorNames[i]) return kSensorColumns[i];
  }
  return "sensor_" + name;
}
/// The signal table's sensors beyond the paper's five that controller.csv records at most
/// (each record carries room for them): a six-axis platform's four per leg.
inline constexpr std::size_t kMaxOtherSensors = 24;

/// Rig-level settings: instance, cores, priorities, watchdog.
struct RigSettings {
  std::string instance = "default";  ///< part of the shared-memory name
  std::string shm_prefix = "ehs-hil";
  int plant_core = 1;
  int controller_core = 0;
  int priority = 80;               ///< SCHED_FIFO priority of both loops
  bool strict_rt = false;          ///< a missing RT privilege is an error, not a warning
  int watchdog_periods = 20;       ///< controller silent this long -> plant safe state
  double attach_timeout_s = 10.0;  ///< how long a side waits for its peer
  double controller_phase = 0.5;   ///< controller's sampling phase, fraction of a period
  int telemetry_decimation = 1;    ///< write every n-th cycle to the CSV
  /// Every n-th telemetry record also goes to the live scope's tap (shared memory, overwrite
  /// oldest; real time only): 10 = 100 samples a second at 1 kHz; 0: no tap.
  int scope_decimation = 10;
  /// Each loop spins this long before its deadline instead of sleeping through it, so that it
  /// samples on time rather than a wake-up latency late (0: sleep only).
  double spin_us = 150.0;
  /// The formats of each process's record, written by its non-real-time drain: "csv"
  /// (plant.csv, controller.csv: the plots and summaries read them), "mcap" (plant.mcap,
  /// controller.mcap: Foxglove, Lichtblick, PlotJuggler), "hdf5" (plant.h5, controller.h5:
  /// h5py, MATLAB). docs/recordings.md. None ([]): only the summaries (a sweep's cases, whose
  /// figures come from the record in memory).
  std::vector<std::string> recordings = {"csv"};
  std::string mcap_compression = "zstd";  ///< the MCAP chunks': "zstd" or "none"

  /// Whether the record is written in this format.
  [[nodiscard]] bool records(const std::string& format) const {
    return std::find(recordings.begin(), recordings.end(), format) != recordings.end();
  }

  /// @nonrt Rejects bad values, naming the key (rig.*); the cores must exist and be allowed
  /// to this process (its CPU affinity mask).
  [[nodiscard]] Expected<void> validate() const;
};

/// The default signal table's sensor channels (kSensorNames): 16-bit, +-10 V, 1 LSB noise,
/// with engineering spans that do not clip the paper's runs.
std::vector<daq::ChannelSettings> default_sensor_channels();
/// The default command channel: valve_current, +-12 mA over +-10 V.
std::vector<daq::ChannelSettings> default_command_channels();

/// Wire settings.
struct WireSettings {
  WireKind kind = WireKind::kVirtual;
  std::string device = "/dev/comedi0";             ///< comedi device (plant side)
  std::string controller_device = "/dev/comedi1";  ///< comedi device of the controller side
  double noise_lsb = 1.0;                          ///< every channel's default ADC noise, rms LSB
  /// The controller computer's clock rate error against the plant's, ppm (free clocks).
  double clock_error_ppm = 0.0;
  SyncMode sync = SyncMode::kFree;
  double trigger_delay_us = 100.0;  ///< triggered: from the plant's edge to our sample
  /// One-way delays of each direction (DAC settling + transport + ADC conversion), us.
  double sensor_delay_us = 0.0;
  double command_delay_us = 0.0;
  daq::DigitalLine heartbeat_out{};      ///< comedi: the DIO line this computer toggles
  daq::DigitalLine heartbeat_in{-1, 1};  ///< comedi: the DIO line the peer toggles
  daq::DdsSettings dds{};                ///< wire.kind = "dds": [wire.dds]
  std::vector<daq::ChannelSettings> sensors = default_sensor_channels();   ///< plant -> controller
  std::vector<daq::ChannelSettings> command = default_command_channels();  ///< controller -> plant

  /// @nonrt Validates every channel, naming its key (wire.sensors.<name>.*).
  [[nodiscard]] Expected<void> validate() const;
};

/// Plant settings.
struct PlantSettings {
  plant::PlantModelKind model = plant::PlantModelKind::kCylinder;
  plant::FmuPlantSettings fmu{};  ///< model = "fmu"
  /// model = "multi_axis": the body, its legs (each its cylinder and end stops), the pose it
  /// starts held at; each command channel's leg (command_channels' order).
  multi_axis::MultiAxisSettings multi_axis{};
  multi_axis::Pose start_pose = multi_axis::Pose::Zero();
  std::vector<int> command_legs;
  plant::CylinderSettings params{};
  plant::LimitSettings limits{};
  plant::LoadProfile load{};
  std::vector<plant::ParameterChange> changes;
  int substeps = 1;
  double period_s = 0.0;  ///< the plant's own sample period; resolved to the experiment's if unset
  std::optional<double> initial_position_m;  ///< held static equilibrium here; else u = 0 rest
  /// Where each sensor signal of the signal table comes from (wire.sensors order).
  std::vector<plant::SensorRoute> sensor_routes;
  /// The wire's command channel of the valve current (-1: no command drives it, an FMU plant's
  /// valve input stays 0), and those of the other commands, each to an FMU input
  /// (plant.fmu.command_inputs, same order).
  int valve_channel = 0;
  std::vector<std::size_t> command_channels;

  /// @nonrt Rejects bad values, naming the key (plant.*, load.*).
  [[nodiscard]] Expected<void> validate() const;
};

/// What a process opens of an experiment besides reading and checking every key: the plant's
/// process its FMU (plant.model = "fmu"), the controller's its law (a library, or an FMU);
/// kBoth (the tools, the tests) both. Each process so resolves its own part once and carries
/// it (the opened FMU, the checked mapping, the law's description); the plant's process never
/// loads the controller's law.
enum class Resolve : std::uint8_t { kBoth, kPlant, kController };
[[nodiscard]] constexpr bool opens_plant(Resolve r) noexcept { return r != Resolve::kController; }
[[nodiscard]] constexpr bool opens_law(Resolve r) noexcept { return r != Resolve::kPlant; }

/// Everything an experiment file says.
struct ExperimentSettings {
  std::string name;
  std::string description;
  std::string source_file;  ///< the experiment file as given
  Resolve resolved_for = Resolve::kBoth;
  double duration_s = 20.0;
  double steady_from_s = 4.0;  ///< the summary's steady-state window starts here
  double period_s = 1e-3;      ///< the controller's sample period (and the plant's by default)
  RunMode mode = RunMode::kRealtime;
  std::uint64_t seed = 1;
  RigSettings rig{};
  WireSettings wire{};
  PlantSettings plant{};
  control::ControlSettings control{};
  /// Changes at run times ([[schedule]]), sorted; each carries the live settings from then on.
  std::vector<ScheduledChange> schedule;
  std::string resolved_toml;  ///< the fully resolved configuration, as TOML text
  std::string base_toml;      ///< the same without the schedule (what live changes go on)

  /// @nonrt Checks the experiment's own keys and how the sections fit together.
  [[nodiscard]] Expected<void> validate() const;

  /// Plant samples per controller period (the plant may sample faster; an integer >= 1).
  [[nodiscard]] std::uint64_t plant_samples_per_period() const noexcept {
    return static_cast<std::uint64_t>(std::llround(period_s / plant.period_s));
  }
};

/// @nonrt Loads an experiment file (and the plant file it names), applies --set overrides
/// ("section.key=value", value in TOML syntax), validates everything.
Expected<ExperimentSettings> load_experiment(const std::string& path,
                                             const std::vector<std::string>& overrides,
                                             Resolve resolve = Resolve::kBoth);

/// @nonrt The CPUs this process may run on (its affinity mask), as "0-1" or "0,2,3".
std::string available_cores_text();

/// Config spelling of a mode.
const char* mode_name(RunMode m) noexcept;

}  // namespace hil::rig
