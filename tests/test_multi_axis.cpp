// The multi-axis plant checked as a reader can believe it: inverse and forward kinematics agree
// at random poses, the Jacobian is the legs' rates, a platform at rest holds its payload with
// the pressures statics predict, energy is conserved with damping, leakage and the valves off,
// and one vertical actuator on a slider is the single-axis cylinder.
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "multi_axis/geometry.hpp"
#include "multi_axis/multi_axis_model.hpp"
#include "plant_sim/cylinder_model.hpp"
#include "plant_sim/rk4.hpp"

using namespace hil::multi_axis;

namespace {

// The tree's two geometries at their defaults (multi_axis/geometry.hpp): a 6-6 Stewart
// platform of 500 kg, a beam of 200 kg.
MultiAxisSettings stewart() {
  MultiAxisSettings s;
  apply(StewartGeometry{}, s);
  s.body.mass_kg = 500.0;
  s.body.inertia_kg_m2 = {40.0, 40.0, 70.0};
  return s;
}

MultiAxisSettings beam() {
  MultiAxisSettings s;
  apply(BeamGeometry{}, s);
  s.body.mass_kg = 200.0;
  s.body.inertia_kg_m2 = {10.0, 24.0, 24.0};
  return s;
}

State step(const MultiAxisModel& m, const State& x, const LegVector& u, double h) {
  State n =
      hil::plant::rk4_step([&](double, const State& s) { return m.derivative(s, u); }, 0.0, x, h);
  MultiAxisModel::normalize(n);
  return n;
}

}  // namespace

