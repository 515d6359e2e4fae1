#include "fmi/model_description.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <expat.h>
#include <memory>
#include <unordered_set>

namespace hil::fmi {
namespace {

struct ParseState {
  ModelDescription md;
  std::string error;  // the first problem found; parsing stops there
  bool in_variables = false;
  bool root_seen = false;
  int variable_depth = 0;  // > 0 inside a ScalarVariable
  XML_Parser parser = nullptr;
};

const char* attr(const XML_Char** atts, const char* name) {
  for (int i = 0; atts[i] != nullptr; i += 2) {
    if (std::strcmp(atts[i], name) == 0) return atts[i + 1];
  }
  return nullptr;
}

void stop(ParseState& s, std::string what) {
  if (s.error.empty()) {
    s.error = "line " + std::to_string(XML_GetCurrentLineNumber(s.parser)) + ": " + what;
  }
  XML_StopParser(s.parser, XML_FALSE);
}

bool parse_causality(const char* v, Causality& c) {
  static constexpr std::pair<const char*, Causality> kNames[] = {
      {"parameter", Causality::kParameter},
      {"calculatedParameter", Causality::kCalculatedParameter},
      {"input", Causality::kInput},
      {"output", Causality::kOutput},
      {"local", Causality::kLocal},
      {"independent", Causality::kIndependent}};
  for (const auto& [n, e] : kNames) {
    if (std::strcmp(v, n) == 0) {
      c = e;
      return true;
    }
  }
  return false;
}

bool parse_variability(const char* v, Variability& r) {
  static constexpr std::pair<const char*, Variability> kNames[] = {
      {"constant", Variability::kConstant},
      {"fixed", Variability::kFixed},
      {"tunable", Variability::kTunable},
      {"discrete", Variability::kDiscrete},
      {"continuous", Variability::kContinuous}};
  for (const auto& [n, e] : kNames) {
    if (std::strcmp(v, n) == 0) {
      r = e;
      return true;
    }
  }
  return false;
}

// A model identifier names a file and C symbols: letters, digits and '_' only.
bool valid_identifier(const std::string& id) {
  if (id.empty() || id.size() > 200) return false;
  for (char ch : id) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_';
    if (!ok) return false;
  }
  return true;
}

void on_root(ParseState& s, const XML_Char** atts) {
  s.root_seen = true;
  const char* version = attr(atts, "fmiVersion");
  if (version == nullptr) return stop(s, "fmiModelDescription has no fmiVersion");
  s.md.fmi_version = version;
  if (s.md.fmi_version != "2.0") {
    return stop(s,
                "FMI version '" + s.md.fmi_version + "': the rig takes FMI 2.0 co-simulation FMUs");
  }
  const char* guid = attr(atts, "guid");
  if (guid == nullptr || *guid == '\0') return stop(s, "fmiModelDescription has no guid");
  s.md.guid = guid;
  if (const char* n = attr(atts, "modelName")) s.md.model_name = n;
}

void on_co_simulation(ParseState& s, const XML_Char** atts) {
  s.md.co_simulation = true;
  const char* id = attr(atts, "modelIdentifier");
  if (id == nullptr || !valid_identifier(id)) {
    return stop(s, "CoSimulation needs a modelIdentifier of letters, digits and '_'");
  }
  s.md.model_identifier = id;
  if (const char* v = attr(atts, "canHandleVariableCommunicationStepSize")) {
    s.md.can_handle_variable_step = std::strcmp(v, "true") == 0;
  }
}

void on_default_experiment(ParseState& s, const XML_Char** atts) {
  const char* v = attr(atts, "stepSize");
  if (v == nullptr) return;
  char* end = nullptr;
  const double step = std::strtod(v, &end);
  if (end == v || *end != '\0' || !std::isfinite(step) || step <= 0.0) {
    return stop(s, std::string("DefaultExperiment stepSize '") + v + "' is not a positive number");
  }
  s.md.default_step_size_s = step;
}

void on_scalar_variable(ParseState& s, const XML_Char** atts) {
  if (s.md.variables.size() >= kMaxVariables) {
    return stop(s, "more than " + std::to_string(kMaxVariables) + " variables");
  }
  Variable v;
  const char* name = attr(atts, "name");
  const char* vr = attr(atts, "valueReference");
  if (name == nullptr || *name == '\0') return stop(s, "a ScalarVariable without a name");
  v.name = name;
  if (vr == nullptr) return stop(s, "variable '" + v.name + "' has no valueReference");
  const char* end = vr + std::strlen(vr);
  auto [p, ec] = std::from_chars(vr, end, v.value_reference);
  if (ec != std::errc{} || p != end) {
    return stop(s, "variable '" + v.name + "': valueReference '" + vr + "' is not an unsigned int");
  }
  const char* causality = attr(atts, "causality");
  if (causality != nullptr && !parse_causality(causality, v.causality)) {
    return stop(s, "variable '" + v.name + "': unknown causality '" + causality + "'");
  }
  const char* variability = attr(atts, "variability");
  if (variability != nullptr && !parse_variability(variability, v.variability)) {
    return stop(s, "variable '" + v.name + "': unknown variability '" + variability + "'");
  }
  if (variability == nullptr &&
      (v.causality == Causality::kParameter || v.causality == Causality::kCalculatedParameter)) {
    v.variability = Variability::kFixed;  // FMI 2.0's default for a parameter is continuous,
  }                                       // which the standard forbids for one: read it as fixed
  s.md.variables.push_back(std::move(v));
  s.variable_depth = 1;
}

void on_variable_type(ParseState& s, const XML_Char* el, const XML_Char** atts) {
  static constexpr std::pair<const char*, VarType> kTypes[] = {
      {"Real", VarType::kReal},
      {"Integer", VarType::kInteger},
      {"Boolean", VarType::kBoolean},
      {"String", VarType::kString},
      {"Enumeration", VarType::kEnumeration}};
  Variable& v = s.md.variables.back();
  for (const auto& [n, t] : kTypes) {
    if (std::strcmp(el, n) == 0) {
      v.type = t;
      if (const char* st = attr(atts, "start")) v.start = st;
      return;
    }
  }
}

void XMLCALL on_start(void* user, const XML_Char* el, const XML_Char** atts) {
  auto& s = *static_cast<ParseState*>(user);
  if (!s.root_seen) {
    if (std::strcmp(el, "fmiModelDescription") != 0) {
      return stop(s, std::string("the root element is '") + el + "', not fmiModelDescription");
    }
    return on_root(s, atts);
  }
  if (s.variable_depth > 0) {
    if (s.variable_depth++ == 1) on_variable_type(s, el, atts);
    return;
  }
  if (std::strcmp(el, "CoSimulation") == 0) return on_co_simulation(s, atts);
  if (std::strcmp(el, "DefaultExperiment") == 0) return on_default_experiment(s, atts);
  if (std::strcmp(el, "ModelExchange") == 0) {
    s.md.model_exchange = true;
  } else if (std::strcmp(el, "ModelVariables") == 0) {
    s.in_variables = true;
  } else if (s.in_variables && std::strcmp(el, "ScalarVariable") == 0) {
    on_scalar_variable(s, atts);
  }
}

void XMLCALL on_end(void* user, const XML_Char* el) {
  auto& s = *static_cast<ParseState*>(user);
  if (s.variable_depth > 0) {
    --s.variable_depth;
    return;
  }
  if (std::strcmp(el, "ModelVariables") == 0) s.in_variables = false;
}

}  // namespace

