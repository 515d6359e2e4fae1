#include "plant_sim/plant_loop.hpp"

#include <cinttypes>
#include <cmath>

#include "plant_sim/command_watchdog.hpp"
#include "rig/process_skeleton.hpp"

namespace hil::plant {
void format_plant_record(std::FILE* f, const PlantRecord& r) {
  std::fprintf(f,
               "%" PRIu64 ",%.6f,%" PRId64 ",%.9e,%.9e,%.9e,%.9e,%.6f,%.6f,%.6f,%" PRIu64
               ",%.1f,%.2f,%.2f,%u,%.1f",
               r.k, r.t_s, r.stamp_ns, r.x[0], r.x[1], r.x[2], r.x[3], r.load_force_n,
               r.u_command_ma, r.u_applied_ma, r.command_seq, r.command_age_us, r.latency_us,
               r.exec_us, static_cast<unsigned>(r.safe), r.loop_latency_us);
  for (double v : r.theta_true) std::fprintf(f, ",%.9e", v);
  std::fputc('\n', f);
}

const char* plant_csv_header() {
  return "k,t_s,stamp_ns,x1_m,x2_m_s,x3_pa,x4_m,load_force_n,u_command_ma,u_applied_ma,"
         "command_seq,command_age_us,latency_us,exec_us,safe,loop_latency_us,theta21,theta22,"
         "theta23,theta24,"
         "theta31,theta32,theta33,theta41,theta42";
}

int run_plant(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto sim = PlantSimulator::create(cfg.plant.params, cfg.plant.limits, cfg.plant.load,
                                    cfg.plant.changes, cfg.plant.period_s, cfg.plant.substeps);
  if (!sim) return rig::fail_startup(ctx, sim.error());
  if (cfg.plant.initial_position_m) {
    sim->set_state(sim->model().held_equilibrium(*cfg.plant.initial_position_m,
                                                 cfg.plant.load.force_n(0.0), nullptr));
  }
  const rig::TelemetrySpec<PlantRecord> telemetry{"plant.csv", plant_csv_header(),
                                                  format_plant_record};
  return rig::run_side<PlantRecord>(
      ctx, shm::Side::kPlant, cfg.rig.plant_core, telemetry,
      [&](rig::SideIo& io, rig::Recorder<PlantRecord>& rec) -> std::unique_ptr<rig::SideLoop> {
        return std::make_unique<PlantLoop>(ctx, *sim, io, rec);
      });
}

const rig::ProcessRole kRole{
    "plant_sim", "plant",
    "Real-time plant simulator: integrates the cylinder model (paper Eq. 1-7, Table 1) each "
    "period, reads the valve current from the wire and writes the sensor signals.",
    run_plant};

}  // namespace hil::plant
