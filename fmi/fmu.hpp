#pragma once
// A co-simulation FMU as the rig uses it: Fmu is the archive unpacked, its model description
// checked and its binary loaded with every function the rig calls resolved; FmuInstance is one
// instantiated component through its life (set-up, initialisation, steps, termination). The
// FMU is untrusted: what it declares is checked against what the configuration maps, and its
// statuses are returned, never thrown.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "core/expected.hpp"
#include "fmi/fmi2.h"
#include "fmi/fmu_archive.hpp"
#include "fmi/model_description.hpp"

namespace hil::fmi {

/// @nonrt The model description of the FMU at path, read from the archive and checked.
Expected<ModelDescription> read_model_description(const std::string& fmu_path);

/// @nonrt Whether v may be set on `name` before initialisation: the variable exists, is a
/// parameter or an input, not a constant, and of v's type (an integer is also a Real). `key`
/// names the configuration key in the message.
Expected<const Variable*> check_start_value(const ModelDescription& md, const std::string& name,
                                            const StartValue& v, const std::string& key);

/// @nonrt The variable `name` as something the rig reads (an output, or any variable with
/// read_any) or writes (an input) each step, of type Real.
Expected<const Variable*> check_real_signal(const ModelDescription& md, const std::string& name,
                                            Causality wanted, const std::string& key);

/// The FMU's functions the rig calls.
struct Functions {
  fmi2GetTypesPlatformTYPE* get_types_platform = nullptr;
  fmi2GetVersionTYPE* get_version = nullptr;
  fmi2InstantiateTYPE* instantiate = nullptr;
  fmi2FreeInstanceTYPE* free_instance = nullptr;
  fmi2SetupExperimentTYPE* setup_experiment = nullptr;
  fmi2EnterInitializationModeTYPE* enter_initialization_mode = nullptr;
  fmi2ExitInitializationModeTYPE* exit_initialization_mode = nullptr;
  fmi2TerminateTYPE* terminate = nullptr;
  fmi2GetRealTYPE* get_real = nullptr;
  fmi2SetRealTYPE* set_real = nullptr;
  fmi2SetIntegerTYPE* set_integer = nullptr;
  fmi2SetBooleanTYPE* set_boolean = nullptr;
  fmi2SetStringTYPE* set_string = nullptr;
  fmi2DoStepTYPE* do_step = nullptr;
};

/// An unpacked, loaded FMU.
class Fmu {
 public:
  /// @nonrt Unpacks, checks and loads; each refusal names the file and what is wrong.
  static Expected<std::shared_ptr<const Fmu>> open(const std::string& path);
  ~Fmu();
  Fmu(const Fmu&) = delete;
  Fmu& operator=(const Fmu&) = delete;

  [[nodiscard]] const ModelDescription& description() const noexcept { return md_; }
  [[nodiscard]] const Functions& functions() const noexcept { return fn_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The file:// URI of the unpacked resources folder (fmi2Instantiate's argument).
  [[nodiscard]] std::string resource_uri() const;

 private:
  Fmu() = default;
  std::string path_;
  ModelDescription md_;
  UnpackedArchive unpacked_;
  void* handle_ = nullptr;
  Functions fn_;
};

/// One message of the FMU's logger.
struct FmuMessage {
  fmi2Status status = fmi2OK;
  char text[160] = {};
};

/// The FMU's log: the logger callback formats into a fixed ring, without I/O or allocation;
/// the caller drains it (in the loop, into the rig's event ring). Called on the thread that
/// calls the FMU, so it needs no synchronisation.
class FmuLog {
 public:
  static constexpr std::size_t kCapacity = 64;
  void add(fmi2Status status, const char* category, const char* text) noexcept;
  /// @rt The oldest message not yet taken; false if none.
  bool pop(FmuMessage& out) noexcept;
  /// @nonrt The messages held, one a line (for a set-up error).
  [[nodiscard]] std::string held() const;
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::array<FmuMessage, kCapacity> ring_{};
  std::uint64_t head_ = 0, tail_ = 0;  // head_: next write; tail_: next read
  std::uint64_t dropped_ = 0;
};

/// One instance of an FMU, co-simulation.
class FmuInstance {
 public:
  /// @nonrt fmi2Instantiate (the FMU checks the GUID here); an error carries the FMU's log.
  static Expected<std::unique_ptr<FmuInstance>> create(std::shared_ptr<const Fmu> fmu,
                                                       const std::string& instance_name);
  ~FmuInstance();
  FmuInstance(const FmuInstance&) = delete;
  FmuInstance& operator=(const FmuInstance&) = delete;

  /// @nonrt fmi2SetupExperiment and fmi2EnterInitializationMode.
  Expected<void> enter_initialization(double start_time_s);
  /// @nonrt A start value (checked with check_start_value before).
  Expected<void> set_start(const Variable& v, const StartValue& value);
  /// @nonrt fmi2ExitInitializationMode.
  Expected<void> exit_initialization();

  /// @rt The FMU's calls of the loop; their statuses returned as they are.
  fmi2Status set_real(const fmi2ValueReference* vr, std::size_t n, const double* v) noexcept {
    return fn_.set_real(c_, vr, n, v);
  }
  fmi2Status get_real(const fmi2ValueReference* vr, std::size_t n, double* v) noexcept {
    return fn_.get_real(c_, vr, n, v);
  }
  fmi2Status do_step(double t_s, double h_s) noexcept {
    const fmi2Status st = fn_.do_step(c_, t_s, h_s, fmi2True);
    if (st == fmi2Error || st == fmi2Fatal) failed_ = true;
    return st;
  }

  [[nodiscard]] FmuLog& log() noexcept { return log_; }
  [[nodiscard]] const Fmu& fmu() const noexcept { return *fmu_; }
  /// An error of a set-up call, with the FMU's messages.
  [[nodiscard]] Error error_of(const std::string& call, fmi2Status st) const;

 private:
  FmuInstance() = default;
  std::shared_ptr<const Fmu> fmu_;
  Functions fn_;
  fmi2Component c_ = nullptr;
  fmi2CallbackFunctions callbacks_{};
  FmuLog log_;
  bool initialized_ = false;
  bool failed_ = false;  // a step returned fmi2Error or fmi2Fatal: no fmi2Terminate then
};

[[nodiscard]] const char* status_name(fmi2Status s) noexcept;

/// @nonrt Fmu::open, once per process for a file while the FMU is held (the loader's open is
/// the one its process runs), and the GUID the configuration pins (empty: any), its key in the
/// message.
Expected<std::shared_ptr<const Fmu>> open_fmu(const std::string& path, const std::string& guid,
                                              const std::string& guid_key);

/// @nonrt How many FMUs this process has unpacked and loaded (Fmu::open) so far.
[[nodiscard]] std::size_t opened_count() noexcept;

/// @nonrt An instance in initialisation mode (from t = 0) with its start values set; the caller
/// sets its inputs and calls exit_initialization().
Expected<std::unique_ptr<FmuInstance>> start_instance(
    std::shared_ptr<const Fmu> fmu, const std::string& instance_name,
    const std::vector<std::pair<const Variable*, StartValue>>& starts);

}  // namespace hil::fmi
