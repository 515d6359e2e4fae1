#pragma once
// An FMU's modelDescription.xml as far as the rig reads it: the FMI version, the GUID, the
// co-simulation interface and its model identifier, and the scalar variables. The file comes
// from outside the project: every attribute is checked before anything uses it.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/expected.hpp"

namespace hil::fmi {

enum class VarType : std::uint8_t { kReal, kInteger, kBoolean, kString, kEnumeration };
enum class Causality : std::uint8_t {
  kParameter,
  kCalculatedParameter,
  kInput,
  kOutput,
  kLocal,
  kIndependent
};
enum class Variability : std::uint8_t { kConstant, kFixed, kTunable, kDiscrete, kContinuous };

[[nodiscard]] const char* type_name(VarType t) noexcept;
[[nodiscard]] const char* causality_name(Causality c) noexcept;

/// A value a configuration gives a variable (a parameter, a start value).
using StartValue = std::variant<double, long long, bool, std::string>;

/// One ScalarVariable.
struct Variable {
  std::string name;
  unsigned value_reference = 0;
  VarType type = VarType::kReal;
  Causality causality = Causality::kLocal;
  Variability variability = Variability::kContinuous;
  std::optional<std::string> start;  ///< the start attribute, as written
};

struct ModelDescription {
  std::string fmi_version;
  std::string model_name;
  std::string guid;
  bool co_simulation = false;
  bool model_exchange = false;
  std::string model_identifier;  ///< the CoSimulation element's: names the binary
  bool can_handle_variable_step = false;
  /// DefaultExperiment stepSize, s: the step the model was built for (a fixed-step solver
  /// inside the FMU moves its outputs only this often); absent: not declared.
  std::optional<double> default_step_size_s;
  std::vector<Variable> variables;

  /// The variable of that name, or nullptr.
  [[nodiscard]] const Variable* find(std::string_view name) const noexcept;
};

/// Limits on what an FMU may bring (a hostile archive must not exhaust the machine).
inline constexpr std::size_t kMaxDescriptionBytes = std::size_t{32} << 20;
inline constexpr std::size_t kMaxVariables = 200000;

/// @nonrt Parses and checks a model description: FMI 2.0, co-simulation, a model identifier
/// that can name a file, unique variable names, known types and causalities. `where` names the
/// file in messages.
Expected<ModelDescription> parse_model_description(std::string_view xml, const std::string& where);

}  // namespace hil::fmi
