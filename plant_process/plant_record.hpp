#pragma once
// One row of plant.csv, and the one field list that writes it, the scope's numbers and the
// header (docs/telemetry.md).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/theta.hpp"
#include "plant_fmu/fmu_plant_settings.hpp"
#include "rig/field_list.hpp"

namespace hil::plant {

/// One row of plant.csv.
struct PlantRecord {
  std::uint64_t k;
  double t_s;
  std::int64_t stamp_ns;
  std::array<double, 4> x;  ///< true state
  double load_force_n;
  double u_command_ma;  ///< what the wire delivered
  double u_applied_ma;  ///< what the plant used (0 in the safe state)
  std::uint64_t command_seq;
  double command_age_us;
  double latency_us;
  double exec_us;
  std::uint8_t safe;
  double loop_latency_us;  ///< this sample instant - the plant sample the command came from
  Theta theta_true;
  /// The wire's counters, the changes, and the sample instant t_k (its deadline), of which x
  /// is the state; the write (stamp_ns) comes later by the wake-up's lateness.
  rig::RecordTail tail;
  /// An FMU plant's recorded variables (plant.fmu.record), the last columns, fmu_<name> each.
  std::uint8_t fmu_count = 0;
  std::array<double, kMaxFmuRecorded> fmu{};
};

/// The loop proper; everything it touches was set up before.

/// The fields of a plant.csv row, in order, each with its column name.
struct PlantFields {
  template <typename Row>
  static void write(Row& row, const PlantRecord& r) {
    static constexpr const char* kState[] = {"x1_m", "x2_m_s", "x3_pa", "x4_m"};
    row.integer("k", r.k).fixed("t_s", r.t_s, 6).integer("stamp_ns", r.stamp_ns);
    for (int i = 0; i < 4; ++i) row.sci(kState[i], r.x[i], 9);
    row.fixed("load_force_n", r.load_force_n, 6)
        .fixed("u_command_ma", r.u_command_ma, 6)
        .fixed("u_applied_ma", r.u_applied_ma, 6);
    row.integer("command_seq", r.command_seq)
        .fixed("command_age_us", r.command_age_us, 1)
        .fixed("latency_us", r.latency_us, 2);
    row.fixed("exec_us", r.exec_us, 2)
        .integer("safe", static_cast<unsigned>(r.safe))
        .fixed("loop_latency_us", r.loop_latency_us, 1);
    for (int i = 0; i < kThetaCount; ++i) row.sci(kThetaNames[i], r.theta_true[i], 9);
    r.tail.write(row);
    // Named by the configuration: the header's names come from plant_header().
    for (std::size_t i = 0; i < r.fmu_count && i < kMaxFmuRecorded; ++i) {
      row.sci("fmu_value", r.fmu[i], 9);
    }
  }
};

using PlantFieldList = rig::FieldList<PlantRecord, PlantFields>;

/// @nonrt plant.csv's header with the recorded values at the end: an FMU plant's variables
/// (fmu_<name>), a multi-axis plant's outputs (prefix "": position_a1, pose_z, ...).
inline std::string plant_header(const std::vector<std::string>& recorded,
                                const std::string& prefix = "fmu_") {
  std::string h = PlantFieldList::header();
  for (const auto& name : recorded) h += "," + prefix + name;
  return h;
}

}  // namespace hil::plant
