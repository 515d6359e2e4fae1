// stewart_platform.fmu: the rig's six-axis Stewart platform (hil::multi_axis: six of Table 1's
// cylinders, Eq. 1-6 each, on one Newton-Euler body; config/plant/stewart_platform.toml) as an
// FMI 2.0 co-simulation FMU, built from the same sources as the rig's plant and integrated the
// same way (RK4 at `substeps` a communication step, the quaternion kept a unit one). Inputs the
// six valve currents; outputs each leg's five signals and the body's pose, named as the rig's
// outputs (docs/multi_axis.md); the geometry, the body, Table 1 (every leg's), the end stops and
// the start pose as parameters named as the rig's keys. It starts held at the start pose.
#include <array>
#include <optional>
#include <span>
#include <string>

#include "fmi/fmu_slave_export.hpp"
#include "multi_axis/geometry.hpp"
#include "multi_axis/multi_axis_model.hpp"
#include "plant_sim/rk4.hpp"

namespace {

using hil::fmi::slave::Kind;
using hil::fmi::slave::Type;
using hil::fmi::slave::VariableSpec;
namespace ma = hil::multi_axis;
namespace plant = hil::plant;

constexpr int kLegs = 6;
// Value references, in the table's order.
enum Vr : unsigned {
  kValve,                    // six inputs
  kOutput = kValve + kLegs,  // 5 per leg, then the pose's 6
  kBaseRadius = kOutput + 5 * kLegs + 6,
  kPlatformRadius,
  kBaseSpread,
  kPlatformSpread,
  kHeight,
  kMass,
  kInertia,                // three
  kCentre = kInertia + 3,  // three
  kGravity = kCentre + 3,
  kParams,  // 18 cylinder parameters, cylinder_fields() order
  kEndStops = kParams + 18,
  kStroke,
  kStopStiffness,
  kStopDamping,
  kStartPose,  // six
  kSubsteps = kStartPose + 6,
  kCount
};

constexpr plant::CylinderSettings kTable1{};
constexpr plant::LimitSettings kLimits{};
constexpr ma::StewartGeometry kGeometry{};

constexpr std::array<VariableSpec, kCount> kVariables = {{
    {"valve_current_a1", Kind::kInput, Type::kReal, 0.0, "leg a1: valve current, mA", true, "mA"},
    {"valve_current_a2", Kind::kInput, Type::kReal, 0.0, "leg a2: valve current, mA", true, "mA"},
    {"valve_current_a3", Kind::kInput, Type::kReal, 0.0, "leg a3: valve current, mA", true, "mA"},
    {"valve_current_a4", Kind::kInput, Type::kReal, 0.0, "leg a4: valve current, mA", true, "mA"},
    {"valve_current_a5", Kind::kInput, Type::kReal, 0.0, "leg a5: valve current, mA", true, "mA"},
    {"valve_current_a6", Kind::kInput, Type::kReal, 0.0, "leg a6: valve current, mA", true, "mA"},
    {"position_a1", Kind::kOutput, Type::kReal, 0.0, "leg a1: its length less its length at home",
     true, "m"},
    {"velocity_a1", Kind::kOutput, Type::kReal, 0.0, "leg a1: its extension rate", true, "m/s"},
    {"load_pressure_a1", Kind::kOutput, Type::kReal, 0.0, "leg a1: its load pressure", true, "Pa"},
    {"spool_a1", Kind::kOutput, Type::kReal, 0.0, "leg a1: its spool position", true, "m"},
    {"force_a1", Kind::kOutput, Type::kReal, 0.0, "leg a1: its force on the body", true, "N"},
    {"position_a2", Kind::kOutput, Type::kReal, 0.0, "leg a2: its length less its length at home",
     true, "m"},
    {"velocity_a2", Kind::kOutput, Type::kReal, 0.0, "leg a2: its extension rate", true, "m/s"},
    {"load_pressure_a2", Kind::kOutput, Type::kReal, 0.0, "leg a2: its load pressure", true, "Pa"},
    {"spool_a2", Kind::kOutput, Type::kReal, 0.0, "leg a2: its spool position", true, "m"},
    {"force_a2", Kind::kOutput, Type::kReal, 0.0, "leg a2: its force on the body", true, "N"},
    {"position_a3", Kind::kOutput, Type::kReal, 0.0, "leg a3: its length less its length at home",
     true, "m"},
    {"velocity_a3", Kind::kOutput, Type::kReal, 0.0, "leg a3: its extension rate", true, "m/s"},
    {"load_pressure_a3", Kind::kOutput, Type::kReal, 0.0, "leg a3: its load pressure", true, "Pa"},
    {"spool_a3", Kind::kOutput, Type::kReal, 0.0, "leg a3: its spool position", true, "m"},
    {"force_a3", Kind::kOutput, Type::kReal, 0.0, "leg a3: its force on the body", true, "N"},
    {"position_a4", Kind::kOutput, Type::kReal, 0.0, "leg a4: its length less its length at home",
     true, "m"},
    {"velocity_a4", Kind::kOutput, Type::kReal, 0.0, "leg a4: its extension rate", true, "m/s"},
    {"load_pressure_a4", Kind::kOutput, Type::kReal, 0.0, "leg a4: its load pressure", true, "Pa"},
    {"spool_a4", Kind::kOutput, Type::kReal, 0.0, "leg a4: its spool position", true, "m"},
    {"force_a4", Kind::kOutput, Type::kReal, 0.0, "leg a4: its force on the body", true, "N"},
    {"position_a5", Kind::kOutput, Type::kReal, 0.0, "leg a5: its length less its length at home",
     true, "m"},
    {"velocity_a5", Kind::kOutput, Type::kReal, 0.0, "leg a5: its extension rate", true, "m/s"},
    {"load_pressure_a5", Kind::kOutput, Type::kReal, 0.0, "leg a5: its load pressure", true, "Pa"},
    {"spool_a5", Kind::kOutput, Type::kReal, 0.0, "leg a5: its spool position", true, "m"},
    {"force_a5", Kind::kOutput, Type::kReal, 0.0, "leg a5: its force on the body", true, "N"},
    {"position_a6", Kind::kOutput, Type::kReal, 0.0, "leg a6: its length less its length at home",
     true, "m"},
    {"velocity_a6", Kind::kOutput, Type::kReal, 0.0, "leg a6: its extension rate", true, "m/s"},
    {"load_pressure_a6", Kind::kOutput, Type::kReal, 0.0, "leg a6: its load pressure", true, "Pa"},
    {"spool_a6", Kind::kOutput, Type::kReal, 0.0, "leg a6: its spool position", true, "m"},
    {"force_a6", Kind::kOutput, Type::kReal, 0.0, "leg a6: its force on the body", true, "N"},
    {"pose_x", Kind::kOutput, Type::kReal, 0.0, "the body's x from home", true, "m"},
    {"pose_y", Kind::kOutput, Type::kReal, 0.0, "y from home", true, "m"},
    {"pose_z", Kind::kOutput, Type::kReal, 0.0, "z (heave) from home", true, "m"},
    {"pose_roll", Kind::kOutput, Type::kReal, 0.0, "roll", true, "rad"},
    {"pose_pitch", Kind::kOutput, Type::kReal, 0.0, "pitch", true, "rad"},
    {"pose_yaw", Kind::kOutput, Type::kReal, 0.0, "yaw", true, "rad"},
    {"base_radius_m", Kind::kParameter, Type::kReal, kGeometry.base_radius_m, "base joints' circle",
     false},
    {"platform_radius_m", Kind::kParameter, Type::kReal, kGeometry.platform_radius_m,
     "platform joints' circle", false},
    {"base_spread_deg", Kind::kParameter, Type::kReal, kGeometry.base_spread_deg,
     "base joints at 120 k -+ this", false, "deg"},
    {"platform_spread_deg", Kind::kParameter, Type::kReal, kGeometry.platform_spread_deg,
     "platform joints at 120 k -+ this", false, "deg"},
    {"height_m", Kind::kParameter, Type::kReal, kGeometry.height_m,
     "the platform's origin above the base at home", false},
    {"mass_kg", Kind::kParameter, Type::kReal, 600.0, "the body with its payload", false},
    {"inertia_x_kg_m2", Kind::kParameter, Type::kReal, 60.0, "principal, about the centre of mass",
     false, "kg.m2"},
    {"inertia_y_kg_m2", Kind::kParameter, Type::kReal, 60.0, "principal, about the centre of mass",
     false, "kg.m2"},
    {"inertia_z_kg_m2", Kind::kParameter, Type::kReal, 100.0, "principal, about the centre of mass",
     false, "kg.m2"},
    {"centre_x_m", Kind::kParameter, Type::kReal, 0.0, "the centre of mass, body frame", false},
    {"centre_y_m", Kind::kParameter, Type::kReal, 0.0, "the centre of mass, body frame", false},
    {"centre_z_m", Kind::kParameter, Type::kReal, 0.0, "the centre of mass, body frame", false},
    {"gravity_m_s2", Kind::kParameter, Type::kReal, 9.81, "along -z", false, "m/s2"},
    {"spring_stiffness_n_per_m", Kind::kParameter, Type::kReal, kTable1.spring_stiffness_n_per_m,
     "k_c", false},
    {"damping_n_s_per_m", Kind::kParameter, Type::kReal, kTable1.damping_n_s_per_m, "b_c", false},
    {"piston_diameter_m", Kind::kParameter, Type::kReal, kTable1.piston_diameter_m, "D", false},
    {"rod_diameter_m", Kind::kParameter, Type::kReal, kTable1.rod_diameter_m, "d", false},
    {"load_mass_kg", Kind::kParameter, Type::kReal, kTable1.load_mass_kg,
     "m (unused: the body carries the mass)", false},
    {"bulk_modulus_pa", Kind::kParameter, Type::kReal, kTable1.bulk_modulus_pa, "beta_e", false},
    {"discharge_coefficient", Kind::kParameter, Type::kReal, kTable1.discharge_coefficient, "C_d",
     false},
    {"spool_diameter_m", Kind::kParameter, Type::kReal, kTable1.spool_diameter_m, "d_v", false},
    {"supply_pressure_pa", Kind::kParameter, Type::kReal, kTable1.supply_pressure_pa, "p_s", false},
    {"tanh_gain_per_m", Kind::kParameter, Type::kReal, kTable1.tanh_gain_per_m, "k_a of Eq. 6",
     false},
    {"oil_density_kg_per_m3", Kind::kParameter, Type::kReal, kTable1.oil_density_kg_per_m3, "rho",
     false},
    {"valve_time_constant_s", Kind::kParameter, Type::kReal, kTable1.valve_time_constant_s, "tau_v",
     false},
    {"valve_gain_m_per_ma", Kind::kParameter, Type::kReal, kTable1.valve_gain_m_per_ma, "k_v",
     false},
    {"leak_gap_width_m", Kind::kParameter, Type::kReal, kTable1.leak_gap_width_m, "b", false},
    {"leak_gap_height_m", Kind::kParameter, Type::kReal, kTable1.leak_gap_height_m, "delta", false},
    {"oil_viscosity_pa_s", Kind::kParameter, Type::kReal, kTable1.oil_viscosity_pa_s, "mu", false},
    {"leak_length_m", Kind::kParameter, Type::kReal, kTable1.leak_length_m, "L", false},
    {"total_volume_m3", Kind::kParameter, Type::kReal, kTable1.total_volume_m3, "V_t", false},
    {"end_stops", Kind::kParameter, Type::kBoolean, 1.0, "end stops at +-stroke_m/2", false},
    {"stroke_m", Kind::kParameter, Type::kReal, 0.3, "every leg's full stroke", false},
    {"stop_stiffness_n_per_m", Kind::kParameter, Type::kReal, kLimits.stop_stiffness_n_per_m,
     "end stop stiffness", false},
    {"stop_damping_n_s_per_m", Kind::kParameter, Type::kReal, kLimits.stop_damping_n_s_per_m,
     "end stop damping", false},
    {"start_x_m", Kind::kParameter, Type::kReal, 0.0, "start pose, from home", false},
    {"start_y_m", Kind::kParameter, Type::kReal, 0.0, "start pose, from home", false},
    {"start_z_m", Kind::kParameter, Type::kReal, 0.0, "start pose, from home", false},
    {"start_roll_rad", Kind::kParameter, Type::kReal, 0.0, "start pose", false, "rad"},
    {"start_pitch_rad", Kind::kParameter, Type::kReal, 0.0, "start pose", false, "rad"},
    {"start_yaw_rad", Kind::kParameter, Type::kReal, 0.0, "start pose", false, "rad"},
    {"substeps", Kind::kParameter, Type::kInteger, 1.0, "RK4 substeps per communication step",
     false},
}};

class StewartPlatform {
 public:
  static constexpr const char* kModelName = "stewart_platform";
  static constexpr const char* kIdentifier = "stewart_platform";
  static constexpr const char* kDescription =
      "Six-axis Stewart platform on six of Table 1's valve-controlled cylinders, the ehs-hil "
      "rig's multi-axis plant";
  static constexpr double kStepSize = 1e-3;
  static std::span<const VariableSpec> variables() { return kVariables; }