TEST(MultiAxisKinematics, InverseAndForwardAgreeAtRandomPoses) {
  const Kinematics k(stewart());
  std::mt19937_64 rng(7);  // seeded
  std::uniform_real_distribution<double> move(-0.08, 0.08), turn(-0.15, 0.15);
  for (int trial = 0; trial < 200; ++trial) {
    Pose pose;
    pose << move(rng), move(rng), move(rng), turn(rng), turn(rng), turn(rng);
    const LegVector lengths = k.lengths(pose);
    Pose found = Pose::Zero();  // from home
    ASSERT_TRUE(k.forward(lengths, found)) << trial;
    EXPECT_LT((found - pose).cwiseAbs().maxCoeff(), 1e-9) << trial;
  }
  // the beam: heave and pitch only
  const Kinematics b(beam());
  Pose pose = Pose::Zero();
  pose[2] = 0.03;
  pose[4] = 0.05;
  Pose found = Pose::Zero();
  ASSERT_TRUE(b.forward(b.lengths(pose), found));
  EXPECT_LT((found - pose).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(MultiAxisKinematics, TheJacobianGivesTheLegsRates) {
  const Kinematics k(stewart());
  Pose pose;
  pose << 0.02, -0.01, 0.03, 0.05, -0.04, 0.1;
  const Eigen::Vector3d t = k.origin(pose);
  const Matrix3 r = rotation(pose[3], pose[4], pose[5]);
  Eigen::Matrix<double, 6, 1> twist;
  twist << 0.1, -0.2, 0.05, 0.3, -0.1, 0.2;
  const double dt = 1e-7;
  // a small motion along the twist: translate by v dt, rotate by omega dt (world)
  const Eigen::Vector3d w = twist.tail<3>();
  const Matrix3 dr = Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
  const LegVector numeric = (k.lengths(t + twist.head<3>() * dt, dr * r) - k.lengths(t, r)) / dt;
  const LegVector analytic = k.jacobian(t, r) * twist;
  EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-6);  // O(dt) of the difference
}

TEST(MultiAxisModel, APlatformAtRestHoldsItsPayloadWithTheStaticsPressures) {
  for (const bool off_centre : {false, true}) {
    MultiAxisSettings s = stewart();
    if (off_centre) s.body.centre_of_mass_m = {0.15, -0.1, 0.05};
    auto m = MultiAxisModel::create(s);
    ASSERT_TRUE(m.has_value()) << m.error().message;
    Pose pose;
    pose << 0.0, 0.0, 0.02, 0.0, 0.03, 0.0;
    State x;
    LegVector hold = LegVector::Zero();
    ASSERT_TRUE(m->held_at(pose, x, &hold));
    // the pressures carry the weight: sum of the legs' vertical forces = m g
    const LegSignals l = m->legs(x);
    const LegJacobian j = m->kinematics().jacobian(x.head<3>(), rotation(0, 0.03, 0));
    const double lift = (j.col(2).head(6).array() * l.force_n.head(6).array()).sum();
    EXPECT_NEAR(lift, s.body.mass_kg * s.body.gravity_m_s2, 1e-6);
    EXPECT_GT(l.load_pressure_pa.head(6).minCoeff(), 0.0);
    // held for 1 s by the holding currents: it stays where it is
    for (int k = 0; k < 1000; ++k) x = step(*m, x, hold, 1e-3);
    EXPECT_LT((m->pose(x) - pose).cwiseAbs().maxCoeff(), 1e-9) << off_centre;
    EXPECT_LT(m->twist(x).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(MultiAxisModel, EnergyIsConservedWithDampingLeakageAndTheValvesOff) {
  for (auto s : {stewart(), beam()}) {
    s.body.centre_of_mass_m = {0.1, 0.05, 0.02};
    for (auto& l : s.legs) {
      l.cylinder.damping_n_s_per_m = 0.0;
      l.cylinder.leak_gap_height_m = 1e-30;  // C_l ~ delta^3: no leakage
    }
    auto m = MultiAxisModel::create(s);
    ASSERT_TRUE(m.has_value()) << m.error().message;
    State x;
    ASSERT_TRUE(m->held_at(Pose::Zero(), x, nullptr));
    for (int i = 0; i < m->legs(); ++i) {
      x[kSpool + i] = 0.0;                       // valves closed
      x[kPressure + i] *= 1.0 + 0.05 * (i + 1);  // out of balance: it oscillates
    }
    const double e0 = m->energy(x);
    double worst = 0.0;
    for (int k = 0; k < 20000; ++k) {  // 1 s at 50 us
      x = step(*m, x, LegVector::Zero(), 5e-5);
      worst = std::max(worst, std::abs(m->energy(x) - e0));
    }
    EXPECT_GT(m->twist(x).cwiseAbs().maxCoeff(), 1e-4);  // it did move
    // measured 2e-9 relative (RK4 at 50 us); bound 1e-7
    EXPECT_LT(worst / std::abs(e0), 1e-7);
  }
}

TEST(MultiAxisModel, OneVerticalActuatorOnASliderIsTheSingleAxisCylinder) {
  MultiAxisSettings s;
  s.body.freedom = Freedom::kSlider;
  hil::plant::CylinderSettings c;  // Table 1
  s.body.mass_kg = c.load_mass_kg;
  s.body.gravity_m_s2 = 0.0;
  s.body.home_m = {0.0, 0.0, 1.0};
  LegSettings l;
  l.name = "a1";
  l.cylinder = c;
  s.legs.push_back(l);
  auto m = MultiAxisModel::create(s);
  ASSERT_TRUE(m.has_value()) << m.error().message;
  auto one = hil::plant::CylinderModel::create(c);
  ASSERT_TRUE(one.has_value());
  State x;
  ASSERT_TRUE(m->held_at(Pose::Zero(), x, nullptr));
  x.segment<kMaxLegs>(kPressure).setZero();
  x.segment<kMaxLegs>(kSpool).setZero();
  hil::plant::CylinderModel::State y = hil::plant::CylinderModel::State::Zero();
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    const double u = 5.0 * std::sin(2.0 * std::numbers::pi * 2.0 * k * 1e-3);
    LegVector uv = LegVector::Zero();
    uv[0] = u;
    x = step(*m, x, uv, 1e-3);
    y = hil::plant::rk4_step([&](double, const auto& s) { return one->derivative(s, u, 0.0); }, 0.0,
                             y, 1e-3);
    const LegSignals legs = m->legs(x);
    worst = std::max({worst, std::abs(legs.length_m[0] - 1.0 - y[0]),
                      std::abs(legs.load_pressure_pa[0] - y[2]) * 1e-9});
  }
  EXPECT_GT(std::abs(y[0]), 1e-4);
  // the same equations in another arrangement: measured 1e-17 m; bound 1e-12 m
  EXPECT_LT(worst, 1e-12);
}

TEST(MultiAxisSettings, BadBodiesAndLegsAreRefusedByKey) {
  MultiAxisSettings s = stewart();
  s.legs.pop_back();
  auto e = s.validate();
  ASSERT_FALSE(e.has_value());
  EXPECT_NE(e.error().message.find("5 actuators for a body of 6 degrees of freedom"),
            std::string::npos);
  s = stewart();
  s.legs[3].name = "a1";
  EXPECT_NE(s.validate().error().message.find("plant.legs.a1: the name 'a1' twice"),
            std::string::npos);
  s = stewart();
  s.body.mass_kg = 0.0;
  EXPECT_NE(s.validate().error().message.find("plant.body"), std::string::npos);
  s = beam();
  s.legs[0].platform_m = s.legs[0].base_m - s.body.home_m;
  EXPECT_NE(s.validate().error().message.find("joints coincide"), std::string::npos);
}
