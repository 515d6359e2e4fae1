#include "plant_sim/plant_loop.hpp"

#include <cmath>

#include "plant_sim/command_watchdog.hpp"
#include "rig/csv_row.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/scope_tap.hpp"

namespace hil::plant {

int run_plant(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto sim = PlantSimulator::create(cfg.plant.params, cfg.plant.limits, cfg.plant.load,
                                    cfg.plant.changes, cfg.plant.period_s, cfg.plant.substeps);
  if (!sim) return rig::fail_startup(ctx, sim.error());
  if (cfg.plant.initial_position_m) {
    sim->set_state(sim->model().held_equilibrium(*cfg.plant.initial_position_m,
                                                 cfg.plant.load.force_n(0.0), nullptr));
  }
  const rig::TelemetrySpec<PlantRecord> telemetry{"plant.csv", PlantFieldList::header(),
                                                  PlantFieldList::csv, PlantFieldList::scope};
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
