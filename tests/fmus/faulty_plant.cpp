// A test FMU plant that fails on purpose: a damped mass on a spring driven by the valve current
// (outputs named as the rig's cylinder's), whose fmi2DoStep logs a warning at warn_at_s and
// returns fmi2Error from error_at_s on. Built twice: faulty_plant.fmu, and hidden_do_step.fmu
// whose binary does not export fmi2DoStep (a version script hides it).
#include <array>
#include <cmath>
#include <span>

#include "fmi/fmu_slave_export.hpp"

namespace {

using hil::fmi::slave::Kind;
using hil::fmi::slave::Type;
using hil::fmi::slave::VariableSpec;

enum Vr : unsigned { kU, kX1, kX2, kX3, kX4, kErrorAt, kWarnAt, kCount };

constexpr std::array<VariableSpec, kCount> kVariables = {{
    {"valve_current_ma", Kind::kInput, Type::kReal, 0.0, "u, mA"},
    {"x1_m", Kind::kOutput, Type::kReal, 0.0, "position, m"},
    {"x2_m_s", Kind::kOutput, Type::kReal, 0.0, "velocity, m/s"},
    {"x3_pa", Kind::kOutput, Type::kReal, 0.0, "a pressure, Pa"},
    {"x4_m", Kind::kOutput, Type::kReal, 0.0, "a spool, m"},
    {"error_at_s", Kind::kParameter, Type::kReal, 1e9, "fmi2DoStep returns fmi2Error from here"},
    {"warn_at_s", Kind::kParameter, Type::kReal, 1e9, "one warning is logged here"},
}};

struct FaultyPlant {
  static constexpr const char* kModelName = "faulty_plant";
  static constexpr const char* kIdentifier = FAULTY_IDENTIFIER;
  static constexpr const char* kDescription = "a test plant that fails on purpose";
  static constexpr double kStepSize = 1e-3;
  static std::span<const VariableSpec> variables() { return kVariables; }

  bool warned = false;
  const char* warning = nullptr;
  const char* initialize(std::span<double>) noexcept { return nullptr; }
  const char* retune(std::span<double>) noexcept { return nullptr; }
  const char* step(std::span<double> v, double t, double h) noexcept {
    if (t >= v[kErrorAt]) return "the model failed on purpose (error_at_s)";
    // x1'' = -100 x1 - 10 x1' + 0.01 u, semi-implicit Euler
    v[kX2] += h * (-100.0 * v[kX1] - 10.0 * v[kX2] + 0.01 * v[kU]);
    v[kX1] += h * v[kX2];
    v[kX3] = 1e6 * v[kX1];
    v[kX4] = 1e-5 * v[kU];
    if (!warned && t >= v[kWarnAt]) {
      warned = true;
      warning = "a warning on purpose (warn_at_s)";
    }
    return nullptr;
  }
};

}  // namespace

EHS_HIL_FMU(FaultyPlant)