  const char* initialize(std::span<double> v) noexcept {
    ma::MultiAxisSettings s;
    apply(ma::stewart_of(std::span<const double, 5>(&v[kBaseRadius], 5)), s);
    ma::set_mass(std::span<const double, 8>(&v[kMass], 8), s.body);
    for (auto& leg : s.legs) {
      std::size_t i = kParams;
      for (const auto& [name, member] : plant::cylinder_fields()) leg.cylinder.*member = v[i++];
      leg.limits.end_stops = v[kEndStops] != 0.0;
      leg.limits.stroke_m = v[kStroke];
      leg.limits.stop_stiffness_n_per_m = v[kStopStiffness];
      leg.limits.stop_damping_n_s_per_m = v[kStopDamping];
    }
    substeps_ = static_cast<int>(v[kSubsteps]);
    if (substeps_ < 1 || substeps_ > 1000) return "substeps must be in [1, 1000]";
    auto m = ma::MultiAxisModel::create(s);
    if (!m) {
      error_ = m.error().message;
      return error_.c_str();
    }
    model_ = std::move(*m);
    ma::Pose start;
    for (int i = 0; i < 6; ++i) start[i] = v[kStartPose + i];
    if (!model_->held_at(start, x_, nullptr)) return "the start pose is singular";
    publish(v);
    return nullptr;
  }

