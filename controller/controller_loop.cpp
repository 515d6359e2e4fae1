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
  row.integer(r.k).fixed(r.t_s, 6).integer(r.stamp_ns).integer(r.sensor_seq);
  row.fixed(r.sensor_age_us, 1);
  for (int i = 0; i < 4; ++i) row.sci(r.meas[i], 9);
  row.fixed(r.meas[4], 6).sci(r.x_d, 9).sci(r.error_measured_m, 9).fixed(r.u_ma, 6);
  row.integer(static_cast<unsigned>(r.phase)).integer(static_cast<unsigned>(r.trusted));
  row.integer(static_cast<unsigned>(r.flags));
  for (double v : r.theta) row.sci(v, 9);
  for (double v : r.condition) row.sci(v, 4);
  row.fixed(r.latency_us, 2).fixed(r.exec_us, 2);
  row.integer(r.wire_stale_reads).integer(r.wire_lost_frames).integer(r.wire_errors);
  row.integer(r.changes).integer(r.instant_ns);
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
  return "k,t_s,stamp_ns,sensor_seq,sensor_age_us,x1_m,x2_m_s,x3_pa,x4_m,load_force_n,x_d_m,"
         "error_measured_m,u_ma,phase,trusted,flags,theta21,theta22,theta23,theta24,theta31,theta32,"
         "theta33,theta41,theta42,cond2,cond3,cond4,latency_us,exec_us,wire_stale_reads,"
         "wire_lost_frames,wire_errors,changes,instant_ns";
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
