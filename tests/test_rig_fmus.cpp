// The rig's FMUs through the importer: the cylinder's stepping bit for bit as the built-in
// plant does, its step size checked against the plant period, a failed step leaving the plant
// failed with the FMU's messages; the PID FMU as the built-in PID.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "control_fmu/fmu_law.hpp"
#include "controller/control_law.hpp"
#include "controller/pid.hpp"
#include "experiment/config.hpp"
#include "experiment/live_settings.hpp"
#include "fmi/fmu.hpp"
#include "fmu_test_files.hpp"
#include "plant_fmu/fmu_plant.hpp"
#include "plant_sim/plant_simulator.hpp"

namespace {
// The tree, for its experiment files.
const std::string kSourceDir = HIL_SOURCE_DIR;
}  // namespace

using namespace hil;
using namespace hil::testing;

namespace {

// The built-in plant and the cylinder's FMU side by side on the same inputs.
void expect_identical(const plant::RigPlantSide& rig, plant::FmuPlantSettings s, int steps) {
  auto sim = *plant::PlantSimulator::create(rig.params, rig.limits, rig.load, rig.changes,
                                            rig.period_s, rig.substeps);
  if (rig.initial_position_m) {
    sim.set_state(
        sim.model().held_equilibrium(*rig.initial_position_m, rig.load.force_n(0.0), nullptr));
  }
  s.path = kCylinder;
  auto fmu = plant::FmuPlant::create(s, rig);
  ASSERT_TRUE(fmu) << fmu.error().message;
  for (int k = 0; k < steps; ++k) {
    const double u = 6.0 * std::sin(0.013 * k) + 2.0 * std::sin(0.071 * k);
    for (int i = 0; i < 4; ++i) ASSERT_EQ((*fmu)->state()[i], sim.state()[i]) << "k " << k;
    ASSERT_EQ((*fmu)->load_force_n(), sim.load_force_n());
    for (int i = 0; i < kThetaCount; ++i) ASSERT_EQ((*fmu)->theta_true()[i], sim.theta_true()[i]);
    ASSERT_EQ((*fmu)->changes_applied(), sim.changes_applied());
    sim.advance(u);
    (*fmu)->advance(u);
  }
  EXPECT_FALSE((*fmu)->failed());
  EXPECT_EQ((*fmu)->step_timing().steps, static_cast<std::uint64_t>(steps));
}

}  // namespace

TEST(CylinderFmu, StepsBitForBitAsTheBuiltInPlant) {
  // Table 1 and a constant load through the FMU's load input.
  plant::FmuPlantSettings by_input;
  by_input.load_force = "load_force_n";
  expect_identical(rig_side(), by_input, 3000);
  // The rig's parameters by name: a sine and a step load, end stops, substeps, a held start
  // and a scheduled change of the bulk modulus (a tunable parameter).
  plant::RigPlantSide rig = rig_side();
  rig.load = {800.0, 400.0, 2.0, 300.0, 1.2};
  rig.limits.end_stops = true;
  rig.limits.stroke_m = 0.1;
  rig.substeps = 3;
  rig.initial_position_m = 0.01;
  rig.changes.push_back({1.5, "bulk_modulus_pa", 0.8});
  rig.params.load_mass_kg = 150.0;
  plant::FmuPlantSettings named;
  named.rig_parameters = true;
  expect_identical(rig, named, 3000);
}

// An FMU built for a larger step than the plant period (as the Reference-FMUs' VanDerPol, 10 ms)
// moves its outputs only every few periods: said once as an event and in the summary.
TEST(CylinderFmu, AStepSizeLargerThanThePlantPeriodIsAWarning) {
  TempDir tmp;
  plant::FmuPlantSettings s;
  s.path = kCylinder;
  auto same = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(same) << same.error().message;
  EXPECT_STREQ((*same)->step_size_warning(), "");  // 1 ms for a plant of 1 ms
  s.path = edited_cylinder(tmp, "slow.fmu", [](auto& e) {
    replace(e["modelDescription.xml"], "stepSize=\"0.001\"", "stepSize=\"0.01\"");
  });
  auto slow = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(slow) << slow.error().message;
  EXPECT_STREQ((*slow)->step_size_warning(),
               "the FMU's DefaultExperiment stepSize 0.01 s is larger than the plant period "
               "0.001 s: an FMU with a fixed internal step moves its outputs only every 0.01 s");
  plant::PlantMessage m;
  ASSERT_TRUE((*slow)->take_message(m));
  EXPECT_FALSE(m.error);
  EXPECT_STREQ(m.text, "FMU stepSize 0.01 s > plant period 0.001 s: outputs move every 0.01 s");
  EXPECT_FALSE((*slow)->take_message(m));  // once
}

