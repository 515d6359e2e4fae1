// The plant process's start: which plant the experiment names (the built-in cylinder, an FMU,
// a multi-axis rig), made and set up before its loop (plant_loop.cpp), and what each adds to
// the plant's summary.
#include <memory>

#include "multi_axis/multi_axis_plant.hpp"
#include "plant_fmu/fmu_plant.hpp"
#include "plant_process/plant_loop.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "rig/process_skeleton.hpp"
#include "rig/record_groups.hpp"

namespace hil::plant {

namespace {

void validity_summary(const PlantSimulator& sim, rig::Json& j) {
  const auto& v = sim.validity();
  j.begin_object("validity")
      .value("samples", static_cast<unsigned long long>(v.samples))
      .value("overpressure_samples", static_cast<unsigned long long>(v.overpressure_samples))
      .value("overpressure_time_s", v.overpressure_time_s)
      .value("first_overpressure_s", v.first_overpressure_s)
      .value("peak_abs_position_m", v.peak_abs_position_m)
      .value("peak_abs_load_pressure_pa", v.peak_abs_load_pressure_pa)
      .value("supply_pressure_pa", sim.model().params().supply_pressure_pa)
      .end_object();
}

void fmu_summary(const FmuPlant& p, rig::Json& j) {
  const auto& t = p.step_timing();
  const auto& md = p.description();
  j.begin_object("fmu")
      .value("path", p.path())
      .value("model_name", md.model_name)
      .value("guid", md.guid)
      .value("do_step_count", static_cast<unsigned long long>(t.steps))
      .value("do_step_timed", static_cast<unsigned long long>(t.timed))
      .value("do_step_mean_us", t.timed > 0 ? t.sum_us / static_cast<double>(t.timed) : 0.0)
      .value("do_step_max_us", t.max_us)
      .value("do_step_over_period", static_cast<unsigned long long>(t.over_period))
      .value("warnings", static_cast<unsigned long long>(p.warnings()))
      .value("failed", p.failed());
  if (md.default_step_size_s) j.value("default_step_size_s", *md.default_step_size_s);
  if (*p.step_size_warning() != '\0') j.value("step_size_warning", p.step_size_warning());
  if (p.failed()) j.value("failure", p.failure());
  j.end_object();
}

int run_with(rig::ProcessContext& ctx, Plant& plant, const std::string& header,
             std::function<void(rig::Json&)> summary) {
  const rig::TelemetrySpec<PlantRecord> telemetry{
      "plant.csv",           header.c_str(),          PlantFieldList::csv, PlantFieldList::scope,
      PlantFieldList::words, PlantFieldList::types(), rig::plant_group};
  return rig::run_side<PlantRecord>(
      ctx, shm::Side::kPlant, ctx.cfg.rig.plant_core, telemetry,
      [&](rig::SideIo& io, rig::Recorder<PlantRecord>& rec) -> std::unique_ptr<rig::SideLoop> {
        return std::make_unique<PlantLoop>(ctx, plant, io, rec, summary);
      });
}

// The multi-axis plant's summary: its legs, where it started and ended, what held it there.
void multi_axis_summary(const multi_axis::MultiAxisPlant& p, rig::Json& j) {
  const multi_axis::Pose pose = p.model().pose(p.full_state());
  j.begin_object("multi_axis").value("legs", p.model().legs());
  j.begin_object("pose_end");
  for (int i = 0; i < 6; ++i) j.value(multi_axis::kPoseNames[static_cast<std::size_t>(i)], pose[i]);
  j.end_object().begin_object("holding_current_ma");
  for (int i = 0; i < p.model().legs(); ++i) {
    j.value(p.model().settings().legs[static_cast<std::size_t>(i)].name.c_str(),
            p.holding_currents()[i]);
  }
  j.end_object().end_object();
}

int run_multi_axis(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  auto plant = multi_axis::MultiAxisPlant::create(cfg.plant.multi_axis, cfg.plant.start_pose,
                                                  cfg.plant.period_s, cfg.plant.substeps);
  if (!plant) return rig::fail_startup(ctx, plant.error());
  multi_axis::MultiAxisPlant& p = *plant;
  p.set_command_legs(cfg.plant.command_legs);
  const auto names = multi_axis::output_names(cfg.plant.multi_axis);
  std::vector<std::size_t> every(names.size());
  for (std::size_t i = 0; i < every.size(); ++i) every[i] = i;
  p.set_recorded(every);  // plant.csv: every output (the sensor routes index them)
  ctx.log->info("plant: multi-axis, {} legs", p.model().legs());
  return run_with(ctx, p, plant_header(names, ""),
                  [&p](rig::Json& j) { multi_axis_summary(p, j); });
}

}  // namespace

int run_plant(rig::ProcessContext& ctx) {
  const auto& cfg = ctx.cfg;
  if (cfg.plant.model == PlantModelKind::kMultiAxis) return run_multi_axis(ctx);
  if (cfg.plant.model == PlantModelKind::kFmu) {
    const RigPlantSide rig{cfg.plant.params,  cfg.plant.limits,   cfg.plant.load,
                           cfg.plant.changes, cfg.plant.substeps, cfg.plant.initial_position_m,
                           cfg.plant.period_s};
    auto fmu = FmuPlant::create(cfg.plant.fmu, rig);
    if (!fmu) return rig::fail_startup(ctx, fmu.error());
    FmuPlant& p = **fmu;
    // Lock-step times one step in 16, as the controller times its cycles (real time: each).
    p.set_timing_stride(cfg.mode == rig::RunMode::kLockstep ? 16 : 1);
    ctx.log->info("plant: FMU '{}' ({}, GUID {})", p.path(), p.description().model_name,
                  p.description().guid);
    return run_with(ctx, p, plant_header(p.recorded_names()),
                    [&p](rig::Json& j) { fmu_summary(p, j); });
  }
  auto sim = PlantSimulator::create(cfg.plant.params, cfg.plant.limits, cfg.plant.load,
                                    cfg.plant.changes, cfg.plant.period_s, cfg.plant.substeps);
  if (!sim) return rig::fail_startup(ctx, sim.error());
  if (cfg.plant.initial_position_m) {
    sim->set_state(sim->model().held_equilibrium(*cfg.plant.initial_position_m,
                                                 cfg.plant.load.force_n(0.0), nullptr));
  }
  PlantSimulator& s = *sim;
  return run_with(ctx, s, PlantFieldList::header(), [&s](rig::Json& j) { validity_summary(s, j); });
}

const rig::ProcessRole kRole{
    "plant_sim", "plant",
    "Real-time plant simulator: integrates the cylinder model (paper Eq. 1-7, Table 1) or "
    "steps a co-simulation FMU each period, reads the valve current from the wire and writes "
    "the sensor signals.",
    run_plant, rig::Resolve::kPlant};

}  // namespace hil::plant
