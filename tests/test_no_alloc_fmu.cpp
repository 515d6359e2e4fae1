// The rig's side of an FMU plant and an FMU law allocates nothing in their steps
// (tools/allocation_counter.hpp counts operator new on this thread).
#include <gtest/gtest.h>

#include <string>

#include "control_fmu/fmu_law.hpp"
#include "plant_fmu/fmu_plant.hpp"
#include "tools/allocation_counter.hpp"

using namespace hil;
using hil::tools::allocations_in;

// An FMU's own step may allocate (that is the FMU's business, README); the rig's side of it
// does not: the cylinder's FMU and the PID FMU allocate nothing, so any count here is ours.
TEST(NoAllocation, FmuPlantAndFmuLawSteps) {
  const std::string fmus = std::string(HIL_BIN_DIR) + "/../fmus";
  plant::FmuPlantSettings s;
  s.path = fmus + "/ehs_cylinder.fmu";
  s.rig_parameters = true;
  s.record = {"theta31"};
  plant::RigPlantSide rig;
  rig.changes.push_back({0.5, "bulk_modulus_pa", 0.8});
  auto p = plant::FmuPlant::create(s, rig);
  ASSERT_TRUE(p) << p.error().message;
  plant::Plant& plant = **p;
  plant.set_load(plant::LoadProfile{500.0, 100.0, 1.0, 0.0, 0.0});  // applied in the loop
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 1000; ++k) {
                plant.advance(5.0);
                for (plant::PlantMessage m; plant.take_message(m);) {
                }
              }
            }),
            0);
  EXPECT_EQ(plant.changes_applied(), 1u);
  control::FmuLawSettings ls;
  ls.path = fmus + "/pid_law.fmu";
  ls.inputs = {{"position", "position_m"}, {"reference", "reference_m"}};
  auto law = control::FmuLaw::create(ls, control::LawContext{});
  ASSERT_TRUE(law) << law.error().message;
  control::LawInput in;
  const double position = 0.0;
  in.read = std::span<const double>(&position, 1);
  EXPECT_EQ(allocations_in([&] {
              for (int k = 0; k < 1000; ++k) {
                in.t_s = k * 1e-3;
                in.reference[0] = 1e-3 * k;
                (void)(*law)->step(in);
              }
            }),
            0);
}