TEST(CylinderFmu, AFailedStepLeavesThePlantFailedWithTheFmusMessages) {
  plant::FmuPlantSettings s;
  s.path = kFmus + "/test/faulty_plant.fmu";
  s.parameters = {{"error_at_s", 0.05}, {"warn_at_s", 0.02}};
  auto fmu = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(fmu) << fmu.error().message;
  plant::FmuPlant& p = **fmu;
  std::vector<std::string> messages;
  int k = 0;
  for (; k < 100 && !p.failed(); ++k) {
    p.advance(1.0);
    for (plant::PlantMessage m; p.take_message(m);) messages.emplace_back(m.text);
  }
  EXPECT_EQ(k, 51);  // steps from t = 0 .. 0.049 succeed; the one from 0.050 fails
  EXPECT_NEAR(p.time_s(), 0.05, 1e-12);
  EXPECT_EQ(p.warnings(), 1u);
  EXPECT_NE(std::string(p.failure()).find("FMU fmi2DoStep returned fmi2Error at t = 0.050000 s"),
            std::string::npos)
      << p.failure();
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_NE(messages[0].find("a warning on purpose"), std::string::npos);
  EXPECT_NE(messages[1].find("the model failed on purpose"), std::string::npos);
  const double x = p.state()[0];
  p.advance(1.0);  // a failed plant is not stepped again
  EXPECT_EQ(p.state()[0], x);
  EXPECT_TRUE(std::isnan(p.theta_true()[0]));  // this FMU declares no theta
}

TEST(PidFmu, CommandsAsTheBuiltInPid) {
  control::FmuLawSettings s;
  s.path = kFmus + "/pid_law.fmu";
  s.inputs = {{"position", "position_m"}, {"reference", "reference_m"}};
  s.parameters = {{"kp", 1000.0}, {"ki", 0.01}, {"kd", 10.0}};
  control::LawContext ctx;
  ctx.dt_s = 1e-3;
  auto law = control::FmuLaw::create(s, ctx);
  ASSERT_TRUE(law) << law.error().message;
  control::Pid pid(control::PidSettings{});
  for (int k = 0; k < 5000; ++k) {
    control::LawInput in;
    in.t_s = k * 1e-3;
    in.reference[0] = 0.05 * std::sin(std::numbers::pi * in.t_s);
    const double x = 0.049 * std::sin(std::numbers::pi * (in.t_s - 0.01)) + (k % 7) * 1e-6;
    in.read = std::span<const double>(&x, 1);  // its one declared read: position
    ASSERT_EQ((*law)->step(in), pid.update(in.reference[0] - x, 1e-3)) << k;
  }
  auto bad = s;
  bad.inputs[1].second = "reference";
  auto md = *fmi::read_model_description(s.path);
  auto m = control::map_fmu_law(md, bad);
  ASSERT_FALSE(m);
  EXPECT_EQ(
      m.error().message,
      "key 'controller.fmu.inputs.reference': the FMU 'pid_law' has no Real input 'reference' "
      "(its Real inputs: position_m, reference_m)");
  // The signals it is mapped to are the law's claims: position read, the valve written.
  auto mapped = control::map_fmu_law(md, s);
  ASSERT_TRUE(mapped) << mapped.error().message;
  const auto& needs = (*mapped)->description.needs;
  ASSERT_EQ(needs.reads.size(), 1u);
  EXPECT_STREQ(needs.reads[0].name, "position");
  ASSERT_EQ(needs.writes.size(), 1u);
  EXPECT_STREQ(needs.writes[0].name, "valve_current");
}

// The FMU law: opened once by the controller's loader, which checks the mapping and hands both
// to the law; the plant's loader does not open it, and resolving again (as a live change
// does) finds the process's open FMU instead of opening it anew.
TEST(FmuResolvedOnce, OnlyTheControllersLoaderOpensTheLawsFmuAndOnlyOnce) {
  const std::string exp = kSourceDir + "/config/experiments/fmu_pid_law.toml";
  const std::size_t before = fmi::opened_count();
  const auto plant = rig::load_experiment(exp, {}, rig::Resolve::kPlant);
  ASSERT_TRUE(plant) << plant.error().message;
  EXPECT_TRUE(plant->control.law_unresolved);
  EXPECT_FALSE(plant->control.law_factory);
  EXPECT_EQ(fmi::opened_count(), before);
  const auto ctl = rig::load_experiment(exp, {}, rig::Resolve::kController);
  ASSERT_TRUE(ctl) << ctl.error().message;
  ASSERT_TRUE(ctl->control.law_factory);
  EXPECT_EQ(fmi::opened_count(), before + 1);
  auto live = rig::LiveConfig::from(*ctl);
  ASSERT_TRUE(live) << live.error().message;
  EXPECT_TRUE(live->check("controller.pid.kp=900"));
  // The law made from the settings runs the loader's FMU.
  auto law = control::ControlLaw::create(ctl->control);
  ASSERT_TRUE(law) << law.error().message;
  EXPECT_EQ(fmi::opened_count(), before + 1);
}

// The plant's FMU likewise: the plant's loader opens it and carries the checked mapping, the
// controller's loader leaves it.
TEST(FmuResolvedOnce, OnlyThePlantsLoaderOpensThePlantsFmu) {
  const std::string exp = kSourceDir + "/config/experiments/fmu_cylinder.toml";
  const std::size_t before = fmi::opened_count();
  const auto ctl = rig::load_experiment(exp, {}, rig::Resolve::kController);
  ASSERT_TRUE(ctl) << ctl.error().message;
  EXPECT_FALSE(ctl->plant.fmu.fmu);
  EXPECT_EQ(fmi::opened_count(), before);
  const auto plant = rig::load_experiment(exp, {}, rig::Resolve::kPlant);
  ASSERT_TRUE(plant) << plant.error().message;
  ASSERT_TRUE(plant->plant.fmu.fmu);
  ASSERT_TRUE(plant->plant.fmu.mapping);
  EXPECT_EQ(fmi::opened_count(), before + 1);
}
