#pragma once
// The controller process's loop: each period read the sensors from the wire, run the control
// law, write the valve current; plant liveness (0 mA and wait when the plant is gone, re-attach
// when it returns); telemetry out through the recorder ring.
#include <cstdint>

#include "controller/control_law.hpp"
#include "rig/process.hpp"

namespace hil::control {

/// One row of controller.csv.
struct ControllerRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  std::uint64_t sensor_seq;
  double sensor_age_us;
  double meas[5];        ///< position, velocity, load pressure, spool position, load force
  double x_d;            ///< reference
  double error_m;        ///< x_d - measured x1
  double u_ma;
  std::uint8_t phase;    ///< Phase
  std::uint8_t trusted;
  std::uint8_t flags;    ///< OR of the sensor channels' ChannelFlag bits
  Theta theta;
  double condition[3];
  double latency_us;
  double exec_us;
};

/// CSV header of controller.csv (documented in docs/telemetry.md).
const char* controller_csv_header();

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_controller(rig::ProcessContext& ctx);

}  // namespace hil::control
