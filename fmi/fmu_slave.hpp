#pragma once
// The other side of FMI: writing a co-simulation FMU in C++. A model class gives its variables
// (one table) and its step; EHS_HIL_FMU(Model) defines the FMI 2.0 functions in the shared
// library and ehs_hil_fmu_model_description(), from which the build writes the archive's
// modelDescription.xml (fmi/fmu_describe.cpp, cmake/ehs_hil_fmu.cmake). One table gives both,
// and the GUID is a hash of it, so a binary and a description that do not belong together are
// refused at fmi2Instantiate.
//
// A Model provides:
//   static constexpr const char* kModelName, kIdentifier, kDescription;
//   static constexpr double kStepSize;                  // the default experiment's step
//   static std::span<const VariableSpec> variables();  // value reference = index
//   const char* initialize(std::span<double> v) noexcept;  // exit initialisation: nullptr or why not
//   const char* step(std::span<double> v, double t, double h) noexcept;
//   const char* retune(std::span<double> v) noexcept;  // tunable parameters set while stepping
// and may have a member `const char* warning`: set by a step, it makes the step fmi2Warning.
// Values of every type live in v as doubles (an Integer or Boolean as its number).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "fmi/fmi2.h"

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

/// One instance: the values by value reference, the model, where in its life it is.
template <class M>
struct Instance {
  enum class Mode : std::uint8_t { kInstantiated, kInitializing, kStepping, kTerminated, kFailed };
  fmi2CallbackFunctions cb{};
  std::string name;
  std::vector<double> v;
  M model{};
  Mode mode = Mode::kInstantiated;
  double time_s = 0.0;
  bool retune_pending = false;

  void log(fmi2Status st, const char* msg) const noexcept {
    if (cb.logger != nullptr) {
      const char* category = st == fmi2OK ? "info" : st == fmi2Warning ? "warning" : "error";
      cb.logger(cb.componentEnvironment, name.c_str(), st, category, "%s", msg);
    }
  }
  fmi2Status fail(const char* msg) noexcept {
    log(fmi2Error, msg);
    return fmi2Error;
  }
};

/// The FMI functions over Instance<M>.
template <class M>
struct Api {
  using I = Instance<M>;
  static I* of(fmi2Component c) noexcept { return static_cast<I*>(c); }

  static fmi2Component instantiate(fmi2String name, fmi2Type type, fmi2String guid_in,
                                   const fmi2CallbackFunctions* cb) noexcept {
    try {
      auto* in = new I();
      if (cb != nullptr) in->cb = *cb;
      in->name = name != nullptr ? name : "";
      if (type != fmi2CoSimulation) {
        in->log(fmi2Error, "this FMU is co-simulation only");
        delete in;
        return nullptr;
      }
      if (guid_in == nullptr || guid<M>() != guid_in) {
        const std::string msg = "GUID mismatch: the binary is " + guid<M>() + ", the importer gave " +
                                (guid_in != nullptr ? guid_in : "none");
        in->log(fmi2Error, msg.c_str());
        delete in;
        return nullptr;
      }
      for (const auto& s : M::variables()) in->v.push_back(s.start);
      return in;
    } catch (...) {
      return nullptr;
    }
  }

  // A set is allowed for inputs always, for parameters before stepping or if tunable.
  static fmi2Status check_set(I& in, fmi2ValueReference vr, Type type) noexcept {
    const auto vars = M::variables();
    if (vr >= vars.size()) return in.fail("unknown value reference");
    const VariableSpec& s = vars[vr];
    if (s.type != type) return in.fail("value reference of another type");
    if (s.kind == Kind::kOutput || s.kind == Kind::kCalculatedParameter) {
      return in.fail("outputs and calculated parameters cannot be set");
    }
    if (s.kind == Kind::kParameter && in.mode == I::Mode::kStepping) {
      if (!s.tunable) return in.fail("a fixed parameter cannot change after initialisation");
      in.retune_pending = true;
    }
    return fmi2OK;
  }

