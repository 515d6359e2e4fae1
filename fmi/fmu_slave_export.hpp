#pragma once
// EHS_HIL_FMU(Model), in one translation unit of an FMU's shared library: exports the FMI 2.0
// co-simulation functions over hil::fmi::slave::Api<Model> (fmi/fmu_slave.hpp), and
// ehs_hil_fmu_model_description(), which the build's fmu_describe reads. What an FMU cannot do
// (FMU state, input and output derivatives, cancelling a step) answers fmi2Error or fmi2Discard,
// as its model description declares.
#include <cstddef>
#include <string>

#include "fmi/fmu_slave.hpp"

#define EHS_HIL_FMU_API extern "C" __attribute__((visibility("default")))
#define EHS_HIL_FMU(M)                                                                             \
  namespace {                                                                                      \
  using EhsFmuApi = ::hil::fmi::slave::Api<M>;                                                     \
  using EhsFmuType = ::hil::fmi::slave::Type;                                                      \
  }                                                                                                \
  EHS_HIL_FMU_API const char* ehs_hil_fmu_model_description() {                                    \
    static const std::string d = ::hil::fmi::slave::model_description<M>();                        \
    return d.c_str();                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API const char* fmi2GetTypesPlatform(void) { return "default"; }                     \
  EHS_HIL_FMU_API const char* fmi2GetVersion(void) { return "2.0"; }                               \
  EHS_HIL_FMU_API fmi2Status fmi2SetDebugLogging(fmi2Component, fmi2Boolean, size_t,               \
                                                 const fmi2String[]) {                             \
    return fmi2OK;                                                                                 \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,   \
                                                fmi2String, const fmi2CallbackFunctions* cb,       \
                                                fmi2Boolean, fmi2Boolean) {                        \
    return EhsFmuApi::instantiate(name, type, guid, cb);                                           \
  }                                                                                                \
  EHS_HIL_FMU_API void fmi2FreeInstance(fmi2Component c) { delete EhsFmuApi::of(c); }              \
  EHS_HIL_FMU_API fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real,           \
                                                 fmi2Real start, fmi2Boolean, fmi2Real) {          \
    return EhsFmuApi::setup_experiment(c, start);                                                  \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2EnterInitializationMode(fmi2Component c) {                        \
    return EhsFmuApi::enter_initialization(c);                                                     \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2ExitInitializationMode(fmi2Component c) {                         \
    return EhsFmuApi::exit_initialization(c);                                                      \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2Terminate(fmi2Component c) { return EhsFmuApi::terminate(c); }    \
  EHS_HIL_FMU_API fmi2Status fmi2Reset(fmi2Component c) { return EhsFmuApi::reset(c); }            \
  EHS_HIL_FMU_API fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, \
                                         fmi2Real v[]) {                                           \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kReal);                                         \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[],        \
                                            size_t n, fmi2Integer v[]) {                           \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kInteger);                                      \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[],        \
                                            size_t n, fmi2Boolean v[]) {                           \
    return EhsFmuApi::get(c, vr, n, v, EhsFmuType::kBoolean);                                      \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference[], size_t n,  \
                                           fmi2String[]) {                                         \
    return EhsFmuApi::no_strings(c, n);                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, \
                                         const fmi2Real v[]) {                                     \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kReal);                                         \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[],        \
                                            size_t n, const fmi2Integer v[]) {                     \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kInteger);                                      \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[],        \
                                            size_t n, const fmi2Boolean v[]) {                     \
    return EhsFmuApi::set(c, vr, n, v, EhsFmuType::kBoolean);                                      \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference[], size_t n,  \
                                           const fmi2String[]) {                                   \
    return EhsFmuApi::no_strings(c, n);                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean) {    \
    return EhsFmuApi::do_step(c, t, h);                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2CancelStep(fmi2Component) { return fmi2Error; }                   \
  EHS_HIL_FMU_API fmi2Status fmi2GetStatus(fmi2Component, const fmi2StatusKind, fmi2Status*) {     \
    return fmi2Discard;                                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k,            \
                                               fmi2Real* v) {                                      \
    return EhsFmuApi::real_status(c, k, v);                                                        \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetIntegerStatus(fmi2Component, const fmi2StatusKind,             \
                                                  fmi2Integer*) {                                  \
    return fmi2Discard;                                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k,         \
                                                  fmi2Boolean* v) {                                \
    return EhsFmuApi::boolean_status(c, k, v);                                                     \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetStringStatus(fmi2Component, const fmi2StatusKind,              \
                                                 fmi2String*) {                                    \
    return fmi2Discard;                                                                            \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SetRealInputDerivatives(                                          \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], const fmi2Real[]) {  \
    return fmi2Error;                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetRealOutputDerivatives(                                         \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2Integer[], fmi2Real[]) {        \
    return fmi2Error;                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetFMUstate(fmi2Component, fmi2FMUstate*) { return fmi2Error; }   \
  EHS_HIL_FMU_API fmi2Status fmi2SetFMUstate(fmi2Component, fmi2FMUstate) { return fmi2Error; }    \
  EHS_HIL_FMU_API fmi2Status fmi2FreeFMUstate(fmi2Component, fmi2FMUstate*) { return fmi2Error; }  \
  EHS_HIL_FMU_API fmi2Status fmi2SerializedFMUstateSize(fmi2Component, fmi2FMUstate, size_t*) {    \
    return fmi2Error;                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2SerializeFMUstate(fmi2Component, fmi2FMUstate, fmi2Byte[],        \
                                                   size_t) {                                       \
    return fmi2Error;                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2DeSerializeFMUstate(fmi2Component, const fmi2Byte[], size_t,      \
                                                     fmi2FMUstate*) {                              \
    return fmi2Error;                                                                              \
  }                                                                                                \
  EHS_HIL_FMU_API fmi2Status fmi2GetDirectionalDerivative(                                         \
      fmi2Component, const fmi2ValueReference[], size_t, const fmi2ValueReference[], size_t,       \
      const fmi2Real[], fmi2Real[]) {                                                              \
    return fmi2Error;                                                                              \
  }
