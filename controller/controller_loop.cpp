#include "controller/controller_loop.hpp"

#include <atomic>
#include <cmath>
#include <optional>
#include <thread>

#include "rig/csv_row.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"
#include "rig/scope_tap.hpp"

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

int run_controller(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto law = ControlLaw::create(cfg.control);
  if (!law) return rig::fail_startup(ctx, law.error());
  const rig::TelemetrySpec<ControllerRecord> telemetry{
      "controller.csv", controller_csv_header(), format_controller_record, controller_scope_values};
  const int rc = rig::run_side<ControllerRecord>(
      ctx, shm::Side::kController, cfg.rig.controller_core, telemetry,
      [&](rig::SideIo& io, rig::Recorder<ControllerRecord>& rec) -> std::unique_ptr<rig::SideLoop> {
        return std::make_unique<ControllerLoop>(cfg, *law, io, rec);
      });
  ctx.log->info("controller done");
  return rc;
}

const rig::ProcessRole kRole{
    "controller", "controller",
    "Controller under test: reads the sensors from the wire each period, runs "
    "identification / PID / backstepping / the adaptive loop, writes the valve current.",
    run_controller};

}  // namespace hil::control
