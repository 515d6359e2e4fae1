#pragma once
// Writing a co-simulation FMU, part one: the model's variable table and what is written from it,
// modelDescription.xml and its GUID. The GUID is a hash of the table, so a binary and a
// description that do not belong together are refused at fmi2Instantiate (fmi/fmu_slave.hpp).
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <string_view>
#include <utility>

namespace hil::fmi::slave {

enum class Kind : std::uint8_t { kParameter, kCalculatedParameter, kInput, kOutput };
enum class Type : std::uint8_t { kReal, kInteger, kBoolean };

struct VariableSpec {
  const char* name;
  Kind kind;
  Type type;
  double start;  ///< parameters and inputs; ignored for outputs
  const char* description;
  bool tunable = true;  ///< a parameter that may change between steps
  /// The unit of a Real (one of kUnits' names); nullptr: the one its name's suffix says
  /// (unit_of), "" none.
  const char* unit = nullptr;
};

/// A unit of the model description: its name and its SI base units' exponents and factor
/// (FMI 2.0 BaseUnit: kg, m, s, A; value in SI = factor * value in the unit).
struct UnitSpec {
  const char* name;
  int kg, m, s, a;
  double factor;
};

/// Every unit the rig's FMUs use.
inline constexpr UnitSpec kUnits[] = {
    {"m", 0, 1, 0, 0, 1.0},
    {"m/s", 0, 1, -1, 0, 1.0},
    {"Pa", 1, -1, -2, 0, 1.0},
    {"N", 1, 1, -2, 0, 1.0},
    {"kg", 1, 0, 0, 0, 1.0},
    {"s", 0, 0, 1, 0, 1.0},
    {"mA", 0, 0, 0, 1, 1e-3},
    {"Hz", 0, 0, -1, 0, 1.0},
    {"m3", 0, 3, 0, 0, 1.0},
    {"1/m", 0, -1, 0, 0, 1.0},
    {"N/m", 1, 0, -2, 0, 1.0},
    {"N.s/m", 1, 0, -1, 0, 1.0},
    {"kg/m3", 1, -3, 0, 0, 1.0},
    {"Pa.s", 1, -1, -1, 0, 1.0},
    {"m/mA", 0, 1, 0, -1, 1e3},
    {"m3/(s.Pa)", -1, 4, 1, 0, 1.0},
    {"mA/m", 0, -1, 0, 1, 1e-3},
    {"mA/(m.s)", 0, -1, -1, 1, 1e-3},
    {"mA.s/m", 0, -1, 1, 1, 1e-3},
    {"rad", 0, 0, 0, 0, 1.0},
    {"deg", 0, 0, 0, 0, 0.017453292519943295},
    {"kg.m2", 1, 2, 0, 0, 1.0},
    {"m/s2", 0, 1, -2, 0, 1.0},
};

/// The unit a Real variable's name says by the rig's convention (units in names: `_m_s`,
/// `_n_per_m`, `_ma` ...), the longest suffix first; "" for a name without one.
constexpr const char* unit_of(const VariableSpec& v) {
  if (v.unit != nullptr) return v.unit;
  if (v.type != Type::kReal) return "";
  constexpr std::pair<const char*, const char*> kSuffixes[] = {
      {"_m3_per_s_pa", "m3/(s.Pa)"},
      {"_n_s_per_m", "N.s/m"},
      {"_kg_per_m3", "kg/m3"},
      {"_m_per_ma", "m/mA"},
      {"_n_per_m", "N/m"},
      {"_per_m", "1/m"},
      {"_pa_s", "Pa.s"},
      {"_m_s", "m/s"},
      {"_m3", "m3"},
      {"_pa", "Pa"},
      {"_ma", "mA"},
      {"_kg", "kg"},
      {"_hz", "Hz"},
      {"_n", "N"},
      {"_s", "s"},
      {"_m", "m"},
  };
  const std::string_view name(v.name);
  for (const auto& [suffix, unit] : kSuffixes) {
    if (name.ends_with(suffix)) return unit;
  }
  return "";
}

namespace detail {

inline std::string escape(const char* s) {
  std::string out;
  for (; *s != '\0'; ++s) {
    switch (*s) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += *s;
    }
  }
  return out;
}

inline std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// The variables and the model's names, as text; hashed into the GUID.
template <class M>
std::string variables_xml() {
  std::string x = "  <ModelVariables>\n";
  const auto vars = M::variables();
  for (std::size_t i = 0; i < vars.size(); ++i) {
    const VariableSpec& v = vars[i];
    static constexpr const char* kCausality[] = {"parameter", "calculatedParameter", "input",
                                                 "output"};
    static constexpr const char* kType[] = {"Real", "Integer", "Boolean"};
    const bool param = v.kind == Kind::kParameter || v.kind == Kind::kCalculatedParameter;
    const char* variability = param ? (v.tunable ? "tunable" : "fixed")
                                    : (v.type == Type::kReal ? "continuous" : "discrete");
    x += "    <ScalarVariable name=\"" + escape(v.name) + "\" valueReference=\"" +
         std::to_string(i) + "\" causality=\"" + kCausality[static_cast<int>(v.kind)] +
         "\" variability=\"" + variability + "\"";
    if (v.kind == Kind::kParameter) x += " initial=\"exact\"";
    if (v.kind == Kind::kOutput || v.kind == Kind::kCalculatedParameter) {
      x += " initial=\"calculated\"";
    }
    x += " description=\"" + escape(v.description) + "\">\n      <" +
         kType[static_cast<int>(v.type)];
    if (const char* unit = unit_of(v); *unit != '\0') x += " unit=\"" + escape(unit) + "\"";
    if (v.kind == Kind::kParameter || v.kind == Kind::kInput) {
      const std::string start = v.type == Type::kBoolean ? (v.start != 0.0 ? "true" : "false")
                                : v.type == Type::kInteger
                                    ? std::to_string(static_cast<long long>(v.start))
                                    : number(v.start);
      x += " start=\"" + start + "\"";
    }
    x += "/>\n    </ScalarVariable>\n";
  }
  x += "  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n";
  for (std::size_t i = 0; i < vars.size(); ++i) {
    // Every output is a state or is computed in the step (a sampled law's command): none
    // depends on an input at the same communication point, so a master sees no algebraic loop.
    if (vars[i].kind == Kind::kOutput) {
      x += "      <Unknown index=\"" + std::to_string(i + 1) + "\" dependencies=\"\"/>\n";
    }
  }
  x += "    </Outputs>\n    <InitialUnknowns>\n";
  for (std::size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].kind == Kind::kOutput || vars[i].kind == Kind::kCalculatedParameter) {
      x += "      <Unknown index=\"" + std::to_string(i + 1) + "\"/>\n";
    }
  }
  x += "    </InitialUnknowns>\n  </ModelStructure>\n";
  return x;
}

