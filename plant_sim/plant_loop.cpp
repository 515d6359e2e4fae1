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
  row.integer("wire_stale_reads", r.wire_stale_reads)
      .integer("wire_lost_frames", r.wire_lost_frames)
      .integer("wire_errors", r.wire_errors);
  row.integer("changes", r.changes).integer("instant_ns", r.instant_ns);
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
  static const std::string header = [] {
    rig::HeaderRow row;
    plant_fields(row, PlantRecord{});
    return row.text();
  }();
  return header.c_str();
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