  const char* retune(std::span<double> v) noexcept {
    (void)v;  // every parameter is fixed (the model is built once)
    return nullptr;
  }

  // The rig's plant's step: substeps of RK4, the valve currents held, the quaternion
  // normalised after each (multi_axis_plant.cpp).
  const char* step(std::span<double> v, double t, double h) noexcept {
    (void)t;
    ma::LegVector u = ma::LegVector::Zero();
    for (int i = 0; i < kLegs; ++i) u[i] = v[kValve + i];
    const ma::MultiAxisModel& m = *model_;
    const auto f = [&](double, const ma::State& s) { return m.derivative(s, u); };
    const double hs = h / substeps_;
    ma::State x = x_;
    for (int i = 0; i < substeps_; ++i) {
      x = plant::rk4_step(f, 0.0, x, hs);
      ma::MultiAxisModel::normalize(x);
    }
    if (!x.allFinite()) return "the state diverged (non-finite): more substeps?";
    x_ = x;
    publish(v);
    return nullptr;
  }

 private:
  void publish(std::span<double> v) const noexcept {
    const ma::LegSignals l = model_->legs(x_);
    const ma::Pose pose = model_->pose(x_);
    std::size_t k = kOutput;
    for (int i = 0; i < kLegs; ++i) {
      v[k++] = l.length_m[i] - model_->kinematics().home_lengths()[i];
      v[k++] = l.rate_m_s[i];
      v[k++] = l.load_pressure_pa[i];
      v[k++] = l.spool_m[i];
      v[k++] = l.force_n[i];
    }
    for (int p = 0; p < 6; ++p) v[k++] = pose[p];
  }

  std::optional<ma::MultiAxisModel> model_;
  int substeps_ = 1;
  ma::State x_ = ma::State::Zero();
  std::string error_;
};

}  // namespace

EHS_HIL_FMU(StewartPlatform)