// UnitDefinitions: each unit the variables use, once, in kUnits' order.
template <class M>
std::string units_xml() {
  std::string x;
  for (const UnitSpec& u : kUnits) {
    bool used = false;
    for (const auto& v : M::variables()) used = used || std::string_view(unit_of(v)) == u.name;
    if (!used) continue;
    x += "    <Unit name=\"" + escape(u.name) + "\">\n      <BaseUnit";
    const std::pair<const char*, int> exps[] = {{"kg", u.kg}, {"m", u.m}, {"s", u.s}, {"A", u.a}};
    for (const auto& [n, e] : exps) {
      if (e != 0) x += std::string(" ") + n + "=\"" + std::to_string(e) + "\"";
    }
    if (u.factor != 1.0) x += " factor=\"" + number(u.factor) + "\"";
    x += "/>\n    </Unit>\n";
  }
  return x.empty() ? x : "  <UnitDefinitions>\n" + x + "  </UnitDefinitions>\n";
}

inline std::uint64_t fnv1a(const std::string& s, std::uint64_t h) {
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

}  // namespace detail

/// The GUID: a hash of the model's names and its variable table.
template <class M>
std::string guid() {
  const std::string text = std::string(M::kIdentifier) + M::kModelName + detail::variables_xml<M>();
  const std::uint64_t a = detail::fnv1a(text, 14695981039346656037ull);
  const std::uint64_t b = detail::fnv1a(text, a ^ 0x9e3779b97f4a7c15ull);
  char buf[40];
  std::snprintf(buf, sizeof(buf), "{%08x-%04x-%04x-%04x-%012llx}", static_cast<unsigned>(a >> 32),
                static_cast<unsigned>((a >> 16) & 0xffff), static_cast<unsigned>(a & 0xffff),
                static_cast<unsigned>(b >> 48),
                static_cast<unsigned long long>(b & 0xffffffffffffull));
  return buf;
}

/// modelDescription.xml of the model.
template <class M>
std::string model_description() {
  return std::string("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n") +
         "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"" + detail::escape(M::kModelName) +
         "\" guid=\"" + guid<M>() + "\" description=\"" + detail::escape(M::kDescription) +
         "\" generationTool=\"ehs-hil\" variableNamingConvention=\"flat\" "
         "numberOfEventIndicators=\"0\">\n" +
         "  <CoSimulation modelIdentifier=\"" + M::kIdentifier +
         "\" canHandleVariableCommunicationStepSize=\"true\" "
         "canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"false\" "
         "canSerializeFMUstate=\"false\" providesDirectionalDerivative=\"false\"/>\n" +
         detail::units_xml<M>() + "  <DefaultExperiment startTime=\"0\" stepSize=\"" +
         detail::number(M::kStepSize) + "\"/>\n" + detail::variables_xml<M>() +
         "</fmiModelDescription>\n";
}

}  // namespace hil::fmi::slave
