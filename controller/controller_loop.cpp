#include "controller/controller_loop.hpp"

#include <atomic>
#include <cinttypes>
#include <cmath>
#include <optional>
#include <thread>

#include "rig/process_skeleton.hpp"
#include "rig/recorder.hpp"

namespace hil::control {
void format_controller_record(std::FILE* f, const ControllerRecord& r) {
  std::fprintf(f,
               "%" PRIu64 ",%.6f,%" PRId64 ",%" PRIu64
               ",%.1f,%.9e,%.9e,%.9e,%.9e,%.6f,%.9e,%.9e,%.6f,%u,%u,%u",
               r.k, r.t_s, r.stamp_ns, r.sensor_seq, r.sensor_age_us, r.meas[0], r.meas[1],
               r.meas[2], r.meas[3], r.meas[4], r.x_d, r.error_m, r.u_ma,
               static_cast<unsigned>(r.phase), static_cast<unsigned>(r.trusted),
               static_cast<unsigned>(r.flags));
  for (double v : r.theta) std::fprintf(f, ",%.9e", v);
  std::fprintf(f, ",%.4e,%.4e,%.4e,%.2f,%.2f\n", r.condition[0], r.condition[1], r.condition[2],
               r.latency_us, r.exec_us);
}

const char* controller_csv_header() {
  return "k,t_s,stamp_ns,sensor_seq,sensor_age_us,x1_m,x2_m_s,x3_pa,x4_m,load_force_n,x_d_m,"
         "error_m,u_ma,phase,trusted,flags,theta21,theta22,theta23,theta24,theta31,theta32,"
         "theta33,theta41,theta42,cond2,cond3,cond4,latency_us,exec_us";
}

int run_controller(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto law = ControlLaw::create(cfg.control);
  if (!law) return rig::fail_startup(ctx, law.error());
  const rig::TelemetrySpec<ControllerRecord> telemetry{"controller.csv", controller_csv_header(),
                                                       format_controller_record};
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
