// hil::plant: Table 2 theta, closed-form invariants (equilibrium, natural frequency),
// integrator order and accuracy, the validity monitor.
#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "plant_sim/command_watchdog.hpp"
#include "plant_sim/cylinder_model.hpp"
#include "plant_sim/plant_simulator.hpp"
#include "plant_sim/rk4.hpp"

using namespace hil;
using namespace hil::plant;

namespace {

constexpr double kPi = std::numbers::pi;

CylinderModel default_model() { return *CylinderModel::create(CylinderSettings{}); }

// Paper identification input, held over each 1 ms period as the DAC holds it.
double paper_input(double t) { return 10.0 * std::sin(2.0 * kPi * t); }

PlantSimulator run(int substeps, double period_s, double duration_s) {
  auto sim = *PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{}, {}, period_s, substeps);
  const long n = std::lround(duration_s / period_s);
  for (long k = 0; k < n; ++k) sim.step(paper_input(k * period_s));
  return sim;
}

}  // namespace

TEST(CylinderSettings, DefaultThetaEqualsTable2SetValues) {
  const Theta th = CylinderSettings{}.theta();
  for (int i = 0; i < kThetaCount; ++i) {
    EXPECT_NEAR(th[i] / kTable2SetValues[i], 1.0, 1e-4) << kThetaNames[i];
  }
}

TEST(CylinderSettings, RejectsNonPhysicalValues) {
  CylinderSettings p;
  p.load_mass_kg = -1.0;
  auto r = CylinderModel::create(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("load_mass_kg"), std::string::npos);
  p = {};
  p.total_volume_m3 = 0.0;
  EXPECT_FALSE(CylinderModel::create(p));
  p = {};
  p.rod_diameter_m = 0.04;
  EXPECT_FALSE(CylinderModel::create(p));
}

TEST(CylinderModel, EquilibriumWithZeroCurrentAndConstantLoad) {
  auto sim = *PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{}, {}, 1e-3, 1);
  sim.set_state({0.02, 0.0, 1e6, 0.0});  // start away from it
  for (int k = 0; k < 20000; ++k) sim.step(0.0);
  const double kc = CylinderSettings{}.spring_stiffness_n_per_m;
  EXPECT_NEAR(sim.state()[0], -1000.0 / kc, 1e-9);
  EXPECT_NEAR(sim.state()[1], 0.0, 1e-9);
  EXPECT_NEAR(sim.state()[2], 0.0, 1e-3);
  EXPECT_NEAR(sim.state()[3], 0.0, 1e-15);
  // And the model's own equilibrium is a fixed point of the derivative.
  const auto m = default_model();
  EXPECT_LT(m.derivative(m.equilibrium(1000.0), 0.0, 1000.0).norm(), 1e-12);
}

TEST(CylinderModel, HeldEquilibriumIsAFixedPoint) {
  const auto m = default_model();
  double u = 0.0;
  const auto x = m.held_equilibrium(0.0, 1000.0, &u);
  EXPECT_NEAR(x[2], 1000.0 / CylinderSettings{}.piston_area_m2(), 1e-6);
  EXPECT_GT(u, 0.0);
  const auto dx = m.derivative(x, u, 1000.0);
  EXPECT_LT(std::abs(dx[1]), 1e-9);
  EXPECT_LT(std::abs(dx[2]), 1e-3);
  EXPECT_LT(std::abs(dx[3]), 1e-15);
}

