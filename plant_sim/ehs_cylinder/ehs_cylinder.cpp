// ehs_cylinder.fmu: the rig's cylinder (hil::plant: paper Eq. 1-7, Table 1, RK4) as an FMI 2.0
// co-simulation FMU. Inputs valve current and load force; outputs the state; Table 1, the
// limits and a load profile as tunable parameters, named as the rig's [plant], [plant.limits]
// and [load] keys; theta of Eq. 12 as calculated parameters. One model: the rig's built-in
// plant and this FMU integrate the same CylinderModel the same way (docs/fmi.md).
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <string>

#include "fmi/fmu_slave_export.hpp"
#include "plant_sim/cylinder_model.hpp"
#include "plant_sim/load_profile.hpp"
#include "plant_sim/rk4.hpp"

namespace {

using hil::fmi::slave::Kind;
using hil::fmi::slave::Type;
using hil::fmi::slave::VariableSpec;
namespace plant = hil::plant;

// Value references, in the table's order.
enum Vr : unsigned {
  kU,
  kLoadIn,
  kX1,
  kX2,
  kX3,
  kX4,
  kParams,  // 18 cylinder parameters from here, cylinder_fields() order
  kEndStops = kParams + 18,
  kStroke,
  kStopStiffness,
  kStopDamping,
  kPressureLimit,
  kSignGain,
  kLoadBase,
  kLoadAmplitude,
  kLoadFrequency,
  kLoadStep,
  kLoadStepTime,
  kSubsteps,
  kStartHeld,
  kInitialPosition,
  kTheta,  // 9 calculated parameters
  kCount = kTheta + 9
};

constexpr plant::CylinderSettings kTable1{};
constexpr plant::LimitSettings kLimits{};

constexpr std::array<VariableSpec, kCount> kVariables = {{
    {"valve_current_ma", Kind::kInput, Type::kReal, 0.0, "valve current u, mA"},
    {"load_force_n", Kind::kInput, Type::kReal, 0.0,
     "external load force F_L, N (added to the load profile)"},
    {"x1_m", Kind::kOutput, Type::kReal, 0.0, "piston position x1, m"},
    {"x2_m_s", Kind::kOutput, Type::kReal, 0.0, "piston velocity x2, m/s"},
    {"x3_pa", Kind::kOutput, Type::kReal, 0.0, "load pressure x3 = p_L, Pa"},
    {"x4_m", Kind::kOutput, Type::kReal, 0.0, "spool position x4, m"},
    {"spring_stiffness_n_per_m", Kind::kParameter, Type::kReal, kTable1.spring_stiffness_n_per_m,
     "k_c"},
    {"damping_n_s_per_m", Kind::kParameter, Type::kReal, kTable1.damping_n_s_per_m, "b_c"},
    {"piston_diameter_m", Kind::kParameter, Type::kReal, kTable1.piston_diameter_m, "D"},
    {"rod_diameter_m", Kind::kParameter, Type::kReal, kTable1.rod_diameter_m, "d"},
    {"load_mass_kg", Kind::kParameter, Type::kReal, kTable1.load_mass_kg, "m"},
    {"bulk_modulus_pa", Kind::kParameter, Type::kReal, kTable1.bulk_modulus_pa, "beta_e"},
    {"discharge_coefficient", Kind::kParameter, Type::kReal, kTable1.discharge_coefficient, "C_d"},
    {"spool_diameter_m", Kind::kParameter, Type::kReal, kTable1.spool_diameter_m, "d_v"},
    {"supply_pressure_pa", Kind::kParameter, Type::kReal, kTable1.supply_pressure_pa, "p_s"},
    {"tanh_gain_per_m", Kind::kParameter, Type::kReal, kTable1.tanh_gain_per_m, "k_a of Eq. 6"},
    {"oil_density_kg_per_m3", Kind::kParameter, Type::kReal, kTable1.oil_density_kg_per_m3, "rho"},
    {"valve_time_constant_s", Kind::kParameter, Type::kReal, kTable1.valve_time_constant_s,
     "tau_v"},
    {"valve_gain_m_per_ma", Kind::kParameter, Type::kReal, kTable1.valve_gain_m_per_ma, "k_v"},
    {"leak_gap_width_m", Kind::kParameter, Type::kReal, kTable1.leak_gap_width_m, "b"},
    {"leak_gap_height_m", Kind::kParameter, Type::kReal, kTable1.leak_gap_height_m, "delta"},
    {"oil_viscosity_pa_s", Kind::kParameter, Type::kReal, kTable1.oil_viscosity_pa_s, "mu"},
    {"leak_length_m", Kind::kParameter, Type::kReal, kTable1.leak_length_m, "L"},
    {"total_volume_m3", Kind::kParameter, Type::kReal, kTable1.total_volume_m3, "V_t"},
    {"end_stops", Kind::kParameter, Type::kBoolean, 0.0, "end stops at +-stroke_m/2"},
    {"stroke_m", Kind::kParameter, Type::kReal, kLimits.stroke_m, "full stroke"},
    {"stop_stiffness_n_per_m", Kind::kParameter, Type::kReal, kLimits.stop_stiffness_n_per_m,
     "end stop stiffness"},
    {"stop_damping_n_s_per_m", Kind::kParameter, Type::kReal, kLimits.stop_damping_n_s_per_m,
     "end stop damping"},
    {"pressure_limit", Kind::kParameter, Type::kBoolean, 0.0, "physical orifice: |p_L| <= p_s"},
    {"sign_gain_per_m", Kind::kParameter, Type::kReal, kLimits.sign_gain_per_m,
     "steepness of its sign"},
    {"load_base_n", Kind::kParameter, Type::kReal, 0.0, "load profile: F_L0, N"},
    {"load_amplitude_n", Kind::kParameter, Type::kReal, 0.0, "load profile: sine amplitude, N"},
    {"load_frequency_hz", Kind::kParameter, Type::kReal, 0.5, "load profile: sine frequency, Hz"},
    {"load_step_n", Kind::kParameter, Type::kReal, 0.0, "load profile: step height, N"},
    {"load_step_time_s", Kind::kParameter, Type::kReal, 0.0, "load profile: step time, s"},
    {"substeps", Kind::kParameter, Type::kInteger, 1.0, "RK4 substeps per communication step",
     false},
    {"start_held", Kind::kParameter, Type::kBoolean, 0.0,
     "start held at initial_position_m (else at rest, u = 0)", false},
    {"initial_position_m", Kind::kParameter, Type::kReal, 0.0, "where start_held holds it, m",
     false},
    {"theta21", Kind::kCalculatedParameter, Type::kReal, 0.0, "k_c/m"},
    {"theta22", Kind::kCalculatedParameter, Type::kReal, 0.0, "b_c/m"},
    {"theta23", Kind::kCalculatedParameter, Type::kReal, 0.0, "1/m"},
    {"theta24", Kind::kCalculatedParameter, Type::kReal, 0.0, "A_c/m"},
    {"theta31", Kind::kCalculatedParameter, Type::kReal, 0.0, "4 beta_e A_c / V_t"},
    {"theta32", Kind::kCalculatedParameter, Type::kReal, 0.0, "4 beta_e C_l / V_t"},
    {"theta33", Kind::kCalculatedParameter, Type::kReal, 0.0, "4 beta_e C_d w / (V_t sqrt(rho))"},
    {"theta41", Kind::kCalculatedParameter, Type::kReal, 0.0, "1/tau_v"},
    {"theta42", Kind::kCalculatedParameter, Type::kReal, 0.0, "k_v/tau_v"},
}};

class EhsCylinder {
 public:
  static constexpr const char* kModelName = "ehs_cylinder";
  static constexpr const char* kIdentifier = "ehs_cylinder";
  static constexpr const char* kDescription =
      "Valve-controlled symmetric cylinder (paper Eq. 1-7, Table 1), the ehs-hil rig's plant";
  static constexpr double kStepSize = 1e-3;
  static std::span<const VariableSpec> variables() { return kVariables; }

