#pragma once
// One row of controller.csv, and the one field list that writes it, the scope's numbers and the
// header (docs/telemetry.md).
#include <array>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "controller/law.hpp"
#include "core/theta.hpp"
#include "experiment/config.hpp"
#include "rig/field_list.hpp"

namespace hil::control {

/// One row of controller.csv.
struct ControllerRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  std::uint64_t sensor_seq;
  double sensor_age_us;
  std::array<double, 5> meas;  ///< position, velocity, load pressure, spool position, load force
  double x_d;                  ///< reference
  double error_measured_m;     ///< x_d at the measurement's instant - measured x1
  double u_ma;
  std::uint8_t phase;  ///< Phase
  std::uint8_t trusted;
  std::uint8_t flags;  ///< OR of the sensor channels' ChannelFlag bits
  Theta theta;
  std::array<double, 3> condition;
  double latency_us;
  double exec_us;
  /// The wire's counters, the changes, and this sample instant (the deadline; own time t_s is
  /// of it), before the wake-up's lateness and the law's time that stamp_ns includes.
  rig::RecordTail tail;
  /// A law of its own: its signals (Law::signals), the last columns, law_<name> each.
  std::uint8_t law_signal_count = 0;
  std::array<double, kMaxLawSignals> law_signals{};
  /// The signal table's sensors beyond the measured ones: sensor_<name>, after the law's.
  std::uint8_t other_sensor_count = 0;
  std::array<double, rig::kMaxOtherSensors> other_sensors{};
  /// The table's commands other than the valve current (u_ma): command_<name>, at the end.
  std::uint8_t other_command_count = 0;
  std::array<double, daq::kMaxCommandChannels> other_commands{};
};

/// The fields of a controller.csv row, in order, each with its column name.
struct ControllerFields {
  template <typename Row>
  static void write(Row& row, const ControllerRecord& r) {
    static constexpr const char* kCondition[] = {"cond2", "cond3", "cond4"};
    row.integer("k", r.k).fixed("t_s", r.t_s, 6).integer("stamp_ns", r.stamp_ns);
    row.integer("sensor_seq", r.sensor_seq).fixed("sensor_age_us", r.sensor_age_us, 1);
    for (int i = 0; i < 4; ++i) row.sci(rig::kSensorColumns[i], r.meas[i], 9);
    row.fixed(rig::kSensorColumns[4], r.meas[4], 6)
        .sci("x_d_m", r.x_d, 9)
        .sci("error_measured_m", r.error_measured_m, 9)
        .fixed("u_ma", r.u_ma, 6);
    row.integer("phase", static_cast<unsigned>(r.phase))
        .integer("trusted", static_cast<unsigned>(r.trusted))
        .integer("flags", static_cast<unsigned>(r.flags));
    for (int i = 0; i < kThetaCount; ++i) row.sci(kThetaNames[i], r.theta[i], 9);
    for (int i = 0; i < 3; ++i) row.sci(kCondition[i], r.condition[i], 4);
    row.fixed("latency_us", r.latency_us, 2).fixed("exec_us", r.exec_us, 2);
    r.tail.write(row);
    // Named by the law: the header's names come from law_header() (a Record{} has none).
    for (int i = 0; i < r.law_signal_count && i < kMaxLawSignals; ++i) {
      row.sci("law_signal", r.law_signals[i], 9);
    }
    for (std::size_t i = 0; i < r.other_sensor_count && i < r.other_sensors.size(); ++i) {
      row.sci("sensor", r.other_sensors[i], 9);
    }
    for (std::size_t i = 0; i < r.other_command_count && i < r.other_commands.size(); ++i) {
      row.sci("command", r.other_commands[i], 9);
    }
  }
};

using ControllerFieldList = rig::FieldList<ControllerRecord, ControllerFields>;

/// @nonrt controller.csv's header with the law's own signals (law_<name>), the signal
/// table's other sensors (sensor_<name>) and other commands (command_<name>) at the end.
inline std::string controller_header(std::span<const char* const> law_signals,
                                     const std::vector<std::string>& other_sensors = {},
                                     const std::vector<std::string>& other_commands = {}) {
  std::string h = ControllerFieldList::header();
  for (const char* name : law_signals) h += std::string(",law_") + name;
  for (const auto& name : other_sensors) h += ",sensor_" + name;
  for (const auto& name : other_commands) h += ",command_" + name;
  return h;
}

}  // namespace hil::control