TEST(CylinderModel, LinearisationGivesHydraulicNaturalFrequency) {
  const auto m = default_model();
  const auto x0 = m.equilibrium(1000.0);
  Eigen::Matrix4d jac;
  for (int j = 0; j < 4; ++j) {
    const double h = std::max(1e-9, 1e-7 * std::abs(x0[j])) * (j == 2 ? 1e6 : 1.0);
    CylinderModel::State dp = x0, dm = x0;
    dp[j] += h;
    dm[j] -= h;
    jac.col(j) = (m.derivative(dp, 0.0, 1000.0) - m.derivative(dm, 0.0, 1000.0)) / (2 * h);
  }
  Eigen::EigenSolver<Eigen::Matrix4d> es(jac);
  double wn = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (std::abs(es.eigenvalues()[i].imag()) > 1.0) wn = std::abs(es.eigenvalues()[i]);
  }
  const Theta& th = m.theta();
  const double expected = std::sqrt(th[kT24] * th[kT31] + th[kT21]);
  EXPECT_NEAR(expected, 572.0, 0.01 * 572.0);
  EXPECT_NEAR(wn / expected, 1.0, 0.01);
}

TEST(Integrator, FourthOrderConvergence) {
  // Errors against a fine reference, at h and h/2 over the same held input.
  const double duration = 1.0;
  const auto ref = run(64, 1e-3, duration);
  const auto coarse = run(2, 1e-3, duration);
  const auto fine = run(4, 1e-3, duration);
  const double e1 = std::abs(coarse.state()[2] - ref.state()[2]);
  const double e2 = std::abs(fine.state()[2] - ref.state()[2]);
  ASSERT_GT(e2, 0.0);
  EXPECT_NEAR(e1 / e2, 16.0, 3.0) << e1 << " " << e2;
}

TEST(Integrator, AccuracyAtOneMillisecondOnThePaperInput) {
  // The simulator's default substeps at 1 ms against RK4 at 0.01 ms, over 10 s.
  const auto ref = run(100, 1e-3, 10.0);
  const auto rig = run(1, 1e-3, 10.0);
  EXPECT_LE(std::abs(rig.state()[0] - ref.state()[0]), 1e-8);
  EXPECT_LE(std::abs(rig.state()[2] - ref.state()[2]), 100.0);
}

TEST(Validity, PaperInputExceedsSupplyPressure) {
  const auto sim = run(1, 1e-3, 10.0);
  const auto& v = sim.validity();
  EXPECT_EQ(v.samples, 10000u);
  // Start-up transient to ~0.19 m, then the steady swing of ~0.14 m.
  EXPECT_GT(v.peak_abs_position_m, 0.13);
  EXPECT_LT(v.peak_abs_position_m, 0.2);
  EXPECT_GT(v.peak_abs_load_pressure_pa, 2.1e7);  // the |.| under the root hides it
  EXPECT_NEAR(v.peak_abs_load_pressure_pa, 41e6, 3e6);
  EXPECT_GT(v.overpressure_samples, 1000u);
  EXPECT_GE(v.first_overpressure_s, 0.0);
}

TEST(Validity, PressureLimitKeepsLoadPressureBelowSupply) {
  LimitSettings lim;
  lim.pressure_limit = true;
  lim.end_stops = true;
  lim.stroke_m = 0.2;
  auto sim = *PlantSimulator::create(CylinderSettings{}, lim, LoadProfile{}, {}, 1e-3, 4);
  for (int k = 0; k < 10000; ++k) sim.step(paper_input(k * 1e-3));
  EXPECT_LE(sim.validity().peak_abs_load_pressure_pa, 2.1e7 * 1.001);
  EXPECT_LE(sim.validity().peak_abs_position_m, 0.1 + 0.01);
}

TEST(Schedule, TrueThetaFollowsAScheduledChange) {
  auto sim =
      *PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{},
                              {{0.5, "bulk_modulus_pa", 0.8}, {0.2, "load_mass_kg", 1.5}}, 1e-3, 1);
  const Theta t0 = sim.theta_true();
  for (int k = 0; k < 300; ++k) sim.step(0.0);
  EXPECT_NEAR(sim.theta_true()[kT21], t0[kT21] / 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(sim.theta_true()[kT31], t0[kT31]);
  for (int k = 0; k < 300; ++k) sim.step(0.0);
  EXPECT_NEAR(sim.theta_true()[kT31] / t0[kT31], 0.8, 1e-12);
  EXPECT_EQ(sim.changes_applied(), 2u);
  EXPECT_FALSE(PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{},
                                      {{1.0, "no_such_parameter", 2.0}}, 1e-3, 1));
}