  const char* initialize(std::span<double> v) noexcept {
    if (const char* err = build(v)) return err;
    substeps_ = static_cast<int>(v[kSubsteps]);
    if (substeps_ < 1 || substeps_ > 1000) return "substeps must be in [1, 1000]";
    const double f0 = v[kLoadIn] + load_.force_n(0.0);
    x_ = v[kStartHeld] != 0.0 ? model_->held_equilibrium(v[kInitialPosition], f0, nullptr)
                              : model_->equilibrium(f0);
    publish(v);
    return nullptr;
  }

  const char* retune(std::span<double> v) noexcept { return build(v); }

  // The built-in plant's step: substeps of RK4, the valve current held, F_L(t) at each stage.
  const char* step(std::span<double> v, double t, double h) noexcept {
    const double u = v[kU];
    const double f_in = v[kLoadIn];
    const plant::CylinderModel& m = *model_;
    const auto f = [&](double ts, const plant::CylinderModel::State& x) {
      return m.derivative(x, u, f_in + load_.force_n(ts));
    };
    const double hs = h / substeps_;
    plant::CylinderModel::State x = x_;
    for (int i = 0; i < substeps_; ++i) x = plant::rk4_step(f, t + i * hs, x, hs);
    if (!x.allFinite() || std::abs(x[2]) > 100.0 * m.params().supply_pressure_pa) {
      return "the state diverged (non-finite or |p_L| > 100 p_s): more substeps?";
    }
    x_ = x;
    publish(v);
    return nullptr;
  }

 private:
  // The model from the parameters in v (at initialisation and after a tunable change).
  const char* build(std::span<double> v) noexcept {
    plant::CylinderSettings p;
    std::size_t i = kParams;
    for (const auto& [name, member] : plant::cylinder_fields()) p.*member = v[i++];
    plant::LimitSettings lim;
    lim.end_stops = v[kEndStops] != 0.0;
    lim.stroke_m = v[kStroke];
    lim.stop_stiffness_n_per_m = v[kStopStiffness];
    lim.stop_damping_n_s_per_m = v[kStopDamping];
    lim.pressure_limit = v[kPressureLimit] != 0.0;
    lim.sign_gain_per_m = v[kSignGain];
    auto m = plant::CylinderModel::create(p, lim);
    if (!m) {
      error_ = m.error().message;
      return error_.c_str();
    }
    model_ = *m;
    load_ = {v[kLoadBase], v[kLoadAmplitude], v[kLoadFrequency], v[kLoadStep], v[kLoadStepTime]};
    const hil::Theta th = model_->theta();
    for (int k = 0; k < hil::kThetaCount; ++k) v[kTheta + k] = th[k];
    return nullptr;
  }

  void publish(std::span<double> v) const noexcept {
    for (int k = 0; k < 4; ++k) v[kX1 + k] = x_[k];
  }

  std::optional<plant::CylinderModel> model_;
  plant::LoadProfile load_;
  int substeps_ = 1;
  plant::CylinderModel::State x_ = plant::CylinderModel::State::Zero();
  std::string error_;
};

}  // namespace

EHS_HIL_FMU(EhsCylinder)