  template <typename T>
  static fmi2Status set(fmi2Component c, const fmi2ValueReference vr[], std::size_t n,
                        const T value[], Type type) noexcept {
    I& in = *of(c);
    for (std::size_t i = 0; i < n; ++i) {
      if (const fmi2Status st = check_set(in, vr[i], type); st != fmi2OK) return st;
      in.v[vr[i]] = static_cast<double>(value[i]);
    }
    return fmi2OK;
  }

  template <typename T>
  static fmi2Status get(fmi2Component c, const fmi2ValueReference vr[], std::size_t n, T value[],
                        Type type) noexcept {
    I& in = *of(c);
    const auto vars = M::variables();
    for (std::size_t i = 0; i < n; ++i) {
      if (vr[i] >= vars.size() || vars[vr[i]].type != type) {
        return in.fail("unknown value reference or another type");
      }
      value[i] = static_cast<T>(in.v[vr[i]]);
    }
    return fmi2OK;
  }

  static fmi2Status exit_initialization(fmi2Component c) noexcept {
    I& in = *of(c);
    if (in.mode != I::Mode::kInitializing) return in.fail("not in initialisation mode");
    if (const char* err = in.model.initialize(in.v)) {
      in.mode = I::Mode::kFailed;
      return in.fail(err);
    }
    in.mode = I::Mode::kStepping;
    return fmi2OK;
  }

  static fmi2Status do_step(fmi2Component c, fmi2Real t, fmi2Real h) noexcept {
    I& in = *of(c);
    if (in.mode != I::Mode::kStepping) return in.fail("fmi2DoStep outside the stepping mode");
    if (!(h > 0.0)) return in.fail("communication step size must be > 0");
    if (in.retune_pending) {
      in.retune_pending = false;
      if (const char* err = in.model.retune(in.v)) {
        in.mode = I::Mode::kFailed;
        return in.fail(err);
      }
    }
    if (const char* err = in.model.step(in.v, t, h)) {
      in.mode = I::Mode::kFailed;
      return in.fail(err);
    }
    in.time_s = t + h;
    // A model may report a warning of its step (a member `const char* warning`, taken here).
    if constexpr (requires { in.model.warning; }) {
      if (const char* w = in.model.warning) {
        in.model.warning = nullptr;
        in.log(fmi2Warning, w);
        return fmi2Warning;
      }
    }
    return fmi2OK;
  }
};

}  // namespace hil::fmi::slave

