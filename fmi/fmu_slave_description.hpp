#pragma once
// Writing a co-simulation FMU, part one: the model's variable table and what is written from it,
// modelDescription.xml and its GUID. The GUID is a hash of the table, so a binary and a
// description that do not belong together are refused at fmi2Instantiate (fmi/fmu_slave.hpp).
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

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
};

namespace detail {

inline std::string escape(const char* s) {
  std::string out;
  for (; *s != '\0'; ++s) {
    switch (*s) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += *s;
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
    if (vars[i].kind == Kind::kOutput) {
      x += "      <Unknown index=\"" + std::to_string(i + 1) + "\"/>\n";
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
  std::snprintf(buf, sizeof(buf), "{%08x-%04x-%04x-%04x-%012llx}",
                static_cast<unsigned>(a >> 32), static_cast<unsigned>((a >> 16) & 0xffff),
                static_cast<unsigned>(a & 0xffff), static_cast<unsigned>(b >> 48),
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
         "  <DefaultExperiment startTime=\"0\" stepSize=\"" + detail::number(M::kStepSize) +
         "\"/>\n" + detail::variables_xml<M>() + "</fmiModelDescription>\n";
}

}  // namespace hil::fmi::slave