const char* type_name(VarType t) noexcept {
  switch (t) {
    case VarType::kReal:
      return "Real";
    case VarType::kInteger:
      return "Integer";
    case VarType::kBoolean:
      return "Boolean";
    case VarType::kString:
      return "String";
    case VarType::kEnumeration:
      return "Enumeration";
  }
  return "?";
}

const char* causality_name(Causality c) noexcept {
  switch (c) {
    case Causality::kParameter:
      return "parameter";
    case Causality::kCalculatedParameter:
      return "calculatedParameter";
    case Causality::kInput:
      return "input";
    case Causality::kOutput:
      return "output";
    case Causality::kLocal:
      return "local";
    case Causality::kIndependent:
      return "independent";
  }
  return "?";
}

const Variable* ModelDescription::find(std::string_view name) const noexcept {
  for (const auto& v : variables) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

Expected<ModelDescription> parse_model_description(std::string_view xml, const std::string& where) {
  if (xml.size() > kMaxDescriptionBytes) {
    return fail(where + ": larger than " + std::to_string(kMaxDescriptionBytes >> 20) + " MB");
  }
  std::unique_ptr<XML_ParserStruct, decltype(&XML_ParserFree)> parser(XML_ParserCreate(nullptr),
                                                                      &XML_ParserFree);
  if (!parser) return fail(where + ": cannot create an XML parser");
  ParseState s;
  s.parser = parser.get();
  XML_SetUserData(parser.get(), &s);
  XML_SetElementHandler(parser.get(), on_start, on_end);
  const auto status = XML_Parse(parser.get(), xml.data(), static_cast<int>(xml.size()), XML_TRUE);
  if (!s.error.empty()) return fail(where + ": " + s.error);
  if (status != XML_STATUS_OK) {
    return fail(where + ": not well-formed XML at line " +
                std::to_string(XML_GetCurrentLineNumber(parser.get())) + ": " +
                XML_ErrorString(XML_GetErrorCode(parser.get())));
  }
  if (!s.root_seen) return fail(where + ": no fmiModelDescription element");
  ModelDescription& md = s.md;
  if (!md.co_simulation) {
    return fail(where + ": " +
                (md.model_exchange ? std::string("model exchange only")
                                   : std::string("no CoSimulation element")) +
                "; the rig steps a co-simulation FMU (fmi2DoStep)");
  }
  std::unordered_set<std::string_view> names;
  for (const auto& v : md.variables) {
    if (!names.insert(v.name).second) return fail(where + ": variable '" + v.name + "' twice");
  }
  return std::move(md);
}

}  // namespace hil::fmi
