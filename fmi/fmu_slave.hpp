#pragma once
// Writing a co-simulation FMU in C++, part two: an instance's life and the FMI 2.0 functions as
// static members of Api<Model>. fmi/fmu_slave_export.hpp's EHS_HIL_FMU(Model) exports them as the
// C functions of the shared library, with ehs_hil_fmu_model_description(), from which the build
// writes the archive's modelDescription.xml (fmi/fmu_describe.cpp, cmake/ehs_hil_fmu.cmake).
//
// A Model provides:
//   static constexpr const char* kModelName, kIdentifier, kDescription;
//   static constexpr double kStepSize;                  // the default experiment's step
//   static std::span<const VariableSpec> variables();  // value reference = index
//   const char* initialize(std::span<double> v) noexcept;  // exit initialisation: nullptr or why
//   not const char* step(std::span<double> v, double t, double h) noexcept; const char*
//   retune(std::span<double> v) noexcept;  // tunable parameters set while stepping
// and may have a member `const char* warning`: set by a step, it makes the step fmi2Warning.
// Values of every type live in v as doubles (an Integer or Boolean as its number).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <new>
#include <span>
#include <string>
#include <vector>

#include "fmi/fmi2.h"
#include "fmi/fmu_slave_description.hpp"

namespace hil::fmi::slave {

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
        const std::string msg = "GUID mismatch: the binary is " + guid<M>() +
                                ", the importer gave " + (guid_in != nullptr ? guid_in : "none");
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
    if (in.mode == I::Mode::kInstantiated) {
      return in.fail("fmi2Get* before fmi2EnterInitializationMode");
    }
    // FMI 2.0 lets a master read in Initialization Mode what the start values determine (the
    // outputs and calculated parameters): computed now from the values set so far. initialize()
    // is idempotent; exit_initialization() computes them again from the final start values.
    if (in.mode == I::Mode::kInitializing) {
      if (const char* err = in.model.initialize(in.v)) return in.fail(err);
    }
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
    // A step starts where the last one ended (the master's rounding of k h allowed for).
    if (!(std::abs(t - in.time_s) <= 1e-9 * std::max({1.0, std::abs(t), h * 1e3}))) {
      char msg[160];
      std::snprintf(msg, sizeof msg,
                    "fmi2DoStep at currentCommunicationPoint %.17g s: the FMU is at %.17g s", t,
                    in.time_s);
      return in.fail(msg);
    }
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

  static fmi2Status setup_experiment(fmi2Component c, fmi2Real start_s) noexcept {
    I& in = *of(c);
    if (in.mode != I::Mode::kInstantiated) {
      return in.fail("fmi2SetupExperiment is allowed only before fmi2EnterInitializationMode");
    }
    if (!std::isfinite(start_s)) return in.fail("fmi2SetupExperiment: startTime is not finite");
    in.time_s = start_s;
    return fmi2OK;
  }

  static fmi2Status enter_initialization(fmi2Component c) noexcept {
    I& in = *of(c);
    if (in.mode != I::Mode::kInstantiated) return in.fail("already initialised");
    in.mode = I::Mode::kInitializing;
    return fmi2OK;
  }

  static fmi2Status terminate(fmi2Component c) noexcept {
    I& in = *of(c);
    if (in.mode != I::Mode::kStepping && in.mode != I::Mode::kFailed) {
      return in.fail("fmi2Terminate is allowed only after initialisation, once");
    }
    in.mode = I::Mode::kTerminated;
    return fmi2OK;
  }

  // Back to the instantiated state, every value at its start.
  static fmi2Status reset(fmi2Component c) noexcept {
    I& in = *of(c);
    const auto vars = M::variables();
    for (std::size_t i = 0; i < vars.size(); ++i) in.v[i] = vars[i].start;
    in.model = M{};
    in.mode = I::Mode::kInstantiated;
    in.time_s = 0.0;
    in.retune_pending = false;
    return fmi2OK;
  }

  static fmi2Status no_strings(fmi2Component c, std::size_t n) noexcept {
    return n == 0 ? fmi2OK : of(c)->fail("this FMU has no String variables");
  }

  static fmi2Status real_status(fmi2Component c, fmi2StatusKind k, fmi2Real* v) noexcept {
    if (k != fmi2LastSuccessfulTime || v == nullptr) return fmi2Discard;
    *v = of(c)->time_s;
    return fmi2OK;
  }

  static fmi2Status boolean_status(fmi2Component c, fmi2StatusKind k, fmi2Boolean* v) noexcept {
    if (k != fmi2Terminated || v == nullptr) return fmi2Discard;
    *v = of(c)->mode == I::Mode::kTerminated;
    return fmi2OK;
  }
};

}  // namespace hil::fmi::slave