// Defines the FMI 2.0 functions of a co-simulation FMU over model class M.
#define EHS_HIL_FMU_API extern "C" __attribute__((visibility("default")))
#define EHS_HIL_FMU(M)                                                                         \
  namespace {                                                                                  \
  using EhsFmuApi = ::hil::fmi::slave::Api<M>;                                                 \
  using EhsFmuType = ::hil::fmi::slave::Type;                                                  \
  }                                                                                            \
  EHS_HIL_FMU_API const char* ehs_hil_fmu_model_description() {                                \
    static const std::string d = ::hil::fmi::slave::model_description<M>();                    \
    return d.c_str();                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API const char* fmi2GetTypesPlatform(void) { return "default"; }                 \
  EHS_HIL_FMU_API const char* fmi2GetVersion(void) { return "2.0"; }                           \
  EHS_HIL_FMU_API fmi2Status fmi2SetDebugLogging(fmi2Component, fmi2Boolean, size_t,           \
                                                 const fmi2String[]) {                         \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type,                \
                                                fmi2String guid, fmi2String,                   \
                                                const fmi2CallbackFunctions* cb, fmi2Boolean,  \
                                                fmi2Boolean) {                                 \
    return EhsFmuApi::instantiate(name, type, guid, cb);                                       \
  }                                                                                            \
  EHS_HIL_FMU_API void fmi2FreeInstance(fmi2Component c) { delete EhsFmuApi::of(c); }          \
  EHS_HIL_FMU_API fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real,       \
                                                 fmi2Real start, fmi2Boolean, fmi2Real) {      \
    EhsFmuApi::of(c)->time_s = start;                                                          \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2EnterInitializationMode(fmi2Component c) {                    \
    auto* in = EhsFmuApi::of(c);                                                               \
    if (in->mode != EhsFmuApi::I::Mode::kInstantiated) return in->fail("already initialised"); \
    in->mode = EhsFmuApi::I::Mode::kInitializing;                                              \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2ExitInitializationMode(fmi2Component c) {                     \
    return EhsFmuApi::exit_initialization(c);                                                  \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2Terminate(fmi2Component c) {                                  \
    EhsFmuApi::of(c)->mode = EhsFmuApi::I::Mode::kTerminated;                                  \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2Reset(fmi2Component c) {                                      \
    auto* in = EhsFmuApi::of(c);                                                               \
    in->v.clear();                                                                             \
    for (const auto& s : M::variables()) in->v.push_back(s.start);                             \
    in->model = M{};                                                                           \
    in->mode = EhsFmuApi::I::Mode::kInstantiated;                                              \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[],       \
                                         size_t n, fmi2Real v[]) {                             \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kReal);                                     \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[],    \
                                            size_t n, fmi2Integer v[]) {                       \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kInteger);                                  \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],    \
                                            size_t n, fmi2Boolean v[]) {                       \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kBoolean);                                  \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[],        \
                                           size_t n, fmi2String[]) {                           \
    return n == 0 ? fmi2OK : EhsFmuApi::of(c)->fail("this FMU has no String variables");       \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[],       \
                                         size_t n, const fmi2Real v[]) {                       \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kReal);                                     \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],    \
                                            size_t n, const fmi2Integer v[]) {                 \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kInteger);                                  \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],    \
                                            size_t n, const fmi2Boolean v[]) {                 \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kBoolean);                                  \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[],        \
                                           size_t n, const fmi2String[]) {                     \
    return n == 0 ? fmi2OK : EhsFmuApi::of(c)->fail("this FMU has no String variables");       \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean) { \
    return EhsFmuApi::do_step(c, t, h);                                                        \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2CancelStep(fmi2Component) { return fmi2Error; }               \
  EHS_HIL_FMU_API fmi2Status fmi2GetStatus(fmi2Component, const fmi2StatusKind, fmi2Status*) { \
    return fmi2Discard;                                                                        \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k,        \
                                               fmi2Real* v) {                                  \
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;                                       \
    *v = EhsFmuApi::of(c)->time_s;                                                             \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetIntegerStatus(fmi2Component, const fmi2StatusKind,         \
                                                  fmi2Integer*) {                              \
    return fmi2Discard;                                                                        \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k,     \
                                                  fmi2Boolean* v) {                            \
    if (k != fmi2Terminated) return fmi2Discard;                                               \
    *v = EhsFmuApi::of(c)->mode == EhsFmuApi::I::Mode::kTerminated;                            \
    return fmi2OK;                                                                             \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetStringStatus(fmi2Component, const fmi2StatusKind,          \
                                                 fmi2String*) {                                \
    return fmi2Discard;                                                                        \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SetRealInputDerivatives(                                      \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], const fmi2Real[]) { \
    return fmi2Error;                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetRealOutputDerivatives(                                     \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], fmi2Real[]) {    \
    return fmi2Error;                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetFMUstate(fmi2Component, fmi2FMUstate*) { return fmi2Error; } \
  EHS_HIL_FMU_API fmi2Status fmi2SetFMUstate(fmi2Component, fmi2FMUstate) { return fmi2Error; } \
  EHS_HIL_FMU_API fmi2Status fmi2FreeFMUstate(fmi2Component, fmi2FMUstate*) { return fmi2Error; } \
  EHS_HIL_FMU_API fmi2Status fmi2SerializedFMUstateSize(fmi2Component, fmi2FMUstate, size_t*) { \
    return fmi2Error;                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2SerializeFMUstate(fmi2Component, fmi2FMUstate, fmi2Byte[],    \
                                                   size_t) {                                   \
    return fmi2Error;                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2DeSerializeFMUstate(fmi2Component, const fmi2Byte[], size_t,  \
                                                     fmi2FMUstate*) {                          \
    return fmi2Error;                                                                          \
  }                                                                                            \
  EHS_HIL_FMU_API fmi2Status fmi2GetDirectionalDerivative(                                     \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2ValueReference[], size_t,   \
      const fmi2Real[], fmi2Real[]) {                                                          \
    return fmi2Error;                                                                          \
  }
