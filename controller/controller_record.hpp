#pragma once
// One row of controller.csv, and the one field list that writes it, the scope's numbers and the
// header (docs/telemetry.md).
#include <array>
#include <cstdint>
#include <cstdio>

#include "core/theta.hpp"
#include "rig/scope_tap.hpp"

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
  // The wire's counters so far (telemetry, for the scope): held reads, frames overwritten
  // unread, backend errors.
  std::uint64_t wire_stale_reads = 0, wire_lost_frames = 0, wire_errors = 0;
  std::uint64_t changes = 0;  ///< scheduled and live changes applied so far
  /// CLOCK_MONOTONIC of this sample instant (the deadline; own time t_s is of it), before the
  /// wake-up's lateness and the law's time that stamp_ns includes (lock-step: the same).
  std::int64_t instant_ns = 0;
};

/// @nonrt One row of the CSV (on the recorder's writer thread).
void format_controller_record(std::FILE* f, const ControllerRecord& r);
/// @nonrt The same fields as numbers, for the live scope's tap.
void controller_scope_values(rig::ScopeFrame& f, const ControllerRecord& r);
/// CSV header of controller.csv, from the same field list.
const char* controller_csv_header();

}  // namespace hil::control
