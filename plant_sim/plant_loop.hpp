#pragma once
// The plant-simulator process's loop: each period read the valve current from the wire,
// integrate one period, write the sensor signals; watchdog on the controller; telemetry out
// through the recorder ring. Real-time mode keeps its own clock; lock-step alternates with the
// controller over the wire's doorbells.
#include <cstdint>

#include "plant_sim/plant_simulator.hpp"
#include "rig/process.hpp"
#include "rig/recorder.hpp"

namespace hil::plant {

/// One row of plant.csv.
struct PlantRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  double x[4];               ///< true state
  double load_force_n;
  double u_command_ma;       ///< what the wire delivered
  double u_applied_ma;       ///< what the plant used (0 in the safe state)
  std::uint64_t command_seq;
  double command_age_us;
  double latency_us;
  double exec_us;
  std::uint8_t safe;
  Theta theta_true;
};

/// CSV header of plant.csv (documented in docs/telemetry.md).
const char* plant_csv_header();

/// @nonrt Runs the whole process after set-up; returns the exit code.
int run_plant(rig::ProcessContext& ctx);

}  // namespace hil::plant
