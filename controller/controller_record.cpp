#include "controller/controller_record.hpp"

#include <string>

#include "rig/csv_row.hpp"

namespace hil::control {
namespace {
// The fields of a controller.csv row, for a CSV row or the scope's numbers.
template <typename Row>
void controller_fields(Row& row, const ControllerRecord& r) {
  static constexpr const char* kMeasured[] = {"x1_m", "x2_m_s", "x3_pa", "x4_m"};
  static constexpr const char* kCondition[] = {"cond2", "cond3", "cond4"};
  row.integer("k", r.k).fixed("t_s", r.t_s, 6).integer("stamp_ns", r.stamp_ns);
  row.integer("sensor_seq", r.sensor_seq).fixed("sensor_age_us", r.sensor_age_us, 1);
  for (int i = 0; i < 4; ++i) row.sci(kMeasured[i], r.meas[i], 9);
  row.fixed("load_force_n", r.meas[4], 6)
      .sci("x_d_m", r.x_d, 9)
      .sci("error_measured_m", r.error_measured_m, 9)
      .fixed("u_ma", r.u_ma, 6);
  row.integer("phase", static_cast<unsigned>(r.phase))
      .integer("trusted", static_cast<unsigned>(r.trusted))
      .integer("flags", static_cast<unsigned>(r.flags));
  for (int i = 0; i < kThetaCount; ++i) row.sci(kThetaNames[i], r.theta[i], 9);
  for (int i = 0; i < 3; ++i) row.sci(kCondition[i], r.condition[i], 4);
  row.fixed("latency_us", r.latency_us, 2).fixed("exec_us", r.exec_us, 2);
  row.integer("wire_stale_reads", r.wire_stale_reads)
      .integer("wire_lost_frames", r.wire_lost_frames)
      .integer("wire_errors", r.wire_errors);
  row.integer("changes", r.changes).integer("instant_ns", r.instant_ns);
}
}  // namespace

void format_controller_record(std::FILE* f, const ControllerRecord& r) {
  rig::CsvRow row;
  controller_fields(row, r);
  row.write(f);
}

void controller_scope_values(rig::ScopeFrame& f, const ControllerRecord& r) {
  rig::ValueRow row(f);
  controller_fields(row, r);
}

const char* controller_csv_header() {
  static const std::string header = [] {
    rig::HeaderRow row;
    controller_fields(row, ControllerRecord{});
    return row.text();
  }();
  return header.c_str();
}

}  // namespace hil::control