TEST(Load, SinusoidalAndStepProfiles) {
  LoadProfile l{1000.0, 1000.0, 0.5, 200.0, 2.0};
  EXPECT_NEAR(l.force_n(0.0), 1000.0, 1e-9);
  EXPECT_NEAR(l.force_n(0.5), 2000.0, 1e-9);  // 1000 sin(pi t) peaks at t = 0.5 s
  EXPECT_NEAR(l.force_n(3.0), 1000.0 + 200.0, 1e-9);
}

TEST(CommandWatchdog, EveryTransition) {
  CommandWatchdog w(20'000'000);                                // 20 ms
  EXPECT_EQ(w.update(false, 0), WatchdogTransition::kWaiting);  // nothing yet
  EXPECT_TRUE(w.safe());
  EXPECT_EQ(w.applied(5.0), 0.0);
  EXPECT_EQ(w.update(false, 0), WatchdogTransition::kNone);
  EXPECT_EQ(w.update(true, 1'000'000), WatchdogTransition::kResumed);
  EXPECT_FALSE(w.safe());
  EXPECT_EQ(w.applied(5.0), 5.0);
  EXPECT_EQ(w.update(true, 20'000'000), WatchdogTransition::kNone);  // at the limit: still fine
  EXPECT_EQ(w.update(true, 20'000'001), WatchdogTransition::kSilent);
  EXPECT_EQ(w.applied(5.0), 0.0);
  EXPECT_EQ(w.update(true, 30'000'000), WatchdogTransition::kNone);
  EXPECT_EQ(w.update(true, 1'000'000), WatchdogTransition::kResumed);
  EXPECT_EQ(w.update(false, 0), WatchdogTransition::kSilent);  // garbage after commands
  EXPECT_EQ(w.safe_events(), 3u);
}

TEST(Integrator, AStepOutsideRk4sStabilityRegionIsRefusedNamingTheSubsteps) {
  // Table 1 at 1 ms is stable with one RK4 step; a 1 kg actuator's hydraulic mode is not (it
  // reached 7.5e294 m and NaN): two substeps are the fewest that are (21 for 10 g).
  EXPECT_EQ(PlantSimulator::stable_substeps(default_model(), 0.0, 1e-3), 1);
  CylinderSettings light;
  light.load_mass_kg = 1.0;
  EXPECT_EQ(PlantSimulator::stable_substeps(*CylinderModel::create(light), 0.0, 1e-3), 2);
  auto refused = PlantSimulator::create(light, {}, LoadProfile{}, {}, 1e-3, 1);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().key, "plant.substeps");
  EXPECT_NE(refused.error().message.find("the smallest stable value is 2"), std::string::npos)
      << refused.error().message;
  EXPECT_TRUE(PlantSimulator::create(light, {}, LoadProfile{}, {}, 1e-3, 2));
  // A scheduled change to such a plant is refused too.
  ParameterChange lighter;
  lighter.parameter = "load_mass_kg";
  lighter.factor = 0.01;
  lighter.time_s = 1.0;
  EXPECT_FALSE(PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{}, {lighter}, 1e-3, 1));
}

TEST(Integrator, ANonFiniteStateIsDivergedAndHeld) {
  auto sim = *PlantSimulator::create(CylinderSettings{}, {}, LoadProfile{}, {}, 1e-3, 1);
  sim.step(1.0);
  EXPECT_FALSE(sim.diverged());
  const CylinderModel::State sane = sim.state();
  CylinderModel::State bad = sane;
  bad[2] = 1e300;  // beyond physics: the next step overflows
  sim.set_state(bad);
  sim.step(1.0);
  EXPECT_TRUE(sim.diverged());
  EXPECT_EQ(sim.state(), bad);  // held at the last state it had, not the overflowed one
  const double t = sim.time_s();
  sim.step(1.0);
  EXPECT_EQ(sim.time_s(), t);  // no further steps
}
