#include "plant_sim/plant_loop.hpp"

#include <cmath>

#include "plant_sim/command_watchdog.hpp"
#include "rig/csv_row.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/scope_tap.hpp"

namespace hil::plant {
namespace {
// The fields of a plant.csv row, for a CSV row or the scope's numbers.
template <typename Row>
void plant_fields(Row& row, const PlantRecord& r) {
  row.integer(r.k).fixed(r.t_s, 6).integer(r.stamp_ns);
  for (double v : r.x) row.sci(v, 9);
  row.fixed(r.load_force_n, 6).fixed(r.u_command_ma, 6).fixed(r.u_applied_ma, 6);
  row.integer(r.command_seq).fixed(r.command_age_us, 1).fixed(r.latency_us, 2);
  row.fixed(r.exec_us, 2).integer(static_cast<unsigned>(r.safe)).fixed(r.loop_latency_us, 1);
  for (double v : r.theta_true) row.sci(v, 9);
  row.integer(r.wire_stale_reads).integer(r.wire_lost_frames).integer(r.wire_errors);
  row.integer(r.changes).integer(r.instant_ns);
}
}  // namespace

void format_plant_record(std::FILE* f, const PlantRecord& r) {
  rig::CsvRow row;
  plant_fields(row, r);
  row.write(f);
}

void plant_scope_values(rig::ScopeFrame& f, const PlantRecord& r) {
  rig::ValueRow row(f);
  plant_fields(row, r);
}

const char* plant_csv_header() {
  return "k,t_s,stamp_ns,x1_m,x2_m_s,x3_pa,x4_m,load_force_n,u_command_ma,u_applied_ma,"
         "command_seq,command_age_us,latency_us,exec_us,safe,loop_latency_us,theta21,theta22,"
         "theta23,theta24,"
         "theta31,theta32,theta33,theta41,theta42,wire_stale_reads,wire_lost_frames,wire_errors,"
         "changes,"
         "instant_ns";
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
                                                  format_plant_record, plant_scope_values};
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
